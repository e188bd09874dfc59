"""The loop design of described plants (docs/plants.md): two_mass's position loop and
rigid_current's velocity and position loops, checked against numpy and scipy for random
parameters, with the repeated placed poles (s + rho wn)^m."""

from __future__ import annotations

import numpy as np
import pytest
import scipy.signal
from hypothesis import given, settings
from hypothesis import strategies as st

from symdesign import load_config
from symdesign.config import config_from_dict
from symdesign.designs.closed_form import closed_form_design
from symdesign.designs.settling import placed_settling_time, placed_step_metrics
from symdesign.errors import ConfigError, UnplaceableLoopError
from symdesign.symbolic.cache import derive

TWO_MASS = {"J": 0.0023, "Fc": 0.28, "Fv": 0.0176, "structure": "two_mass", "J_l": 0.0069,
            "k": 177.0, "c": 0.02, "Fv_l": 0.0}
RIGID_CURRENT = {"J": 1.0e-5, "Fc": 0.005, "Fv": 1.0e-5, "structure": "rigid_current", "L": 0.5e-3,
                 "R": 1.5, "Kt": 0.03, "Ke": 0.03}
#: (plant, loop, settling time, sample time, feedback states)
CASES = {
    "two_mass-position": (TWO_MASS, "position", 0.1, 0.01, ("q", "v", "q_l", "v_l")),
    "rigid_current-velocity": (RIGID_CURRENT, "velocity", 0.05, 0.005, ("v", "i")),
    "rigid_current-position": (RIGID_CURRENT, "position", 0.05, 0.005, ("q", "v", "i")),
}


def _config(case: str, plant: dict | None = None, **design) -> object:
    base, loop, ts, T, _ = CASES[case]
    d = {"loop": loop, "friction": "tanh", "settling_time": ts, "sample_time": T, **design}
    return config_from_dict({"plant": {**base, **(plant or {})}, "design": d})


@pytest.fixture(scope="module")
def derivations():
    """One derivation per case (the three cost ~20 s together on a cold cache)."""
    return {case: derive(_config(case, Pv=1.0, Pp=1.0).structure()) for case in CASES}


