"""[compensation] feedforward = "trajectory" and its lead: validation, the spec, the twin's v_ref."""

import math

import pytest

from symdesign.codegen.spec import trajectory_spec
from symdesign.config import config_from_dict
from symdesign.errors import ConfigError
from symdesign.twin.law import reference_velocity

PLANT = {"J": 0.0023, "Fc": 0.28, "Fv": 0.0176}


def cfg(loop="velocity", kind="sine", **comp):
    return config_from_dict({"plant": PLANT, "design": {"loop": loop},
                             "reference": {"kind": kind, "amplitude": 3.0, "omega": 2.0},
                             "compensation": {"feedforward": "trajectory", **comp}})


@pytest.mark.parametrize("lead", [-1, 1.5, "2", True, 10_001])
def test_a_bad_lead_is_one_line_naming_it(lead):
    with pytest.raises(ConfigError) as info:
        cfg(lead=lead)
    assert "compensation.lead" in str(info.value) and "\n" not in str(info.value)


def test_lead_only_with_the_trajectory_feedforward():
    with pytest.raises(ConfigError, match="compensation.lead is only used with"):
        config_from_dict({"plant": PLANT, "design": {"loop": "velocity"},
                          "compensation": {"feedforward": "reference", "lead": 2}})
    assert cfg().compensation.lead == 0 and cfg(lead=4).compensation.lead == 4


@pytest.mark.parametrize(("loop", "kind", "t", "expected"), [
    ("velocity", "sine", 0.3, 3.0 * math.sin(0.6)),
    ("position", "sine", 0.3, 6.0 * math.cos(0.6)),
    ("velocity", "ramp", 0.3, 0.9),
    ("position", "ramp", 0.3, 3.0),
    ("velocity", "step", 0.3, 3.0),
    ("position", "step", 0.3, 0.0),
])
def test_the_reference_velocity_of_each_reference(loop, kind, t, expected):
    c = cfg(loop, kind)
    assert reference_velocity(c)(t) == pytest.approx(expected, rel=1e-15)
    spec = trajectory_spec(c)
    form = {"constant": lambda x: 1.0, "ramp": lambda x: x, "sin": math.sin, "cos": math.cos}
    arg = t if spec["form"] == "ramp" else spec["omega"] * t
    assert spec["amplitude"] * form[spec["form"]](arg) == pytest.approx(expected, rel=1e-15)
