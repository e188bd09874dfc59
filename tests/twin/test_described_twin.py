"""The numeric twin of described plants (two_mass, rigid_current, custom): its own
linearization against hand-derived matrices, and every step of its loop design against
an independent check (eig, DC gain, scipy's ZOH, the Diophantine identities)."""

from __future__ import annotations

import dataclasses
import functools
import math

import numpy as np
import pytest
import scipy.linalg
import scipy.signal
from hypothesis import given, settings
from hypothesis import strategies as st

from symdesign.config import config_from_dict
from symdesign.config.plant_description import builtin, description_from_data
from symdesign.errors import ConfigError, ParameterError
from symdesign.twin.described import (
    ITAE,
    linearize_at_rest,
    settling_time,
    target_polynomial,
)
from symdesign.twin.design import _normalized_settling_time, numeric_design

RIGID = {"J": 0.0023, "Fc": 0.28, "Fv": 0.0176}
TWO_MASS = {**RIGID, "structure": "two_mass", "J_l": 0.0069, "k": 40.0, "c": 0.01, "Fv_l": 0.0}
CURRENT = {**RIGID, "structure": "rigid_current", "L": 0.002, "R": 1.2, "Kt": 0.3, "Ke": 0.3}
RIGID_TEXT = {"equations": ["diff(q, t) = v", "J*diff(q, t, 2) = u - Fv*v - friction(v)"],
              "states": ["q", "v"], "input": "u", "outputs": ["q", "v"]}
