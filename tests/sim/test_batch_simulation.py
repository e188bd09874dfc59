"""The batched simulation: the same runs as the per-row exact simulator, row for row, and
a row's bits independent of the rows that share its batch."""

from dataclasses import replace

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from symdesign import load_config
from symdesign.errors import ParameterError
from symdesign.sim.batch import coverage, outer_law, simulate_batch
from symdesign.sim.exact import Scenario, SimulationError, simulate
from symdesign.sim.loader import generated_controller

VEL = "examples/velocity_settling.toml"
POS = "examples/position_settling.toml"
SAMPLED = ("yk", "uk", "ck", "qk", "vk")
#: Sampled outputs agree to this, relative to each signal's largest value, on velocity
#: loops.  The position loops stick for long stretches while their integrator creeps
#: the force towards the breakaway: a rounding difference of the held position becomes a
#: difference of the breakaway time divided by that slow slope (measured: up to about
#: 1e-11 relative), so they are held to 1e-9, the exact simulator's own accuracy claim.
#: (A position loop hunting at rest against a step disturbance amplifies it further:
#: measured 1.6e-9 relative on ``position_itae.toml``; docs/sweeps.md.)
TOL = {"velocity": 1e-12, "position": 1e-9}


def _per_row(cfg, ctl, scenario, J, Fc, Fv):
    plant = replace(cfg.simulated_plant, J=float(J), Fc=float(Fc), Fv=float(Fv))
    return simulate(replace(cfg, true_plant=plant), ctl, scenario)


def _same_run(a, b, tol):
    assert [(ev[1], ev[2]) for ev in a.events] == [(ev[1], ev[2]) for ev in b.events]
    for (ta, _, _), (tb, _, _) in zip(a.events, b.events):
        assert abs(ta - tb) <= max(tol * 1e3, 1e-12) * a.T
    assert np.array_equal(a.tk, b.tk) and np.array_equal(a.rk, b.rk)
    for name in SAMPLED:
        x, y = getattr(a, name), getattr(b, name)
        scale = max(float(np.abs(x).max()), 1e-300)
        assert float(np.abs(x - y).max()) <= tol * scale, name
    assert a.t.shape == b.t.shape and np.array_equal(a.mode, b.mode)


def _plants(cfg, n, seed):
    rng = np.random.default_rng(seed)
    p = cfg.plant
    return (p.J * rng.uniform(0.8, 1.2, n), p.Fc * rng.uniform(0.5, 1.5, n),
            p.Fv * rng.uniform(0.5, 1.5, n))


@pytest.mark.parametrize("path, disturbance", [
    (VEL, "step"), (VEL, "sine"), ("examples/velocity_itae.toml", "none"),
    (POS, "sine"), ("examples/position_itae.toml", "none"),
])
def test_batch_equals_the_per_row_simulation(path, disturbance):
    cfg = load_config(path)
    ctl = generated_controller(cfg)
    scenario = Scenario(duration=0.2, disturbance=disturbance)
    J, Fc, Fv = _plants(cfg, 2, 1)
    out = simulate_batch(cfg, ctl, scenario, {"J": J, "Fc": Fc, "Fv": Fv})
    for i, tr in enumerate(out):
        _same_run(_per_row(cfg, ctl, scenario, J[i], Fc[i], Fv[i]), tr, TOL[cfg.design.loop])


@settings(max_examples=4)
@given(j=st.floats(0.5, 2.0), fc=st.floats(0.1, 3.0), fv=st.floats(0.0, 3.0),
       loop=st.sampled_from([VEL, POS]), ref=st.sampled_from(["step", "sine"]))
def test_batch_equals_the_per_row_simulation_on_random_plants(j, fc, fv, loop, ref):
    base = load_config(loop)
    cfg = replace(base, reference=replace(base.reference, kind=ref))
    ctl = generated_controller(base)
    cfg = replace(cfg, design=base.design)
    scenario = Scenario(duration=0.2)
    p = base.plant
    J, Fc, Fv = p.J * j, p.Fc * fc, p.Fv * fv
    tr, = simulate_batch(cfg, ctl, scenario, {"J": [J], "Fc": [Fc], "Fv": [Fv]})
    try:
        ref_run = _per_row(cfg, ctl, scenario, J, Fc, Fv)
    except SimulationError as exc:
        assert isinstance(tr, SimulationError) and str(tr) == str(exc)
        return
    _same_run(ref_run, tr, TOL[base.design.loop])


