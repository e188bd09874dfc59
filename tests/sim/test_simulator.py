"""The hybrid simulator against exact solutions and python-control."""

import math

import control
import numpy as np
import pytest
from scipy.integrate import solve_ivp

from symdesign import load_config
from symdesign.config import config_from_dict
from symdesign.sim.exact import Scenario, SimulationError, simulate
from symdesign.sim.loader import generated_controller
from symdesign.sim.trajectory import STICK

PLANT = {"J": 0.0023, "Fc": 0.28, "Fv": 0.0176}


class ConstantForce:
    """A 'controller' that applies u(t) = f(t) at every inner sample (no continuous inner
    loop); ``at(cfg)`` gives it the configuration's loop and rates."""

    loop, T, Ti, inner_ratio = "velocity", 0.01, 0.0005, 20
    K, Pv, Pp = (), None, None

    def __init__(self, f):
        self.f = f
        self.t = 0.0
        self.dt = None

    def at(self, cfg):
        d = cfg.design
        self.loop, self.T, self.Ti, self.inner_ratio = d.loop, d.sample_time, d.inner_period, d.inner_ratio
        self.dt = d.inner_period
        return self

    def reset(self):
        self.t = 0.0

    def outer_step(self, r, y):
        return 0.0

    def inner_step(self, c, q, v):
        u = self.f(self.t)
        self.t += self.dt
        return u


def open_loop(f, *, duration, plant=PLANT, T=0.01, inner=0.0005):
    cfg = config_from_dict({"plant": plant, "design": {"loop": "velocity", "Pv": 1.0,
                                                       "sample_time": T,
                                                       "inner_sample_time": inner}})
    ctl = ConstantForce(f).at(cfg)
    assert ctl.dt == inner
    return simulate(cfg, ctl, Scenario(duration=duration, inner="digital"))


def test_force_below_coulomb_leaves_body_at_rest():
    tr = open_loop(lambda t: 0.279, duration=0.5)
    assert np.all(tr.v == 0.0) and np.all(tr.q == 0.0)
    assert np.all(tr.mode == STICK)
    np.testing.assert_allclose(tr.friction, 0.279)          # static friction balances u


@pytest.mark.parametrize("u0", [0.3, 0.5, 2.0])
def test_force_above_coulomb_gives_the_exact_velocity(u0):
    J, Fc, Fv = PLANT["J"], PLANT["Fc"], PLANT["Fv"]
    tr = open_loop(lambda t: u0, duration=0.4)
    exact = (u0 - Fc) / Fv * (1 - np.exp(-Fv * tr.t / J))
    np.testing.assert_allclose(tr.v, exact, rtol=1e-12, atol=1e-14 * np.max(exact))


def test_sinusoidal_force_with_sticking_matches_an_independent_integration():
    """A slow sine force that sticks at each reversal, against solve_ivp with events."""
    J, Fc, Fv = PLANT["J"], PLANT["Fc"], PLANT["Fv"]
    amp, w, Ti = 0.6, 2 * math.pi, 0.0005
    # the force is held over each inner sample, as the simulator applies it
    f = lambda t: amp * math.sin(w * Ti * math.floor(t / Ti + 1e-9))
    tr = open_loop(lambda t: amp * math.sin(w * t), duration=1.0, inner=Ti)
    assert np.any(tr.mode == STICK) and len(tr.events) >= 3

    # independent: piecewise integration with events, mode by mode
    t, v, out_t, out_v = 0.0, 0.0, [0.0], [0.0]
    mode = 0
    while t < 1.0 - 1e-12:
        t_next = min(1.0, Ti * (math.floor(t / Ti + 1e-9) + 1))
        u = f(t)
        if mode == 0:
            if abs(u) <= Fc:
                t = t_next
                out_t.append(t)
                out_v.append(0.0)
                continue
            mode = 1 if u > 0 else -1
        ev = lambda s, x: x[0]
        ev.terminal, ev.direction = True, -mode
        rhs = lambda s, x, u=u, mode=mode: [(u - mode * Fc - Fv * x[0]) / J]
        sol = solve_ivp(rhs, (t, t_next), [v],
                        events=ev, rtol=1e-12, atol=1e-15)
        if sol.status == 1:
            t, v, mode = float(sol.t_events[0][0]), 0.0, 0
        else:
            t, v = t_next, float(sol.y[0, -1])
        out_t.append(t)
        out_v.append(v)
    # Compare where both have a point: every inner sample instant (a dense point of both).
    grid = np.arange(0, 1.0 + 1e-12, Ti)
    ours = np.interp(grid, tr.t, tr.v)
    ref = np.interp(grid, out_t, out_v)
    assert np.max(np.abs(ours - ref)) <= 1e-9 * np.max(np.abs(ref))