EXAMPLES = max(5, settings().max_examples // 4)
DESIGN_EXAMPLES = max(3, settings().max_examples // 15)     # a design takes ~0.3 s
positive = st.floats(0.05, 20.0)
nonnegative = st.one_of(st.just(0.0), st.floats(1e-6, 20.0))  # complex step: no subnormals


def make(plant: dict, **design):
    base = {"loop": "position", "Pv": 40.0, "Pp": 8.0, "settling_time": 0.5}
    return config_from_dict({"plant": plant, "design": {**base, **design}})


def with_pole_ratio(cfg, rho):
    """``cfg`` with ``[design] pole_ratio = rho``."""
    return dataclasses.replace(cfg, design=dataclasses.replace(cfg.design, pole_ratio=rho))


# ----------------------------------------------------------------------- linearization
@settings(max_examples=EXAMPLES)
@given(J=positive, J_l=positive, k=nonnegative, c=nonnegative, Fv=nonnegative, Fv_l=nonnegative,
       Fc=nonnegative, lam=positive, model=st.sampled_from(["omit", "tanh"]))
def test_two_mass_linearization_is_the_hand_derived_one(J, J_l, k, c, Fv, Fv_l, Fc, lam, model):
    values = {"J": J, "Fc": Fc, "Fv": Fv, "J_l": J_l, "k": k, "c": c, "Fv_l": Fv_l, "lam": lam}
    lp = linearize_at_rest(builtin("two_mass"), values, model)
    F = Fv + (Fc * lam if model == "tanh" else 0.0)
    A = [[0, 1, 0, 0],
         [-k / J, -(c + F) / J, k / J, c / J],
         [0, 0, 0, 1],
         [k / J_l, c / J_l, -k / J_l, -(c + Fv_l) / J_l]]
    assert lp.states == ("q", "v", "q_l", "v_l") and lp.positions == ("q", "q_l")
    np.testing.assert_allclose(lp.A, A, rtol=1e-13, atol=0)
    np.testing.assert_allclose(lp.B.ravel(), [0, 1 / J, 0, 0], rtol=1e-13, atol=0)


@settings(max_examples=EXAMPLES)
@given(J=positive, L=positive, R=nonnegative, Kt=nonnegative, Ke=nonnegative, Fv=nonnegative,
       Fc=nonnegative, lam=positive, model=st.sampled_from(["omit", "tanh"]))
def test_rigid_current_linearization_is_the_hand_derived_one(J, L, R, Kt, Ke, Fv, Fc, lam, model):
    values = {"J": J, "Fc": Fc, "Fv": Fv, "L": L, "R": R, "Kt": Kt, "Ke": Ke, "lam": lam}
    lp = linearize_at_rest(builtin("rigid_current"), values, model)
    F = Fv + (Fc * lam if model == "tanh" else 0.0)
    A = [[0, 1, 0], [0, -F / J, Kt / J], [0, -Ke / L, -R / L]]
    assert lp.states == ("q", "v", "i") and lp.positions == ("q",)
    np.testing.assert_allclose(lp.A, A, rtol=1e-13, atol=0)
    np.testing.assert_allclose(lp.B.ravel(), [0, 0, 1 / L], rtol=1e-13, atol=0)


def test_a_zero_parameter_does_not_drop_a_state_of_the_structure():
    values = {**{k: v for k, v in TWO_MASS.items() if k != "structure"}, "k": 0.0, "c": 0.0, "lam": 1.0}
    lp = linearize_at_rest(builtin("two_mass"), values, "omit")
    assert lp.A[1, 2] == 0.0 and lp.loop("q").states == ("q", "v", "q_l", "v_l")


def test_the_loop_models_keep_what_their_output_depends_on():
    values = {**{k: v for k, v in CURRENT.items() if k != "structure"}, "lam": 1.0}
    lp = linearize_at_rest(builtin("rigid_current"), values, "tanh")
    assert lp.loop("v").states == ("v", "i") and lp.loop("q").states == ("q", "v", "i")
    rigid = linearize_at_rest(builtin("rigid"), {**RIGID, "lam": 1.0}, "tanh")
    assert rigid.loop("v").states == ("v",) and rigid.loop("q").states == ("q", "v")
    with pytest.raises(ConfigError, match="does not have"):
        rigid.loop("i")


def test_lugre_adds_its_bristle_state_and_the_abs_kink_drops_out():
    values = {**RIGID, "lam": 1.0, "sigma0": 1e4, "sigma1": 30.0}
    lp = linearize_at_rest(builtin("rigid"), values, "lugre")
    J, Fv, s0, s1 = RIGID["J"], RIGID["Fv"], 1e4, 30.0
    assert lp.states == ("q", "v", "z_v")
    np.testing.assert_allclose(lp.A, [[0, 1, 0], [0, -(Fv + s1) / J, -s0 / J], [0, 1, 0]], rtol=1e-13)


def _custom(equations, states=("q", "v"), extra=(), **values):
    desc = description_from_data({"equations": list(equations), "states": list(states), "input": "u",
                                  "outputs": list(states)}, extra=tuple(extra))
    return desc, {**RIGID, "lam": 1.0, **values}


def test_the_sign_rule_and_the_refusals_of_the_linearization():
    # sign(v): the Coulomb part is left out at rest; Abs(v)*v is of second order.
    desc, vals = _custom(["diff(q, t) = v", "J*diff(q, t, 2) = u - Fc*sign(v) - Abs(v)*v - Fv*v"])
    np.testing.assert_allclose(linearize_at_rest(desc, vals, "omit").A[1], [0, -RIGID["Fv"] / RIGID["J"]])
    desc, vals = _custom(["diff(q, t) = v", "J*diff(q, t, 2) = u - Abs(v)"])
    with pytest.raises(ConfigError, match="not differentiable"):
        linearize_at_rest(desc, vals, "omit")
    desc, vals = _custom(["diff(q, t) = v", "J*diff(q, t, 2) = u - g*cos(q)"], extra=("g",), g=9.8)
    with pytest.raises(ConfigError, match="not an equilibrium"):
        linearize_at_rest(desc, vals, "omit")
    desc, vals = _custom(["diff(q, t) = v", "J*diff(q, t, 2) = u - Fv*log(v)"])
    with pytest.raises(ConfigError, match="cannot be evaluated at rest"):
        linearize_at_rest(desc, vals, "omit")
    desc, vals = _custom(["diff(q, t) = v", "q*diff(q, t, 2) = u"])
    with pytest.raises(ConfigError, match="singular"):
        linearize_at_rest(desc, vals, "omit")


def test_an_analytic_term_is_differentiated_exactly():
    # d/dq (kk sin(q) cosh(q)) = kk at 0; d/dv (J tanh(3 v) exp(v)) = 3 J.
    desc, vals = _custom(["diff(q, t) = v", "J*diff(q, t, 2) = u - kk*sin(q)*cosh(q) - J*tanh(3*v)*exp(v)"],
                         extra=("kk",), kk=7.0)
    lp = linearize_at_rest(desc, vals, "omit")
    np.testing.assert_allclose(lp.A[1], [-7.0 / RIGID["J"], -3.0], rtol=1e-15)


# ----------------------------------------------------------------------- specs
def test_the_targets_are_the_conventions_polynomials():
    assert np.allclose(target_polynomial("velocity", "settling", 1, 3.0, None, 5.0), [1, 3])
    assert np.allclose(target_polynomial("position", "settling", 2, 3.0, 0.5, 5.0), [1, 3, 9])
    p = target_polynomial("position", "settling", 4, 2.0, 0.6, 4.0)       # repeated poles -8, -8
    assert np.allclose(p, np.polymul([1, 2.4, 4], np.polymul([1, 8], [1, 8])))
    for n, coeffs in ITAE.items():
        p = target_polynomial("position", "itae", n, 3.0, 0.7, 5.0)
        assert len(p) == n + 1 and math.isclose(p[-1], 3.0 ** n) and math.isclose(p[1], coeffs[1] * 3)
        assert np.all(np.real(np.roots(p)) < 0)


def test_the_settling_time_is_the_rigid_twins_at_orders_1_and_2():
    assert math.isclose(settling_time(np.array([1.0, 1.0])), math.log(50.0), rel_tol=1e-12)
    for zeta in (0.5, 0.69, 0.9):
        assert math.isclose(settling_time(np.array([1.0, 2 * zeta, 1.0])), _normalized_settling_time(zeta),
                            rel_tol=1e-10)


@pytest.mark.parametrize("poly", [
    np.polymul([1, 1.2, 1], np.polymul([1, 5], [1, 5])),
    np.polymul([1, 1], np.polymul([1, 5], np.polymul([1, 5], [1, 5]))),
    np.array(ITAE[5]),
])
def test_the_settling_time_is_the_last_exit_from_the_band(poly):
    tau = settling_time(poly)
    A, B, C, _ = scipy.signal.tf2ss([poly[-1]], poly)

    def y(t):                                   # the exact step response, scipy's own realization
        return float((C @ np.linalg.solve(A, (scipy.linalg.expm(A * t) - np.eye(len(A))) @ B))[0, 0])

    assert math.isclose(abs(y(tau) - 1.0), 0.02, rel_tol=1e-8)           # on the band at tau
    # Inside after it: the state sampled every dt from tau on, by one matrix exponential.
    dt, n = 1e-2, len(A)
    Phi = scipy.linalg.expm(A * dt)
    Gam = np.linalg.solve(A, (Phi - np.eye(n)) @ B)
    x = np.linalg.solve(A, (scipy.linalg.expm(A * tau) - np.eye(n)) @ B)
    after = []
    for _ in range(3000):
        x = Phi @ x + Gam
        after.append(float((C @ x)[0, 0]))
    assert np.all(np.abs(np.array(after) - 1.0) <= 0.02)
    _, grid = scipy.signal.step(([poly[-1]], poly), T=np.linspace(0, tau, 2001))
    assert np.max(np.abs(grid - 1.0)) > 0.02                             # and outside before


# ----------------------------------------------------------------------- the design
CASES = [
    (TWO_MASS, "position", "settling"),
    (TWO_MASS, "position", "itae"),
    (CURRENT, "position", "settling"),
    (CURRENT, "velocity", "settling"),
    (CURRENT, "velocity", "itae"),
    (CURRENT, "position", "itae"),
]


@pytest.mark.parametrize(("plant", "loop", "method"), CASES)
def test_the_design_of_a_described_plant_holds_every_identity(plant, loop, method):
    cfg = make(dict(plant), loop=loop, method=method, friction="tanh")
    out = numeric_design(cfg)
    values = {**cfg.plant.parameters, "lam": cfg.design.lam}
    model = linearize_at_rest(cfg.plant.description, values, "tanh").loop("q" if loop == "position" else "v")
    n = len(model.states)
    assert out["states"] == model.states and len(out["K"]) == n
    # K places eig(A - B K) at the target's roots (repeated ones included).
    K = np.array(out["K"])
    char = np.poly(model.A - model.B @ K.reshape(1, n))
    np.testing.assert_allclose(char, out["target"]["den"], rtol=1e-8)
    # Tf: order n + 1, unit DC gain, its denominator the augmented loop's.
    num, den = np.array(out["Tf"]["num"]), np.array(out["Tf"]["den"])
    assert len(den) == n + 2 and math.isclose(num[-1] / den[-1], 1.0, rel_tol=1e-9)
    # Np, Dp: scipy's ZOH of Tf, in q = 1/z.
    numd, dend, _ = scipy.signal.cont2discrete((num, den), cfg.design.sample_time, method="zoh")
    numd = np.ravel(numd)[-(n + 2):]
    np.testing.assert_allclose(out["Dp"], dend / dend[0], rtol=1e-7, atol=1e-12)
    np.testing.assert_allclose(out["Np"], numd / dend[0], rtol=1e-6, atol=1e-9 * max(abs(numd)))
    # The two Diophantine identities.
    one = np.zeros(2 * n + 4)
    one[0] = 1.0
    for a, x, b, y in (("Np", "N1", "Dr", "Q1"), ("Np", "N2", "Dp", "Dc")):
        lhs = np.polyadd(np.convolve(out[a], out[x])[::-1], np.convolve(out[b], out[y])[::-1])[::-1]
        np.testing.assert_allclose(np.pad(lhs, (0, len(one) - len(lhs))), one, atol=1e-8)
    assert out["controllable"] and out["observable"]


def test_a_two_mass_loop_has_the_couplings_zeros():
    cfg = make(dict(TWO_MASS), friction="omit")
    num = np.array(numeric_design(cfg)["Tf"]["num"])
    p = cfg.plant.parameters
    np.testing.assert_allclose(num / num[0], [1, p["c"] / p["J_l"], p["k"] / p["J_l"]], rtol=1e-6)


@pytest.mark.parametrize("loop", ["velocity", "position"])
@pytest.mark.parametrize("method", ["settling", "itae"])
def test_the_rigid_description_reproduces_the_rigid_twin(loop, method):
    rigid = numeric_design(make(dict(RIGID), loop=loop, method=method))
    custom = numeric_design(make({**RIGID, **RIGID_TEXT}, loop=loop, method=method))
    K = rigid["K"] if loop == "velocity" else rigid["K"][::-1]          # rigid: [K1 on v, K2 on q]
    np.testing.assert_allclose(custom["K"], K, rtol=1e-9)
    assert custom["states"] == (("v",) if loop == "velocity" else ("q", "v"))
    for key in ("wn", "Np", "Dp", "N1", "Q1", "N2", "Dc"):
        np.testing.assert_allclose(custom[key], rigid[key], rtol=1e-8, atol=1e-12, err_msg=key)
    np.testing.assert_allclose(custom["Tf"]["den"], rigid["Tf"]["den"], rtol=1e-9)
    assert custom["zeta"] == rigid["zeta"] or math.isclose(custom["zeta"], rigid["zeta"])
    assert set(custom) == set(rigid) | {"states"}


@settings(max_examples=DESIGN_EXAMPLES)
@given(J_l=st.floats(0.002, 0.02), k=st.floats(5.0, 200.0), c=st.floats(0.0, 0.05),
       rho=st.sampled_from([2.0, 5.0, 8.0]))
def test_random_two_mass_designs_place_their_repeated_poles(J_l, k, c, rho):
    plant = {**TWO_MASS, "J_l": J_l, "k": k, "c": c}
    cfg = with_pole_ratio(make(plant, friction="omit"), rho)
    out = numeric_design(cfg)
    roots = np.roots(out["target"]["den"])
    assert np.sum(np.isclose(roots.real, -rho * out["wn"], rtol=1e-4)) == 2   # (s + rho wn)^2
    model = linearize_at_rest(cfg.plant.description, {**cfg.plant.parameters, "lam": 1.0}, "omit").loop("q")
    char = np.poly(model.A - model.B @ np.array(out["K"]).reshape(1, 4))
    np.testing.assert_allclose(char, out["target"]["den"], rtol=1e-7)


def test_the_viscous_deadbeat_model_forms_tf_without_friction():
    design = numeric_design(make(dict(CURRENT), deadbeat_model="design"))
    viscous = numeric_design(make(dict(CURRENT), deadbeat_model="viscous"))
    assert viscous["K"] == design["K"] and viscous["Tf"]["den"] != design["Tf"]["den"]
    omit = numeric_design(make(dict(CURRENT), friction="omit", deadbeat_model="design"))
    assert not np.allclose(omit["K"], design["K"])


def test_the_refusals_of_the_described_design():
    with pytest.raises(ConfigError, match="velocity loop keeps the position state.*q, q_l"):
        numeric_design(make(dict(TWO_MASS), loop="velocity"))
    with pytest.raises(ConfigError, match="settling_rule = 'exact' only"):
        numeric_design(make(dict(TWO_MASS), settling_rule="thesis"))
    with pytest.raises(ConfigError, match="explicit gains"):
        numeric_design(config_from_dict({"plant": dict(TWO_MASS), "design": {"loop": "position"}}))
    three = {**RIGID, "structure": "custom",
             "equations": ["diff(q, t) = v", "diff(q_2, t) = v_2", "diff(q_3, t) = v_3",
                           "J*diff(q, t, 2) = u - k*(q - q_2)",
                           "J*diff(q_2, t, 2) = k*(q - q_2) - k*(q_2 - q_3)",
                           "J*diff(q_3, t, 2) = k*(q_2 - q_3) - Fv*v_3 - friction(v)"],
             "states": ["q", "v", "q_2", "v_2", "q_3", "v_3"], "input": "u", "outputs": ["q"], "k": 10.0}
    with pytest.raises(ConfigError, match="order 7 .*up to order 6"):
        numeric_design(make(three))
    no_v = {**RIGID, "equations": ["diff(x, t) = w", "J*diff(x, t, 2) = u - Fv*w"],
            "states": ["x", "w"], "input": "u", "outputs": ["x"]}
    with pytest.raises(ConfigError, match="output 'q', which is not one of plant.outputs"):
        numeric_design(make(no_v))
    with pytest.raises(ConfigError, match="output 'v', which is not one of plant.outputs"):
        numeric_design(make({**RIGID, **RIGID_TEXT, "outputs": ["q"]}, loop="velocity"))


def test_an_uncontrollable_loop_is_a_parameter_error():
    with pytest.raises(ParameterError, match="not controllable at these parameter values"):
        numeric_design(make({**TWO_MASS, "k": 0.0, "c": 0.0}))


# ----------------------------------------------------------------------- against SymPy's reading
NONLINEAR = {"equations": ["diff(q, t) = v", "diff(q_l, t) = v_l",
                           "J*diff(q, t, 2) + m*sin(q)*cos(q_l) = u - k*tanh(q - q_l) - Fv*v*exp(q) - friction(v)",
                           "J_l*diff(q_l, t, 2) - c*Abs(v)*v = k*sinh(q - q_l)/(1 + q**2) - Fv_l*atan(v_l)"],
             "states": ["q", "v", "q_l", "v_l"], "input": "u", "outputs": ["q", "v"],
             "signs": {"J_l": "positive"}}


@functools.cache
def sympy_reading(model):
    """SymPy's linearization of NONLINEAR (the symbolic side; slow, so once per model)."""
    from symdesign.symbolic.plants.linearization import linearize_description
    return linearize_description(description_from_data(NONLINEAR, extra=EXTRA), model)


EXTRA = ("J_l", "k", "c", "Fv_l", "m")


@settings(max_examples=EXAMPLES)
@given(vals=st.fixed_dictionaries({"J": positive, "Fc": st.floats(1e-3, 20.0), "Fv": nonnegative,
                                   "J_l": positive, "k": nonnegative, "c": nonnegative,
                                   "Fv_l": nonnegative, "m": positive}),
       lam=positive, model=st.sampled_from(["omit", "tanh", "lugre"]))
def test_the_twin_reads_the_equations_as_sympy_does(vals, lam, model):
    desc = description_from_data(NONLINEAR, extra=EXTRA)
    numbers = {**vals, "lam": lam, "sigma0": 1e3, "sigma1": 3.0}
    lp = linearize_at_rest(desc, numbers, model)
    ss = sympy_reading(model)
    subs = {sym: numbers[sym.name] for sym in ss.A.free_symbols | ss.B.free_symbols}
    assert lp.states == ss.states
    np.testing.assert_allclose(lp.A, np.array(ss.A.xreplace(subs).evalf(), dtype=float), rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(lp.B, np.array(ss.B.xreplace(subs).evalf(), dtype=float), rtol=1e-12)
    for y in ("q", "v"):
        assert lp.loop(y).states == ss.output(y).reduced().states


def test_a_velocity_loop_in_the_deflection_holds_a_velocity():
    deflection = {**RIGID, "J_l": 0.0069, "k": 40.0, "c": 0.01, "Fv_l": 0.0,
                  "equations": ["diff(d, t) = v - v_l",
                                "J*diff(v, t) = u - k*d - c*(v - v_l) - Fv*v - friction(v)",
                                "J_l*diff(v_l, t) = k*d + c*(v - v_l) - Fv_l*v_l"],
                  "states": ["d", "v", "v_l"], "input": "u", "outputs": ["v"]}
    out = numeric_design(make(deflection, loop="velocity"))
    assert out["states"] == ("d", "v", "v_l") and len(out["Tf"]["den"]) == 5
    num, den = out["Tf"]["num"], out["Tf"]["den"]
    assert math.isclose(num[-1] / den[-1], 1.0, rel_tol=1e-9)
