"""check's comparison is the same for every plant: K over the feedback states, Tf, Np, Dp,
N1, Q1, N2, Dc.  A described plant's symbolic design is stood in for by the twin's own
numbers (the symbolic loop design of described plants is compared once it is derived)."""

from __future__ import annotations

import copy
import types

import pytest

from symdesign.config import config_from_dict
from symdesign.twin.design import numeric_design
from symdesign.verify import check

TWO_MASS = {"J": 0.0023, "Fc": 0.28, "Fv": 0.0176, "structure": "two_mass", "J_l": 0.0069, "k": 40.0,
            "c": 0.01, "Fv_l": 0.0}


def two_mass():
    return config_from_dict({"plant": dict(TWO_MASS), "design": {
        "loop": "position", "Pv": 40.0, "Pp": 8.0, "settling_time": 0.5}})


def stand_in(values, states):
    """A Design-like object: what compare reads of the symbolic design."""
    return types.SimpleNamespace(Pv=values["Pv"], Pp=values["Pp"], states=states,
                                 sylvester_condition={"tracking": 10.0, "feedback": 10.0},
                                 to_dict=lambda: values)


@pytest.fixture(scope="module")
def twin():
    return numeric_design(two_mass())


def run(monkeypatch, values, states):
    monkeypatch.setattr(check, "design", lambda cfg: stand_in(values, states))
    return check.compare(two_mass())


def test_a_described_design_that_agrees_passes(monkeypatch, twin):
    report = run(monkeypatch, copy.deepcopy(twin), twin["states"])
    assert report.ok and report.worst == 0.0
    names = [d.quantity for d in report.differences]
    assert names[0] == "states" and set(check.COMPARED) <= set(names)


@pytest.mark.parametrize("key", ["K", "Tf.num", "Np", "Dp", "N1", "Q1", "N2", "Dc"])
def test_each_quantity_that_disagrees_fails(monkeypatch, twin, key):
    values = copy.deepcopy(twin)
    where = values["Tf"] if key.startswith("Tf.") else values
    name = key.split(".")[-1]
    where[name][-1] *= 1.0 + 1e-6
    report = run(monkeypatch, values, twin["states"])
    bad = [d.quantity for d in report.differences if not d.ok]
    assert bad == [key]


def test_gains_over_other_states_fail(monkeypatch, twin):
    states = ("v", "q", "q_l", "v_l")
    report = run(monkeypatch, copy.deepcopy(twin), states)
    assert not report.ok and [d.quantity for d in report.differences if not d.ok] == ["states"]


def test_a_numerator_of_another_length_is_aligned_at_its_highest_power():
    assert check.relative_difference([0.0, 1.0, 2.0], [1.0, 2.0], descending=True) == 0.0
    assert check.relative_difference([1.0, 2.0, 0.0], [1.0, 2.0]) == 0.0