def _closed_loop(dsg) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``(Acl, Bcl, Ccl)`` of the hierarchical loops built in numpy from ``A, B, K``."""
    A, B = np.array(dsg.A), np.array(dsg.B)
    K = np.array(dsg.K)[None, :]
    n = A.shape[0]
    iv = dsg.states.index("v")
    Acl = np.zeros((n + 1, n + 1))
    Acl[:n, :n] = A - B @ K
    Acl[:n, n] = B[:, 0]
    Acl[n, iv] = -dsg.Pv
    Bcl = np.zeros((n + 1, 1))
    y = dsg.states.index("q" if dsg.config.design.loop == "position" else "v")
    if dsg.config.design.loop == "position":
        Acl[n, y] -= dsg.Pv * dsg.Pp
        Bcl[n, 0] = dsg.Pv * dsg.Pp
    else:
        Bcl[n, 0] = dsg.Pv
    Ccl = np.zeros((1, n + 1))
    Ccl[0, y] = 1.0
    return Acl, Bcl, Ccl


def _feedback_step(dsg, samples: int) -> np.ndarray:
    """The sampled loop ``Dp y = Np c``, ``Dc c = N1 r - N2 y`` on a unit step, sample by sample."""
    Np, Dp, N1, N2, Dc = (np.array(getattr(dsg, k)) for k in ("Np", "Dp", "N1", "N2", "Dc"))
    r, y, c = np.ones(samples), np.zeros(samples), np.zeros(samples)

    def past(x, coeffs, k, start):
        return sum(coeffs[j] * x[k - j] for j in range(start, len(coeffs)) if k - j >= 0)

    for k in range(samples):
        y[k] = past(c, Np, k, 1) - past(y, Dp, k, 1)           # Np(0) = 0, Dp(0) = 1
        c[k] = past(r, N1, k, 0) - past(y, N2, k, 0) - past(c, Dc, k, 1)
    return y


def _check_design(dsg, states) -> None:
    assert dsg.states == states and len(dsg.K) == len(states)
    A, B, K = np.array(dsg.A), np.array(dsg.B), np.array(dsg.K)[None, :]
    target = np.array(dsg.target)
    # eig(A - B K) at the target's roots: the characteristic polynomials agree (repeated
    # roots make eigenvalues ill-conditioned, not the polynomial), and so do the roots.
    char = np.poly(A - B @ K)
    scale = np.abs(target) + np.abs(np.poly(A)) + 1e-300
    assert np.all(np.abs(char - target) <= 1e-8 * scale), (char, target)
    eig = np.sort_complex(np.linalg.eigvals(A - B @ K))
    roots = np.sort_complex(np.roots(target))
    assert np.allclose(eig, roots, rtol=2e-4, atol=0), (eig, roots)
    # Tf: unit DC gain; poles and zeros of the numpy closed loop.
    num, den = np.array(dsg.Tf_num), np.array(dsg.Tf_den)
    assert den[0] == 1.0 and abs(num[-1] / den[-1] - 1.0) < 1e-9
    Acl, Bcl, Ccl = _closed_loop(dsg)
    assert np.allclose(np.poly(Acl), den, rtol=1e-7, atol=0)
    w = np.sqrt(abs(den[-1])) ** (1.0 / 2)                     # points near the loop's scale
    for s in (1j * w, 0.3 * w + 2j * w, -0.5 * w + 0.7j * w):
        G = (Ccl @ np.linalg.solve(s * np.eye(len(Acl)) - Acl, Bcl))[0, 0]
        assert abs(np.polyval(num, s) / np.polyval(den, s) - G) <= 1e-7 * abs(G)
    # Np / Dp: the ZOH of Tf as scipy computes it.
    numd, dend, _ = scipy.signal.cont2discrete((num, den), dsg.T, method="zoh")
    numd = np.ravel(numd)[-len(dsg.Np):]
    assert np.allclose(dsg.Dp, dend, rtol=1e-7, atol=1e-12)
    assert np.allclose(dsg.Np, numd, rtol=1e-6, atol=1e-10 * np.max(np.abs(numd)))
    # The deadbeat identities, and the sampled loop at the reference after deg(Q1 Nr) + 1.
    one = np.zeros(len(dsg.Np) + len(dsg.N2) - 1)
    one[0] = 1.0
    fb = np.polyadd(np.convolve(dsg.Np, dsg.N2)[::-1], np.convolve(dsg.Dp, dsg.Dc)[::-1])[::-1]
    assert np.allclose(fb[:len(one)], one, atol=1e-8) and np.allclose(fb[len(one):], 0, atol=1e-8)
    tr = np.polyadd(np.convolve(dsg.Np, dsg.N1)[::-1], np.convolve(dsg.Dr, dsg.Q1)[::-1])[::-1]
    assert abs(tr[0] - 1.0) < 1e-8 and np.allclose(tr[1:], 0.0, atol=1e-8)
    reach = len(np.convolve(dsg.Q1, dsg.Nr))                   # deg(Q1 Nr) + 1
    y = _feedback_step(dsg, reach + 8)
    assert abs(y[reach - 1] - 1.0) > 1e-9                      # not earlier
    assert np.allclose(y[reach:], 1.0, atol=1e-7)


@pytest.mark.parametrize("case", CASES)
def test_the_examples_parameters_design(derivations, case):
    dsg = closed_form_design(_config(case, Pv=2.0 if "two" in case else 0.2, Pp=50.0),
                             derivation=derivations[case])
    _check_design(dsg, CASES[case][4])
    # wn = tau_P / Ts: the placed polynomial alone settles (2 %) at Ts.
    assert abs(dsg.achieved["placement_settling_time"] - CASES[case][2]) < 1e-9 * CASES[case][2]


@settings(max_examples=6)
@given(case=st.sampled_from(sorted(CASES)), scale=st.lists(st.floats(0.5, 2.0), min_size=5, max_size=5),
       rho=st.floats(1.5, 8.0), gains=st.tuples(st.floats(-0.5, 0.5), st.floats(-0.5, 0.5)))
def test_random_parameters_place_and_discretize(derivations, case, scale, rho, gains):
    base = CASES[case][0]
    names = [k for k in base if k not in ("structure", "Fc")]
    plant = {name: base[name] * f for name, f in zip(names, scale)}
    pv = (2.0 if "two" in case else 0.2) * 10 ** gains[0]
    cfg = _config(case, plant, Pv=pv, Pp=50.0 * 10 ** gains[1], pole_ratio=rho)
    dsg = closed_form_design(cfg, derivation=derivations[case])
    _check_design(dsg, CASES[case][4])


def test_the_itae_polynomial_of_order_three_is_placed():
    dsg = closed_form_design(_config("rigid_current-position", Pv=0.2, Pp=50.0, method="itae"))
    assert dsg.target[1:] == pytest.approx([1.75 * dsg.wn, 2.15 * dsg.wn**2, dsg.wn**3], rel=1e-12)
    assert dsg.zeta is None
    _check_design(dsg, ("q", "v", "i"))


def test_the_loop_takes_the_design_number_of_the_settling_rule():
    # For n = 1 and the position loop's n = 2 tau_P is today's closed-form rule.
    assert placed_settling_time("velocity", "settling", [1.0, 1.0]) == pytest.approx(np.log(50.0), rel=1e-15)
    assert placed_step_metrics([1.0, 1.4, 1.0])[0] == pytest.approx(
        placed_settling_time("position", "itae", [1.0, 1.4, 1.0]), rel=1e-9)
    # (s + 1)^3: y = 1 - e^-t (1 + t + t^2/2), its 2 % crossing by bisection.
    from scipy.optimize import brentq
    exact = brentq(lambda t: np.exp(-t) * (1 + t + t * t / 2) - 0.02, 1.0, 20.0, xtol=1e-15)
    assert placed_step_metrics([1.0, 3.0, 3.0, 1.0])[0] == pytest.approx(exact, rel=1e-12)


def test_two_mass_without_a_spring_is_not_placeable(derivations):
    cfg = _config("two_mass-position", {"k": 0.0}, Pv=2.0, Pp=50.0)
    with pytest.raises(UnplaceableLoopError, match="not controllable"):
        closed_form_design(cfg, derivation=derivations["two_mass-position"])


def test_a_velocity_loop_through_a_spring_and_the_thesis_rule_are_refused():
    with pytest.raises(ConfigError, match="q, q_l"):
        closed_form_design(config_from_dict({"plant": TWO_MASS, "design": {"loop": "velocity"}}))
    with pytest.raises(ConfigError, match="settling_rule = 'exact'"):
        _config("rigid_current-velocity", settling_rule="thesis").structure()


def test_the_examples_design_with_tuned_gains(derivations):
    for path, case in (("examples/two_mass_position.toml", "two_mass-position"),
                       ("examples/rigid_current.toml", "rigid_current-position")):
        dsg = closed_form_design(load_config(path), derivation=derivations[case])
        assert dsg.tuning is not None and dsg.achieved["overshoot"] <= 5.0 + 1e-9
        assert dsg.to_dict()["states"] == list(CASES[case][4])
        _check_design(dsg, CASES[case][4])


def test_batch_design_refuses_a_described_plant_in_one_line():
    from symdesign.designs.batch import batch_design
    with pytest.raises(ConfigError, match="batch_design cannot run on it"):
        batch_design(_config("rigid_current-velocity", Pv=0.2), {"J": [1e-5, 2e-5]})


def test_the_viscous_deadbeat_model_forms_tf_with_the_omit_model_and_the_same_gains():
    viscous = closed_form_design(_config("rigid_current-position", Pv=0.2, Pp=50.0,
                                         deadbeat_model="viscous"))
    omit = closed_form_design(_config("rigid_current-position", Pv=0.2, Pp=50.0, friction="omit"))
    A0, B = np.array(omit.A), np.array(viscous.B)
    assert not np.allclose(A0, viscous.A)                       # tanh's damping is left out
    K = np.array(viscous.K)[None, :]
    Acl = np.zeros((4, 4))
    Acl[:3, :3] = A0 - B @ K
    Acl[:3, 3] = B[:, 0]
    Acl[3, 1], Acl[3, 0] = -viscous.Pv, -viscous.Pv * viscous.Pp
    assert np.allclose(np.poly(Acl), viscous.Tf_den, rtol=1e-9, atol=0)
    assert abs(viscous.Tf_num[-1] / viscous.Tf_den[-1] - 1.0) < 1e-12
    numd, dend, _ = scipy.signal.cont2discrete((viscous.Tf_num, viscous.Tf_den), viscous.T, method="zoh")
    assert np.allclose(viscous.Dp, dend, rtol=1e-7, atol=1e-12)


def test_the_rigid_axis_written_as_a_description_designs_as_the_rigid_axis():
    rigid = {"J": 0.0023, "Fc": 0.28, "Fv": 0.0176}
    custom = {**rigid, "equations": ["diff(q, t) = v", "J*diff(q, t, 2) = u - Fv*v - friction(v)"],
              "states": ["q", "v"], "input": "u", "outputs": ["q", "v"]}
    design = {"loop": "velocity", "friction": "tanh", "Pv": 50.975, "settling_time": 0.01}
    a = closed_form_design(config_from_dict({"plant": rigid, "design": design}))
    b = closed_form_design(config_from_dict({"plant": custom, "design": design}))
    assert a.states == () and b.states == ("v",)
    assert b.wn == pytest.approx(a.wn, rel=1e-15)
    for key in ("K", "target", "Tf_num", "Tf_den", "Np", "Dp", "N1", "Q1", "N2", "Dc"):
        assert np.allclose(getattr(b, key), getattr(a, key), rtol=1e-10, atol=0), key
    assert "states" not in a.to_dict() and b.to_dict()["states"] == ["v"]
