"""The exact simulator of described plants: stick-slip at every friction site, against an
independent solve_ivp reference, the rigid axis it reduces to, and its own invariants."""

import math

import numpy as np
import pytest
from scipy.signal import place_poles
from two_mass_reference import reference_run

from symdesign import load_config
from symdesign.config import config_from_dict
from symdesign.errors import ConfigError
from symdesign.sim.described import simulate_described
from symdesign.sim.exact import Scenario, SimulationError, simulate
from symdesign.sim.loader import load_module
from symdesign.sim.scenario import reference_function
from symdesign.sim.trajectory import STICK

POS = "examples/position_settling.toml"
RIGID_CTL = load_module("generated/pos_case1.py")
TWO_MASS = {"structure": "two_mass", "J_l": 0.0069, "k": 40.0, "c": 0.01, "Fv_l": 0.0}


def on_true_plant(true_plant, path=POS):
    data = load_config(path).to_dict()
    data["true_plant"] = true_plant
    return config_from_dict(data)


def samples_of(tr):
    return np.column_stack([tr.yk, tr.uk, tr.qk, tr.vk, tr.statesk["q_l"], tr.statesk["v_l"]])


def assert_agrees(tr, ref, ref_events, tol=1e-8):
    S = samples_of(tr)
    scale = np.maximum(np.abs(ref).max(axis=0), 1.0)
    assert np.all(np.abs(S - ref).max(axis=0) <= tol * scale)
    assert [e[1:] for e in tr.events] == [e[1:] for e in ref_events]
    assert max((abs(a[0] - b[0]) for a, b in zip(tr.events, ref_events)), default=0.0) <= tol


@pytest.mark.parametrize("inner", ["continuous", "digital"])
@pytest.mark.parametrize("disturbance", ["step", "sine"])
def test_a_rigid_design_on_the_two_mass_plant_agrees_with_solve_ivp(inner, disturbance):
    cfg = on_true_plant(TWO_MASS)
    ctl = RIGID_CTL.Controller()
    tr = simulate(cfg, ctl, Scenario(duration=0.3, inner=inner, disturbance=disturbance))
    assert tr.info["plant"] == "two_mass" and len(tr.events) >= 10
    ref, ev = reference_run(cfg.simulated_plant.parameters, RIGID_CTL.Controller(), loop="position",
                            T=ctl.T, ratio=ctl.inner_ratio, duration=0.3, inner=inner,
                            disturbance=disturbance, r_of=reference_function(cfg), K=ctl.K,
                            Pv=ctl.Pv, Pp=ctl.Pp, fb=("v", "q"))
    assert_agrees(tr, ref, ev)


class Pulse:
    """A force of ``F`` for ``width`` seconds, then none (digital inner loop)."""

    loop, T, Ti, inner_ratio = "position", 0.01, 0.0005, 20
    K, Pv, Pp = (), None, None

    def __init__(self, F=0.8, width=0.03):
        self.F, self.width, self.n = F, width, 0

    def reset(self):
        self.n = 0

    def outer_step(self, r, y):
        return 0.0

    def inner_step(self, c, q, v):
        self.n += 1
        return self.F if (self.n - 1) * self.Ti < self.width else 0.0


def test_the_motor_sticks_while_the_load_rings():
    soft = {**TWO_MASS, "k": 4.0, "c": 0.002}
    cfg = on_true_plant(soft)
    tr = simulate(cfg, Pulse(), Scenario(duration=0.6, inner="digital"))
    stuck = tr.site_modes["v"] == STICK
    ringing = stuck & (np.abs(tr.states["v_l"]) > 0.05)
    assert ringing.sum() > 100                            # the load moves, the motor does not
    assert np.all(tr.v[stuck] == 0.0)                     # exactly, not nearly
    # While stuck the motor's position does not change at all.
    runs = np.flatnonzero(np.diff(stuck.astype(int)) == 1) + 1
    for a in runs:
        b = a + np.argmax(~stuck[a:]) if (~stuck[a:]).any() else len(stuck)
        assert np.all(tr.q[a:b] == tr.q[a])
    # The static friction holds the spring's force within Fc.
    assert np.all(np.abs(tr.friction[stuck]) <= cfg.simulated_plant.Fc * (1 + 1e-12))
    ref, ev = reference_run(cfg.simulated_plant.parameters, Pulse(), loop="position", T=0.01,
                            ratio=20, duration=0.6, inner="digital", disturbance="none",
                            r_of=lambda t: 0.0)
    assert_agrees(tr, ref, ev)


