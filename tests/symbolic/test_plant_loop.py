"""The symbolic loop design of described plants: the loop's model, placement, the zeros of
Tf, the evaluator's arguments and the derivation's key (docs/plants.md)."""

from __future__ import annotations

import pytest
import sympy as sp

from symdesign.config import Structure, config_from_dict
from symdesign.config.plant_description import PlantDescription, builtin, plant_digest
from symdesign.errors import ConfigError
from symdesign.symbolic import specs, statespace
from symdesign.symbolic.plant_loop import (
    POLE_RATIO,
    _placement,
    arguments,
    loop_model,
    loop_polynomials,
    placement_matrix,
)
from symdesign.symbolic.symbols import s, wn_spec

RC = {"J": 1.0e-5, "Fc": 0.005, "Fv": 1.0e-5, "structure": "rigid_current", "L": 0.5e-3, "R": 1.5,
      "Kt": 0.03, "Ke": 0.03}


def test_rigid_keys_are_unchanged_and_a_described_plant_adds_its_part():
    rigid = config_from_dict({"plant": {"J": 1.0, "Fc": 0.1, "Fv": 0.0}, "design": {"loop": "velocity"}})
    st = rigid.structure()
    assert st.key() == "velocity_tanh_settling_deadbeat_design_step_min_min_exact"
    assert "plant" not in st.as_dict() and st == Structure("velocity", "tanh", "settling", "deadbeat",
                                                           "design", "step", settling_rule="exact")
    rc = config_from_dict({"plant": RC, "design": {"loop": "velocity"}}).structure()
    digest = plant_digest(builtin("rigid_current"))
    assert rc.key() == f"{st.key()}_plant-rigid_current-{digest[:12]}"
    assert rc.as_dict()["plant_digest"] == digest
    # The digest is the description's text: another equation is another key.
    other = PlantDescription("custom", ("diff(q, t) = v", "J*diff(q, t, 2) = u - Fv*v - friction(v)"),
                             ("q", "v"), "u", ("q",))
    changed = PlantDescription("custom", ("diff(q, t) = v", "J*diff(q, t, 2) = u - friction(v)"),
                               ("q", "v"), "u", ("q",))
    assert plant_digest(other) != plant_digest(changed)


def test_the_loop_model_is_the_rigid_axis_for_the_rigid_description():
    for loop in ("velocity", "position"):
        lm, rigid = loop_model(builtin("rigid"), loop, "tanh"), statespace.linearize(loop, "tanh")
        assert lm.states == rigid.states and lm.A == rigid.A and lm.B == rigid.B


def test_placement_matches_the_placed_polynomial_exactly_with_repeated_poles():
    lm = loop_model(builtin("rigid_current"), "position", "tanh")
    char, N = loop_polynomials(lm)
    target = specs.placed_polynomial("position", "settling", 3, sp.Rational(7, 10), wn_spec, POLE_RATIO)
    K = _placement(char, N, target, 3)
    assert sp.cancel(char + sum(k * n for k, n in zip(K, N)) - target) == 0
    # and det(sI - A + B K) is that polynomial (the matrix determinant lemma)
    closed = (s * sp.eye(3) - lm.A + lm.B * sp.Matrix([K])).det(method="berkowitz")
    assert sp.cancel(closed - target) == 0


def test_two_mass_position_numerator_holds_the_couplings_zeros():
    lm = loop_model(builtin("two_mass"), "position", "omit")
    assert lm.states == ("q", "v", "q_l", "v_l")
    _, N = loop_polynomials(lm)
    Jl, k, c = (sp.Symbol(n, **a) for n, a in (("J_l", {"positive": True}), ("k", {"nonnegative": True}),
                                                ("c", {"nonnegative": True})))
    Fvl = sp.Symbol("Fv_l", nonnegative=True)
    assert sp.cancel(N[0] * builtin_scale(lm) - (Jl * s**2 + (c + Fvl) * s + k)) == 0
    assert sp.cancel(N[1] - s * N[0]) == 0                     # v = s q


def builtin_scale(lm) -> sp.Expr:
    """``J J_l``: the leading factor of two_mass's numerators."""
    return sp.Symbol("J", positive=True) * sp.Symbol("J_l", positive=True)


def test_the_loops_that_cannot_be_designed_are_named():
    with pytest.raises(ConfigError, match=r"position state\(s\) q, q_l"):
        loop_model(builtin("two_mass"), "velocity", "omit")
    no_v = PlantDescription("custom", ("diff(x, t) = w", "J*diff(x, t, 2) = u - Fv*w"), ("x", "w"), "u",
                            ("x",))
    with pytest.raises(ConfigError, match="its states: x, w"):
        loop_model(no_v, "position", "omit")
    chain = PlantDescription(
        "custom",
        ("diff(q, t) = v", "diff(q2, t) = v2", "diff(q3, t) = v3",
         "J*diff(q, t, 2) = u - k*(q - q2)", "J*diff(q2, t, 2) = k*(q - q2) - k*(q2 - q3)",
         "J*diff(q3, t, 2) = k*(q2 - q3)"),
        ("q", "v", "q2", "v2", "q3", "v3"), "u", ("q",), (("k", "positive"),))
    with pytest.raises(ConfigError, match="order 7; the closed-form ZOH goes up to order 6"):
        loop_model(chain, "position", "omit")


def test_the_evaluator_takes_the_plants_parameters_after_the_rigid_arguments():
    from symdesign.symbolic.expressions import ARGUMENTS
    assert arguments(builtin("two_mass")) == (*ARGUMENTS, "J_l", "k", "c", "Fv_l", "pole_ratio")


@pytest.mark.parametrize("name, loop", [("two_mass", "position"), ("rigid_current", "velocity"),
                                        ("rigid_current", "position")])
def test_the_placement_matrix_gives_the_controllability_determinant(name, loop):
    lm = loop_model(builtin(name), loop, "tanh")
    n = lm.order
    char, N = loop_polynomials(lm)
    M, _ = placement_matrix(char, N, s**n, n)
    ctrb = sp.Matrix.hstack(*[lm.A ** k * lm.B for k in range(n)])
    sign = (-1) ** (n * (n - 1) // 2)
    assert sp.cancel(sign * M.det(method="berkowitz") - ctrb.det(method="berkowitz")) == 0
