"""The simulators' work and divergence bounds, through the Python API."""

import math

import pytest

from symdesign import load_config
from symdesign.sim.exact import Scenario, SimulationError, simulate
from symdesign.sim.loader import generated_controller
from symdesign.sim.sampling import (
    DIVERGENCE_BOUND,
    MAX_INNER_STEPS,
    MAX_OUTER_SAMPLES,
    check_work,
    divergence_bound,
)
from symdesign.studies.cases import case_config
from symdesign.verify.validate import VALIDATE_MIN_SAMPLES, validate

VEL = "examples/velocity_settling.toml"


def test_check_work_limits():
    assert check_work(0.01, 20, 0.01) == 1
    assert check_work(0.01, 1, MAX_OUTER_SAMPLES * 0.01) == MAX_OUTER_SAMPLES
    with pytest.raises(SimulationError, match="limited to 50000"):
        check_work(0.01, 1, (MAX_OUTER_SAMPLES + 1) * 0.01)
    with pytest.raises(SimulationError, match="inner steps"):
        check_work(0.01, 1000, (MAX_INNER_STEPS // 1000 + 1) * 0.01)
    with pytest.raises(SimulationError, match="shorter than one outer sample"):
        check_work(0.01, 20, 0.0099)
    with pytest.raises(SimulationError, match="positive"):
        check_work(0.01, 20, math.inf)


def test_simulate_refuses_unbounded_and_empty_runs_before_running():
    cfg = load_config(VEL)
    ctl = generated_controller(cfg)
    for duration in (1e9, 1e-3):
        with pytest.raises(SimulationError, match="duration"):
            simulate(cfg, ctl, Scenario(duration=duration))


def test_validate_needs_a_few_samples():
    cfg = load_config(VEL)
    with pytest.raises(SimulationError, match=f"{VALIDATE_MIN_SAMPLES} outer samples"):
        validate(cfg, generated_controller(cfg), duration=1e-9)


@pytest.mark.parametrize("path, overrides, case, inner", [
    (VEL, ["design.Pv=1e7", "design.inner_sample_time=0.01"], None, "digital"),
    ("examples/position_settling.toml", ["design.Pv=1e6"], 1, "continuous"),   # compare's case 1
])
def test_coulomb_divergence_stops_at_the_bound(path, overrides, case, inner):
    cfg = load_config(path, overrides)
    cfg = cfg if case is None else case_config(cfg, case)
    with pytest.raises(SimulationError, match=r"diverged: .* exceeds the bound .* at sample k=\d+ \(t="):
        simulate(cfg, generated_controller(cfg), Scenario(duration=1.0, inner=inner))


def test_lugre_divergence_stops_at_the_bound():
    cfg = load_config("examples/velocity_lugre.toml", ["design.Pv=1e7", "design.inner_sample_time=0.01"])
    with pytest.raises(SimulationError, match="diverged"):
        simulate(cfg, generated_controller(cfg), Scenario(duration=1.0, inner="digital"))


def test_the_bound_is_far_above_every_example_run():
    # The examples' runs stay many orders of magnitude inside the divergence bound.
    for name in ("velocity_settling", "position_settling", "velocity_itae", "position_itae"):
        cfg = load_config(f"examples/{name}.toml")
        for dist in ("none", "step", "sine"):
            tr = simulate(cfg, generated_controller(cfg), Scenario(disturbance=dist, duration=1.0))
            peak = max(abs(tr.q).max(), abs(tr.v).max(), abs(tr.c).max(), abs(tr.u).max())
            bound = divergence_bound(cfg.reference.amplitude, cfg.plant.Fc, 1.0)
            assert peak < 1e-6 * bound and bound >= 4 * DIVERGENCE_BOUND