def four_state_controller(p, digital=False):
    """Integral state feedback over all four states, placed on the two-mass model."""
    J, Fv, Jl, k, c, Fvl = (p[n] for n in ("J", "Fv", "J_l", "k", "c", "Fv_l"))
    A = np.array([[0, 1, 0, 0], [-k / J, -(c + Fv) / J, k / J, c / J], [0, 0, 0, 1],
                  [k / Jl, c / Jl, -k / Jl, -(c + Fvl) / Jl]])
    B = np.array([0, 1 / J, 0, 0])
    Pp = 20.0
    Aa = np.zeros((5, 5))
    Aa[:4, :4] = A
    Aa[4, 0], Aa[4, 1] = -Pp, -1.0                        # xi' = Pp (c - q) - v
    Ba = np.append(B, 0.0)[:, None]
    F = place_poles(Aa, Ba, [-40.0, -45.0, -50.0, -55.0, -60.0]).gain_matrix[0]
    K, Pv = tuple(float(x) for x in F[:4]), float(-F[4])

    class FourState:
        loop, T, Ti, inner_ratio = "position", 0.01, 0.0005, 20
        states = ("q", "v", "q_l", "v_l")

        def __init__(self):
            self.K, self.Pv, self.Pp = K, Pv, Pp
            self.w = 0.0

        def reset(self):
            self.w = 0.0

        def outer_step(self, r, y):
            return r

        def inner_step(self, c, q, v, q_l, v_l):
            u = self.w - sum(g * x for g, x in zip(self.K, (q, v, q_l, v_l)))
            self.w += self.Ti * self.Pv * (self.Pp * (c - q) - v)
            return u

    return FourState


@pytest.mark.parametrize("inner", ["continuous", "digital"])
def test_a_four_state_feedback_agrees_with_solve_ivp(inner):
    cfg = on_true_plant(TWO_MASS)
    p = cfg.simulated_plant.parameters
    Ctl = four_state_controller(p)
    tr = simulate(cfg, Ctl(), Scenario(duration=0.3, inner=inner, disturbance="step"))
    assert tr.info["plant"] == "two_mass" and len(tr.events) >= 2
    ref, ev = reference_run(p, Ctl(), loop="position", T=0.01, ratio=20, duration=0.3, inner=inner,
                            disturbance="step", r_of=reference_function(cfg), K=Ctl().K,
                            Pv=Ctl().Pv, Pp=Ctl().Pp, fb=Ctl.states, meas=Ctl.states)
    assert_agrees(tr, ref, ev)


def test_a_stiff_coupling_approaches_the_rigid_axis_of_both_inertias():
    base = load_config(POS)
    J = base.plant.J + TWO_MASS["J_l"]
    rigid = simulate(on_true_plant({"J": J}), RIGID_CTL.Controller(), Scenario(duration=0.3))
    errors = []
    for k in (1e4, 1e5, 1e6):
        c = 2 * 0.3 * math.sqrt(k * TWO_MASS["J_l"])          # a moderately damped coupling
        tr = simulate(on_true_plant({**TWO_MASS, "k": k, "c": c}), RIGID_CTL.Controller(),
                      Scenario(duration=0.3))
        assert [e[1:] for e in tr.events] == [e[1:] for e in rigid.events]
        errors.append(float(np.abs(tr.yk - rigid.yk).max()))
    # The difference falls as 1 / k (benchmarks/bench_described.py: 0.045, 0.0043, 0.00043).
    assert errors[1] < errors[0] / 5 and errors[2] < errors[1] / 5 and errors[2] < 1e-3


def test_the_rigid_description_is_the_rigid_simulator():
    rigid_text = {"equations": ["diff(q, t) = v", "J*diff(q, t, 2) = u - Fv*v - friction(v)"],
                  "states": ["q", "v"], "input": "u", "outputs": ["q"]}
    base = load_config(POS)
    for sc in (Scenario(duration=0.3, disturbance="step"),
               Scenario(duration=0.3, inner="digital", disturbance="sine")):
        a = simulate(base, RIGID_CTL.Controller(), sc)
        b = simulate(on_true_plant(rigid_text), RIGID_CTL.Controller(), sc)
        assert b.info["plant"] == "custom" and len(a.events) == len(b.events) >= 2
        np.testing.assert_allclose(b.yk, a.yk, rtol=0, atol=1e-12)
        np.testing.assert_allclose(b.uk, a.uk, rtol=0, atol=1e-9)
        assert [e[1:] for e in a.events] == [e[1:] for e in b.events]
        assert max(abs(x[0] - y[0]) for x, y in zip(a.events, b.events)) <= 1e-12


