"""PID baselines: tuning rule, python-control, feedforward, CLI."""

import json

import control
import numpy as np
import pytest

from symdesign import load_config
from symdesign.cli import main
from symdesign.designs.evaluate import design
from symdesign.designs.pid import pid_controller, pid_gains
from symdesign.errors import ConfigError
from symdesign.sim.exact import Scenario, simulate
from symdesign.sim.metrics import METRIC_KEYS, metrics

EX = "examples"
SINE = ["reference.kind=sine", "reference.amplitude=3"]


def run(capsys, *argv):
    code = main(list(argv))
    out = capsys.readouterr()
    return code, out.out, out.err


@pytest.mark.parametrize("example", ["velocity_settling", "position_settling"])
def test_tuning_rule_places_the_designs_closed_loop_poles(example):
    """The continuous PID on the viscous plant has the hierarchical design's Tf poles."""
    cfg = load_config(f"{EX}/{example}.toml", ["design.deadbeat_model=design"])
    d = design(cfg)
    g = pid_gains(d)
    J, Fv = cfg.plant.J, cfg.plant.Fv
    s = control.tf("s")
    plant = 1 / (J * s + Fv) if cfg.design.loop == "velocity" else 1 / (J * s**2 + Fv * s)
    # derivative on the measured velocity: an inner loop -Kd v around the plant
    if cfg.design.loop == "position":
        plant = control.feedback(plant, g.Kd * s)
    loop = control.feedback((g.Kp + g.Ki / s) * plant, 1)
    den = np.asarray(loop.den[0][0], float)
    den = np.trim_zeros(den / den[np.flatnonzero(den)[0]], "f")
    np.testing.assert_allclose(np.sort_complex(np.roots(den)), np.sort_complex(np.roots(d.Tf_den)),
                               rtol=1e-8)


def _python_control_loop(cfg, ctl, duration):
    """python-control: the same discrete PID (at Ti) closed around the ZOH plant (Fc = 0)."""
    J, Fv = cfg.plant.J, cfg.plant.Fv
    g, Ti, T = ctl.gains, ctl.gains.Ti, cfg.design.sample_time
    position = cfg.design.loop == "position"
    # plant state (q, v); outputs y (q or v) and v
    plant = control.ss([[0, 1], [0, -Fv / J]], [[0], [1 / J]],
                       [[1, 0] if position else [0, 1], [0, 1]], [[0], [0]],
                       inputs="u", outputs=["y", "vel"])
    plant_d = control.sample_system(plant, Ti, "zoh", name="plant")
    # x[k+1] = x[k] + Ti (r - y);  u = Kp (r - y) + Ki x - Kd vel
    pid = control.ss([[1.0]], [[Ti, -Ti, 0.0]], [[g.Ki]], [[g.Kp, -g.Kp, -g.Kd]], Ti,
                     inputs=["r", "y", "vel"], outputs="u", name="pid")
    loop = control.interconnect([plant_d, pid], inplist="r", outlist=["y", "u"])
    ratio = cfg.design.inner_ratio
    n = int(round(duration / Ti))
    t = np.arange(n + 1) * Ti
    A, w = cfg.reference.amplitude, cfg.reference.omega
    held = T * np.floor(t / T + 1e-9)              # the simulator holds r over each T
    r = A * np.ones_like(t) if cfg.reference.kind == "step" else A * np.sin(w * held)
    resp = control.forced_response(loop, T=t, U=r)
    return resp.outputs[0][::ratio], resp.outputs[1][::ratio]


@pytest.mark.parametrize("example", ["velocity_settling", "position_settling"])
@pytest.mark.parametrize("sets", [[], SINE], ids=["step", "sine"])
def test_pid_on_the_linear_plant_matches_python_control(example, sets):
    cfg = load_config(f"{EX}/{example}.toml", ["plant.Fc=0"] + sets)
    ctl = pid_controller(cfg, "pid")
    tr = simulate(cfg, ctl, Scenario(duration=0.3, inner="digital"))
    y, u = _python_control_loop(cfg, ctl, 0.3)
    assert np.max(np.abs(tr.yk - y)) <= 1e-9 * np.max(np.abs(y))
    assert np.max(np.abs(tr.uk - u)) <= 1e-9 * np.max(np.abs(u))


def test_friction_feedforward_removes_the_error_at_velocity_reversals():
    """Velocity loop, 3 sin(2t): the plant's velocity reverses where r crosses zero; there
    the plain PID sticks, and Fc sgn(r) removes almost all of the friction's error."""
    cfg = load_config(f"{EX}/velocity_settling.toml", SINE)
    sc = Scenario(duration=2.0, inner="digital")
    pid = simulate(cfg, pid_controller(cfg, "pid"), sc)
    ff = simulate(cfg, pid_controller(cfg, "pid_ff"), sc)
    linear_cfg = load_config(f"{EX}/velocity_settling.toml", SINE + ["plant.Fc=0"])
    linear = simulate(linear_cfg, pid_controller(linear_cfg, "pid"), sc)
    m_pid, m_ff, m_lin = (metrics(x, reference_kind="sine") for x in (pid, ff, linear))
    # reversal_error: the largest |e| within 0.1 s of the zero crossings of r (velocity reversals).
    e_pid, e_ff, e_lin = (m["reversal_error"] for m in (m_pid, m_ff, m_lin))
    assert e_ff < e_pid / 4
    assert e_ff < 1.25 * e_lin
    assert m_ff["stick_time"] < m_pid["stick_time"] / 3
    assert m_ff["iae"] < m_pid["iae"]


def test_pid_respects_the_force_limit():
    cfg = load_config(f"{EX}/position_settling.toml", ["limits.u_max=20"])
    tr = simulate(cfg, pid_controller(cfg, "pid"), Scenario(duration=0.3, inner="digital"))
    assert np.max(np.abs(tr.u)) <= 20 + 1e-12
    assert abs(tr.yk[-1] - 1.0) < 0.02                      # still reaches the step


def test_unknown_baseline():
    with pytest.raises(ConfigError, match="pid_ff"):
        pid_controller(load_config(f"{EX}/velocity_settling.toml"), "lqr")


def test_simulate_and_compare_with_baselines(capsys):
    code, out, _ = run(capsys, "simulate", f"{EX}/position_settling.toml", "--controller", "pid",
                       "--duration", "0.2", "--json")
    assert code == 0 and set(json.loads(out)) == set(METRIC_KEYS)
    code, out, _ = run(capsys, "compare", f"{EX}/velocity_settling.toml", "--baselines",
                       "--duration", "0.2", "--json")
    rows = json.loads(out)
    assert code == 0 and sorted(rows) == ["case 1", "case 2", "case 3", "case 4", "pid", "pid_ff"]
    code, out, _ = run(capsys, "compare", f"{EX}/velocity_settling.toml", "--duration", "0.2", "--json")
    assert sorted(json.loads(out)) == ["case 1", "case 2", "case 3", "case 4"]


def test_bad_controller_flag_is_one_line(capsys):
    code, out, err = run(capsys, "simulate", f"{EX}/velocity_settling.toml", "--controller", "pd")
    assert code == 2 and out == "" and err.count("\n") == 1 and "pid_ff" in err