def _linear_sampled_loop(cfg, ctl, duration):
    """python-control simulation of the same loop with Fc = 0 (continuous inner loop)."""
    J, Fv = cfg.plant.J, cfg.plant.Fv
    K, Pv = ctl.K_0, ctl.Pv
    position = cfg.design.loop == "position"
    if position:
        K2, Pp = ctl.K_1, ctl.Pp
        A = [[0, 1, 0], [-K2 / J, -(Fv + K) / J, 1 / J], [-Pv * Pp, -Pv, 0]]
        B = [[0], [0], [Pv * Pp]]
        C = [[1, 0, 0]]
    else:
        A = [[-(Fv + K) / J, 1 / J], [-Pv, 0]]
        B = [[0], [Pv]]
        C = [[1, 0]]
    sysd = control.sample_system(control.ss(A, B, C, 0), cfg.design.sample_time, "zoh")
    T = cfg.design.sample_time
    n = int(round(duration / T))
    x = np.zeros(len(A))
    ys = []
    ctl.reset()
    for _ in range(n + 1):
        y = float((np.asarray(sysd.C) @ x)[0])
        ys.append(y)
        c = ctl.outer_step(1.0, y)
        x = np.asarray(sysd.A) @ x + np.asarray(sysd.B)[:, 0] * c
    return np.array(ys)


@pytest.mark.parametrize("example", ["velocity_settling", "position_settling"])
@pytest.mark.parametrize("controller", ["deadbeat", "pole_placement"])
def test_without_coulomb_friction_matches_python_control(example, controller):
    cfg = load_config(f"examples/{example}.toml", ["plant.Fc=0", f"design.controller={controller}"])
    ctl = generated_controller(cfg)
    tr = simulate(cfg, ctl, Scenario(duration=0.3, inner="continuous"))
    ref = _linear_sampled_loop(cfg, generated_controller(cfg), 0.3)
    assert np.max(np.abs(tr.yk - ref)) <= 1e-8 * np.max(np.abs(ref))


@pytest.mark.parametrize("example", ["velocity_settling", "position_settling"])
def test_deadbeat_reaches_reference_in_predicted_samples_on_linear_model(example):
    cfg = load_config(f"examples/{example}.toml", ["plant.Fc=0", "design.friction=omit"])
    from symdesign import design
    d = design(cfg)
    tr = simulate(cfg, generated_controller(cfg), Scenario(duration=0.2, inner="continuous"))
    n = len(d.Q1) - 1 + len(d.Nr) - 1 + 1          # the error Q1 Nr ends after deg + 1 samples
    np.testing.assert_allclose(tr.yk[n:], 1.0, rtol=0, atol=1e-9)
    assert abs(tr.yk[n - 1] - 1.0) > 1e-6


def test_nan_controller_stops_and_names_the_sample():
    class Bad(ConstantForce):
        def outer_step(self, r, y):
            self.k = getattr(self, "k", -1) + 1
            return float("nan") if self.k == 3 else 0.0
    ctl = Bad(lambda t: 0.0)
    ctl.dt = 0.0005
    cfg = config_from_dict({"plant": PLANT, "design": {"loop": "velocity", "Pv": 1.0}})
    with pytest.raises(SimulationError, match="k=3"):
        simulate(cfg, ctl, Scenario(duration=0.1, inner="digital"))


@pytest.mark.parametrize("kw", [{"duration": -1.0}, {"disturbance": "gust"}, {"inner": "fast"}])
def test_bad_scenarios(kw):
    with pytest.raises(SimulationError):
        Scenario(**kw)
