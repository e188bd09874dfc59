"""The exact simulator steps by samples: its events and samples do not depend on the
output resolution, and they agree with an independent event-located integration."""

from __future__ import annotations

import glob
import math
from dataclasses import replace

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.integrate import solve_ivp

from symdesign import load_config
from symdesign.config import config_from_dict
from symdesign.sim.exact import (
    STEP_DISTURBANCE,
    Scenario,
    SimulationError,
    reference_function,
    simulate,
)
from symdesign.sim.loader import generated_controller
from symdesign.sim.trajectory import STICK

#: A stiff position loop against the step disturbance: the axis hunts at rest in micro
#: stick-slip (a hundred events a second).
HUNTING = ("examples/position_settling.toml", ["design.Pp=3000"])
#: A hunt that dies out, down to velocities at the rounding level of the state.
HUNTING_DECAYING = ("examples/position_settling.toml", ["design.controller=pole_placement"])
FAST_VELOCITY = ("benchmarks/fast_velocity.toml", [])


def ivp_reference(cfg, ctl, scenario: Scenario, *, rtol: float = 1e-12) -> dict:
    """The hybrid loop written out for ``solve_ivp`` (DOP853, events), independently of
    the simulator's augmented state: ``J q'' = u + d - Fc sgn(v) - Fv v`` with sticking,
    the continuous inner loop ``w' = Pv (rv - v)``, ``u = w - K1 v - K2 q`` or the
    controller's digital ``inner_step`` held over ``Ti``; the step disturbance or none.
    Returns the sampled outputs and the events ``(t, old mode, new mode)``."""
    J, Fc, Fv = cfg.plant.J, cfg.plant.Fc, cfg.plant.Fv
    position = cfg.design.loop == "position"
    K1 = float(ctl.K_0)
    K2 = float(ctl.K_1) if position else 0.0
    Pv = float(ctl.Pv)
    Pp = float(ctl.Pp) if position else 0.0
    d = STEP_DISTURBANCE if scenario.disturbance == "step" else 0.0
    assert scenario.disturbance in ("none", "step")
    digital = scenario.inner == "digital"
    T, ratio = cfg.design.sample_time, cfg.design.inner_ratio
    h = T / ratio if digital else T
    steps = ratio if digital else 1
    n = int(math.floor(scenario.duration / T + 1e-9))
    r_of = reference_function(cfg)
    held = {"c": 0.0, "u": 0.0}

    def force(x):
        if digital:
            return held["u"] + d
        return x[2] - K1 * x[1] - K2 * x[0] + d

    def rhs(mode):
        def f(t, x):
            c = held["c"]
            rv = Pp * (c - x[0]) if position else c
            dw = [] if digital else [Pv * (rv - (0.0 if mode == 0 else x[1]))]
            if mode == 0:
                return [0.0, 0.0, *dw]
            return [x[1], (force(x) - mode * Fc - Fv * x[1]) / J, *dw]
        return f

    def at_rest(x):
        F = force(x)
        if abs(F) <= Fc:
            return 0
        return 1 if F > 0 else -1

    def event_functions(mode, t_start, order):
        if mode == 0:
            def hi(t, x):
                return force(x) - Fc
            def lo(t, x):
                return force(x) + Fc
            hi.terminal, hi.direction = True, 1
            lo.terminal, lo.direction = True, -1
            return [hi, lo]
        def g(t, x):                       # v, with the zero it starts at divided out
            s = t - t_start
            if order and s <= 0.0:
                return float(mode)
            return x[1] / s**order if order else x[1]
        g.terminal, g.direction = True, -mode
        return [g]

    x = np.zeros(2 if digital else 3)
    # Absolute tolerances below the reference's scale (q, v) and the force's (w).
    scale = max(abs(cfg.reference.amplitude), 1e-300)
    atol = np.array([1e-14 * scale, 1e-14 * scale] + ([] if digital else [1e-14]))
    mode, events, yk = 0, [], []
    ctl.reset()
    for k in range(n + 1):
        t = k * T
        y = float(x[0] if position else x[1])
        yk.append(y)
        held["c"] = float(ctl.outer_step(r_of(t), y))
        if k == n:
            break
        for i in range(steps):
            t0 = t + i * h
            if digital:
                held["u"] = float(ctl.inner_step(held["c"], float(x[0]), float(x[1])))
            order = 0
            if mode == 0:
                new = at_rest(x)
                if new != mode:
                    events.append((t0, mode, new))
                    mode, order = new, 1
            s, t1 = t0, t0 + h
            while t1 - s > 1e-13 * T:
                sol = solve_ivp(rhs(mode), (s, t1), x, method="DOP853", rtol=rtol, atol=atol,
                                events=event_functions(mode, s, order))
                x = np.array(sol.y[:, -1])
                if sol.status != 1:
                    break
                s = float(sol.t[-1])
                x[1] = 0.0
                if mode == 0:
                    new, order = (1 if force(x) > 0 else -1), 2
                else:
                    new = at_rest(x)
                    order = 0 if new == 0 else 1
                events.append((s, mode, new))
                mode = new
    return {"yk": np.array(yk), "events": events}