def test_events_and_samples_do_not_depend_on_the_dense_output():
    cfg = on_true_plant({**TWO_MASS, "k": 4.0, "c": 0.002})
    runs = [simulate_described(cfg, Pulse(), Scenario(duration=0.4, inner="digital", resolution=res))
            for res in (1, 40)]
    runs.append(simulate_described(cfg, Pulse(), Scenario(duration=0.4, inner="digital"), dense=False))
    for tr in runs[1:]:
        assert tr.events == runs[0].events and tr.info["site_events"] == runs[0].info["site_events"]
        assert np.array_equal(samples_of(tr), samples_of(runs[0]))
    coarse, fine, bare = runs
    assert len(fine.t) > len(coarse.t) > len(bare.t) == len(bare.tk)
    assert np.all(np.diff(fine.t) >= 0)
    # The dense points at the samples are the samples.
    at = np.searchsorted(fine.t, fine.tk)
    np.testing.assert_allclose(fine.states["q_l"][at], fine.statesk["q_l"], rtol=0, atol=1e-15)


def test_what_the_described_simulator_refuses():
    cfg = on_true_plant(TWO_MASS)

    class Load(Pulse):
        states = ("q", "theta")
    with pytest.raises(SimulationError, match="measures theta but the simulated plant's states"):
        simulate(cfg, Load(), Scenario(duration=0.1, inner="digital"))
    with pytest.raises(SimulationError, match="Coulomb friction only"):
        simulate(on_true_plant({**TWO_MASS, "model": "stribeck", "Fs": 0.3, "vs": 0.1}),
                 Pulse(), Scenario(duration=0.1, inner="digital"))
    frictionless = {"equations": ["diff(q, t) = v", "J*diff(q, t, 2) = u - Fv*v"],
                    "states": ["q", "v"], "input": "u", "outputs": ["q"]}
    with pytest.raises(SimulationError, match="no friction\\(v\\) on its velocity v"):
        simulate(on_true_plant(frictionless), Pulse(), Scenario(duration=0.1, inner="digital",
                                                                disturbance="step"))
    pendulum = {**frictionless, "kk": 1.0,
                "equations": ["diff(q, t) = v", "J*diff(q, t, 2) = u - kk*sin(q) - friction(v)"]}
    with pytest.raises(ConfigError, match="not linear in the states"):
        simulate(on_true_plant(pendulum), Pulse(), Scenario(duration=0.1, inner="digital"))


def test_two_friction_sites_stick_apart_and_together():
    """Two bodies on a spring, each with Coulomb friction: each site's stick holds its
    velocity exactly at 0 with a force (from the equations written here) within Fc."""
    kk, Fc = 5.0, 0.2
    two_sites = {"J": 0.01, "Fc": Fc, "Fv": 0.0, "states": ["q", "v", "x", "w"], "input": "u",
                 "outputs": ["q"], "m": 0.02, "kk": kk,
                 "equations": ["diff(q, t) = v", "diff(x, t) = w",
                               "J*diff(q, t, 2) = u - kk*(q - x) - friction(v)",
                               "m*diff(x, t, 2) = kk*(q - x) - friction(w)"]}
    tr = simulate(on_true_plant(two_sites), Pulse(0.8, 0.05), Scenario(duration=1.0, inner="digital"))
    sv, sw = tr.site_modes["v"], tr.site_modes["w"]
    x, w = tr.states["x"], tr.states["w"]
    both, only_v, only_w = (sv == 0) & (sw == 0), (sv == 0) & (sw != 0), (sv != 0) & (sw == 0)
    assert both.sum() > 1000 and only_v.sum() > 50 and only_w.sum() > 50
    assert np.all(tr.v[sv == STICK] == 0.0) and np.all(w[sw == STICK] == 0.0)
    spring = kk * (tr.q - x)
    assert np.all(np.abs(spring[sw == STICK]) <= Fc * (1 + 1e-9))            # f_w = kk (q - x)
    assert np.all(np.abs((tr.u - spring)[sv == STICK]) <= Fc * (1 + 1e-9))   # f_v = u - kk (q - x)
    # A slipping site moves in its mode's direction.
    assert np.all(tr.v * sv >= -1e-12) and np.all(w * sw >= -1e-12)
    # The last events: the driven body stops first, the other one after it.
    assert [e[1:] for e in tr.info["site_events"][-2:]] == [("v", -1, 0), ("w", 1, 0)]


def test_the_rigid_path_refuses_a_described_plant():
    from symdesign.sim.exact import simulate_coulomb
    with pytest.raises(SimulationError, match="two_mass plant .* is not the rigid axis"):
        simulate_coulomb(on_true_plant(TWO_MASS), RIGID_CTL.Controller(), Scenario(duration=0.1))