def test_a_row_does_not_depend_on_its_batch():
    cfg = load_config(POS)
    ctl = generated_controller(cfg)
    scenario = Scenario(duration=0.2, disturbance="step")
    J, Fc, Fv = _plants(cfg, 9, 2)
    whole = simulate_batch(cfg, ctl, scenario, {"J": J, "Fc": Fc, "Fv": Fv})
    for i in (0, 4, 8):
        alone, = simulate_batch(cfg, ctl, scenario, {"J": J[i:i + 1], "Fc": Fc[i:i + 1],
                                                      "Fv": Fv[i:i + 1]})
        mixed = simulate_batch(cfg, ctl, scenario, {"J": J[::-1], "Fc": Fc[::-1], "Fv": Fv[::-1]})
        for other in (alone, mixed[8 - i]):
            assert other.events == whole[i].events
            for name in (*SAMPLED, "t", "u", "v", "q", "c"):
                assert getattr(other, name).tobytes() == getattr(whole[i], name).tobytes()


def test_rows_outside_the_batched_path():
    cfg = load_config(VEL)
    ctl = generated_controller(cfg)
    out = simulate_batch(cfg, ctl, Scenario(duration=0.05), {"Fc": [0.0, 0.3]})
    assert out[0] is None and out[1].events                 # Fc = 0: the per-row path's
    assert coverage(cfg, ctl, Scenario(inner="digital")) == "the digital inner loop"
    with pytest.raises(SimulationError, match="does not cover the digital inner loop"):
        simulate_batch(cfg, ctl, Scenario(inner="digital"), {"J": [0.002]})
    lugre = load_config("examples/velocity_lugre.toml")
    assert "friction law" in coverage(lugre, generated_controller(lugre), Scenario())
    with pytest.raises(ParameterError, match="'lam' is not one of J, Fc, Fv"):
        simulate_batch(cfg, ctl, Scenario(), {"lam": [1.0]})
    with pytest.raises(ParameterError, match="J has 2 values, not 3"):
        simulate_batch(cfg, ctl, Scenario(), {"J": [1.0, 2.0], "Fc": [1.0, 2.0, 3.0]})


def test_outer_law_is_checked_against_the_controller():
    ctl = generated_controller(load_config(POS))
    law = outer_law(ctl)
    assert law is not None and len(law.dc) == 2

    class Limited(type(ctl)):
        def outer_step(self, r, y):
            return min(super().outer_step(r, y), 0.1)        # not the linear law
    assert outer_law(Limited()) is None


def test_a_run_out_of_bounds_gets_the_per_row_error():
    cfg = load_config(VEL)
    ctl = generated_controller(cfg)
    scenario = Scenario(duration=0.001)                      # shorter than one sample
    with pytest.raises(SimulationError) as per_row:
        simulate(cfg, ctl, scenario)
    with pytest.raises(SimulationError) as batched:
        simulate_batch(cfg, ctl, scenario, {"J": [cfg.plant.J]})
    assert str(batched.value) == str(per_row.value)


@pytest.mark.parametrize("path", [VEL, POS])
def test_the_per_row_search_takes_over_what_the_row_search_leaves(path, monkeypatch):
    """Every event the vectorized search would locate left to the per-row search, from
    where the vectorized one stopped: the same runs (the fallback is exact too), and the
    vectorized search agrees with it."""
    import symdesign.sim.batch as batch

    cfg = load_config(path)
    ctl = generated_controller(cfg)
    scenario = Scenario(duration=0.2, disturbance="step")
    J, Fc, Fv = _plants(cfg, 3, 5)
    params = {"J": J, "Fc": Fc, "Fv": Fv}
    fast = simulate_batch(cfg, ctl, scenario, params)
    real = batch._sign_change_rows
    calls = []

    def undecided(c, xmax):
        x, und = real(c, xmax)
        calls.append(int((~np.isnan(x)).sum()))
        return x, und | ~np.isnan(x)            # every crossing found: left to the per-row

    monkeypatch.setattr(batch, "_sign_change_rows", undecided)
    slow = simulate_batch(cfg, ctl, scenario, params)
    assert sum(calls) > 0                       # the vectorized search did find events
    for i in range(3):
        assert fast[i].events and len(fast[i].events) == len(slow[i].events)
        _same_run(slow[i], fast[i], TOL[cfg.design.loop])
        _same_run(_per_row(cfg, ctl, scenario, J[i], Fc[i], Fv[i]), fast[i],
                  TOL[cfg.design.loop])