def _relative(a, b) -> float:
    return float(np.max(np.abs(np.asarray(a) - np.asarray(b))) / max(np.max(np.abs(b)), 1e-300))


def _run(case, overrides=(), **scenario):
    path, sets = case
    cfg = load_config(path, [*sets, *overrides])
    return cfg, generated_controller(cfg), Scenario(**scenario)


@pytest.mark.parametrize("case, disturbance, inner, duration", [
    (HUNTING, "step", "continuous", 1.0),
    (HUNTING, "step", "digital", 0.5),
    (HUNTING_DECAYING, "step", "continuous", 0.5),
    (FAST_VELOCITY, "none", "continuous", 3.5),
    (FAST_VELOCITY, "none", "digital", 2.0),
])
def test_events_and_samples_do_not_depend_on_the_resolution(case, disturbance, inner, duration):
    cfg, ctl, _ = _run(case)
    runs = [simulate(cfg, ctl, Scenario(disturbance=disturbance, duration=duration, inner=inner,
                                        resolution=res)) for res in (1, 40, 400)]
    base = runs[0]
    assert len(base.events) >= 2 and np.any(base.mode == STICK)
    T = cfg.design.sample_time
    for tr in runs[1:]:
        assert [e[1:] for e in tr.events] == [e[1:] for e in base.events]
        assert max(abs(a[0] - b[0]) for a, b in zip(tr.events, base.events)) <= 1e-12 * T
        for key in ("yk", "ck", "uk", "qk", "vk"):
            np.testing.assert_array_equal(getattr(tr, key), getattr(base, key))
    # The dense output holds every event, in order, at each resolution.
    for tr, res in zip(runs, (1, 40, 400)):
        assert np.all(np.diff(tr.t) >= 0)
        inside = {e[0] for e in tr.events if e[0] % (T / (1 if inner == "continuous" else
                                                           cfg.design.inner_ratio)) != 0.0}
        assert inside <= set(tr.t.tolist())
        assert tr.info["dense_step"] == pytest.approx(T / (cfg.design.inner_ratio
                                                           * max(1, -(-res // cfg.design.inner_ratio))))


def test_the_hunting_run_hunts():
    cfg, ctl, sc = _run(HUNTING, disturbance="step", duration=1.0)
    tr = simulate(cfg, ctl, sc)
    late = [e for e in tr.events if e[0] > 0.5]
    assert len(late) >= 40                           # micro stick-slip at rest
    assert float(np.ptp(tr.qk[60:])) < 1e-2 * abs(float(tr.qk[-1]))


def _examples():
    out = []
    for path in sorted(glob.glob("examples/*.toml")):
        if path.endswith("generated.toml"):
            continue
        if not load_config(path).plant.is_rigid:
            continue                # a described plant: designed, not simulated yet (docs/plants.md)
        out.append(path)
    return out


@pytest.mark.parametrize("path", _examples())
@pytest.mark.parametrize("inner", ["continuous", "digital"])
def test_every_example_agrees_with_an_event_located_integration(path, inner):
    # The exact simulator's friction law is Coulomb's: the LuGre examples' controllers run
    # on the Coulomb plant of their J, Fc, Fv.
    cfg = load_config(path)
    ctl = generated_controller(cfg)
    cfg = replace(cfg, plant=replace(cfg.plant, model="coulomb"))
    for dist in ("none", "step"):
        sc = Scenario(disturbance=dist, duration=0.3, inner=inner)
        try:
            tr = simulate(cfg, ctl, sc)
        except SimulationError as exc:
            # The LuGre position design is unstable on the Coulomb plant: so is the reference.
            assert "diverged" in str(exc) and path.endswith("_lugre.toml")
            ref = ivp_reference(cfg, generated_controller(cfg), replace(sc, duration=0.02))
            assert np.max(np.abs(ref["yk"])) > 1e6 * abs(cfg.reference.amplitude)
            continue
        ref = ivp_reference(cfg, generated_controller(cfg), sc)
        assert _relative(tr.yk, ref["yk"]) <= 1e-9, (path, dist)
        assert [e[1:] for e in tr.events] == [e[1:] for e in ref["events"]]


def test_the_hunting_run_agrees_with_an_event_located_integration():
    cfg, ctl, sc = _run(HUNTING, disturbance="step", duration=0.4)
    tr = simulate(cfg, ctl, sc)
    ref = ivp_reference(cfg, generated_controller(cfg), sc)
    assert len(tr.events) > 20
    assert [e[1:] for e in tr.events] == [e[1:] for e in ref["events"]]
    # A breakaway at rest is ill-conditioned in time (the force creeps up to Fc), so the
    # event times agree less closely than the samples.
    assert max(abs(a[0] - b[0]) for a, b in zip(tr.events, ref["events"])) <= 1e-6 * cfg.design.sample_time
    assert _relative(tr.yk, ref["yk"]) <= 1e-9


def test_no_coulomb_friction_is_the_limit_of_vanishing_friction():
    # At Fc = 0 sticking and slipping meet at F = 0; the run must be the limit Fc -> 0.
    # (The independent integration below cannot start there: at rest with F = 0 its
    # stick and slip events fire at the same instant, over and over.)
    design = {"loop": "velocity", "Pv": 50.975, "sample_time": 0.01, "settling_time": 0.01}
    ref = {"kind": "step", "amplitude": 1.0}
    ctl = generated_controller(config_from_dict({"plant": {"J": 0.0023, "Fc": 0.28, "Fv": 0.0176},
                                                 "design": design, "reference": ref}))
    runs = {}
    for Fc in (0.0, 1e-9):
        true = config_from_dict({"plant": {"J": 0.001, "Fc": Fc, "Fv": 0.0}, "design": design,
                                 "reference": ref})
        runs[Fc] = simulate(true, ctl, Scenario(duration=0.2, inner="continuous"))
    assert runs[0.0].events == []
    assert _relative(runs[0.0].yk, runs[1e-9].yk) <= 1e-7
    assert float(np.max(np.abs(runs[0.0].yk))) > 0.5          # it moved


@settings(max_examples=max(2, settings().max_examples // 20))
@given(J=st.floats(0.001, 0.01), Fc=st.floats(1e-3, 0.6), Fv=st.floats(0.0, 0.05),
       loop=st.sampled_from(["velocity", "position"]), inner=st.sampled_from(["continuous", "digital"]),
       disturbance=st.sampled_from(["none", "step"]), kind=st.sampled_from(["step", "sine"]))
def test_random_plants_agree_with_an_event_located_integration(J, Fc, Fv, loop, inner, disturbance,
                                                               kind):
    design = {"loop": loop, "Pv": 50.975, "sample_time": 0.01, "settling_time": 0.01}
    if loop == "position":
        design["Pp"] = 1500.0
    base = config_from_dict({"plant": {"J": 0.0023, "Fc": 0.28, "Fv": 0.0176}, "design": design,
                             "reference": {"kind": kind, "amplitude": 1.0, "omega": 6.0}})
    ctl = generated_controller(base)             # designed for the nominal plant
    true = config_from_dict({"plant": {"J": J, "Fc": Fc, "Fv": Fv}, "design": design,
                             "reference": {"kind": kind, "amplitude": 1.0, "omega": 6.0}})
    sc = Scenario(disturbance=disturbance, duration=0.2, inner=inner)
    try:
        tr = simulate(true, ctl, sc)
    except Exception as exc:                        # an unstable perturbed loop: nothing to compare
        assert "diverged" in str(exc)
        return
    ref = ivp_reference(true, generated_controller(base), sc)
    assert _relative(tr.yk, ref["yk"]) <= 1e-9
