"""Friction compensation in the generated inner loop: feedforward, observer, adaptive estimate.

What is shown here (``tests/test_codegen.py`` also drives every option's generated
Python and C against the twin's law, sample by sample, and chained):

1. ``[compensation]`` is validated: each bad value is a typed error naming the value and
   what would be valid; on the command line, one line and exit status 2.
2. Off (no table, or every option ``"none"``), the generated files are byte-identical to
   the committed ones.
3. On the true Coulomb plant (velocity loop, ``3 sin(2t)``, digital inner loop), the
   reference feedforward with the right ``Fc`` lowers ``reversal_error``; the
   disturbance observer and the adaptive Coulomb estimate keep it close to its
   nominal-``Fc`` value when the true ``Fc`` is 20 % off.
4. ``validate`` passes with the options on; ``u_max`` still bounds the total force.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from symdesign import design, load_config
from symdesign.cli import main
from symdesign.codegen.render import render_files
from symdesign.codegen.spec import controller_spec
from symdesign.config import config_from_dict
from symdesign.errors import ConfigError, ParameterError
from symdesign.sim.exact import Scenario, simulate
from symdesign.sim.loader import generated_controller
from symdesign.sim.metrics import reversal_error
from symdesign.studies.reversals import design_config, simulate_design
from symdesign.verify.validate import validate

ROOT = Path(__file__).resolve().parents[2]
VEL = ROOT / "examples" / "velocity_settling.toml"
POS = ROOT / "examples" / "position_settling.toml"
PLANT = {"J": 0.0023, "Fc": 0.28, "Fv": 0.0176}


def _cfg(comp: dict, **design):
    return config_from_dict({"plant": PLANT, "design": {"loop": "velocity", "Pv": 50.975, **design},
                             "compensation": comp})


# ================================================================ 1. validation
@pytest.mark.parametrize("comp, error, needles", [
    ({"feedforward": "model"}, ConfigError, ["compensation.feedforward = 'model'", "'reference'"]),
    ({"estimator": "kalman"}, ConfigError, ["'kalman'", "'observer'", "'adaptive'"]),
    ({"feedforward": "reference", "shape": "sign"}, ConfigError, ["'sign'", "'tanh'"]),
    ({"shape": "tanh"}, ConfigError, ["compensation.shape", "feedforward"]),
    ({"feedforward": "measured"}, ConfigError, ["compensation.deadzone is missing"]),
    ({"feedforward": "measured", "deadzone": -0.1}, ParameterError, ["-0.1", ">= 0"]),
    ({"feedforward": "reference", "deadzone": 0.1}, ConfigError, ["deadzone", "'measured'"]),
    ({"estimator": "observer", "observer_bandwidth": 0}, ParameterError, ["= 0", "(0, pi/Ti]", "6283.19"]),
    ({"estimator": "observer", "observer_bandwidth": 1e5}, ParameterError, ["100000.0", "6283.19"]),
    ({"estimator": "observer", "observer_bandwidth": "fast"}, ConfigError, ["'fast'", "not a number"]),
    ({"observer_bandwidth": 100.0}, ConfigError, ["observer_bandwidth", "'observer'"]),
    ({"estimator": "adaptive"}, ConfigError, ["'adaptive'", "feedforward = 'none'"]),
    ({"feedforward": "reference", "estimator": "adaptive", "adaptation_gain": -1}, ParameterError,
     ["adaptation_gain = -1", "> 0"]),
    ({"feedforward": "reference", "estimator": "observer", "adaptation_gain": 5}, ConfigError,
     ["adaptation_gain", "'adaptive'"]),
    ({"gain": 1}, ConfigError, ["unknown key compensation.gain", "feedforward", "adaptation_gain"]),
])
def test_bad_compensation_is_a_typed_error_naming_value_and_range(comp, error, needles):
    with pytest.raises(error) as info:
        _cfg(comp)
    for needle in needles:
        assert needle in str(info.value), (needle, str(info.value))


def test_tanh_shape_needs_a_positive_lam():
    with pytest.raises(ParameterError, match=r"design.lam = 0.0"):
        _cfg({"feedforward": "reference", "shape": "tanh"}, friction="omit", lam=0.0)


def test_defaults_and_what_the_config_keeps():
    cfg = _cfg({"estimator": "observer"})
    assert cfg.compensation.observer_bandwidth == 2000.0
    assert cfg.to_dict()["compensation"] == {"feedforward": "none", "shape": "sgn",
                                             "estimator": "observer", "observer_bandwidth": 2000.0}
    ad = _cfg({"feedforward": "reference", "estimator": "adaptive"}).compensation
    assert ad.adaptation_gain == 50.0 and ad.shape == "sgn"
    # Off: the key is absent, and the derivation structure never changes.
    assert "compensation" not in _cfg({"feedforward": "none", "estimator": "none"}).to_dict()
    assert _cfg({"estimator": "observer"}).structure() == _cfg({}).structure()


@pytest.mark.parametrize("argv, needle", [
    (["design", str(VEL), "--set", "compensation.feedforward=bogus"], "'bogus'"),
    (["simulate", str(VEL), "--set", "compensation.estimator=observer",
      "--set", "compensation.observer_bandwidth=-3"], "observer_bandwidth = -3"),
    (["simulate", str(VEL), "--set", "compensation.estimator=observer", "--inner", "continuous"],
     "--inner continuous"),
    (["compare", str(VEL), "--set", "compensation.feedforward=reference", "--inner", "continuous"],
     "use --inner digital"),
])
def test_cli_bad_input_is_one_line_and_exit_2(argv, needle, capsys):
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and err.startswith("symdesign: error: ") and needle in err, err


# ================================================================ 2. off: byte-identical
@pytest.mark.parametrize("config, sets, committed", [
    (VEL, [], "vel_case4_step"),
    (POS, ["design.friction=omit", "reference.kind=sine", "reference.amplitude=3.0",
           "reference.omega=2.0"], "pos_case3_sine"),
])
def test_compensation_off_renders_the_committed_files(config, sets, committed):
    off = ["compensation.feedforward=none", "compensation.estimator=none"]
    for extra in ([], off):
        files = render_files(controller_spec(design(load_config(config, sets + extra)), name=committed))
        for fname, text in files.items():
            assert text == (ROOT / "generated" / fname).read_text(encoding="utf-8"), (fname, extra)


# ================================================================ 3. on the true plant
def _velocity(design_name: str, factor: float) -> float:
    return reversal_error(simulate_design("velocity", design_name, factor, root=ROOT))


@pytest.fixture(scope="module")
def velocity_runs() -> dict[tuple[str, float], float]:
    """``reversal_error`` of the designs the tests below compare (4 s of 3 sin(2t) each)."""
    runs = {}
    for name, factors in (("case 1", (1.0,)), ("case 3", (1.0, 1.2)),
                          ("case 1 + feedforward", (1.0, 1.2)), ("case 3 + feedforward", (1.0,)),
                          ("case 3 + observer", (1.0, 0.8, 1.2)),
                          ("case 1 + adaptive", (1.0, 0.8, 1.2))):
        for f in factors:
            runs[name, f] = _velocity(name, f)
    return runs


def test_feedforward_with_the_right_fc_lowers_the_reversal_error(velocity_runs):
    # Measured: case 1 0.407 -> 0.165; case 3 0.224 -> 0.126.
    assert velocity_runs["case 1 + feedforward", 1.0] < 0.5 * velocity_runs["case 1", 1.0]
    assert velocity_runs["case 3 + feedforward", 1.0] < 0.7 * velocity_runs["case 3", 1.0]


def test_observer_keeps_the_reversal_error_when_fc_is_20_percent_off(velocity_runs):
    # Measured: 0.0564 nominal, 0.0492 at -20 % (-13 %), 0.0624 at +20 % (+11 %); without it,
    # case 3 has 0.224 and 0.249.
    nominal = velocity_runs["case 3 + observer", 1.0]
    for f in (0.8, 1.2):
        assert velocity_runs["case 3 + observer", f] <= 1.25 * nominal
    assert velocity_runs["case 3 + observer", 1.2] < 0.35 * velocity_runs["case 3", 1.2]


def test_adaptive_estimate_keeps_the_reversal_error_when_fc_is_20_percent_off(velocity_runs):
    # Measured: 0.1652 at all three; the fixed feedforward rises to 0.240 at +20 %.
    nominal = velocity_runs["case 1 + adaptive", 1.0]
    for f in (0.8, 1.2):
        assert abs(velocity_runs["case 1 + adaptive", f] - nominal) <= 0.05 * nominal
    assert velocity_runs["case 1 + feedforward", 1.2] > 1.3 * velocity_runs["case 1 + feedforward", 1.0]
    assert abs(velocity_runs["case 1 + adaptive", 1.0] - velocity_runs["case 1 + feedforward", 1.0]) \
        <= 0.05 * nominal


@pytest.mark.parametrize("factor", [0.8, 1.2])
def test_adaptive_estimate_converges_to_the_true_fc(factor):
    from dataclasses import replace
    cfg = design_config("velocity", "case 1 + adaptive", root=ROOT)
    ctl = generated_controller(cfg)
    true = replace(cfg, plant=replace(cfg.plant, Fc=cfg.plant.Fc * factor))
    simulate(true, ctl, Scenario(duration=1.0, inner="digital"))
    estimate = cfg.plant.Fc + ctl._dfc
    assert estimate == pytest.approx(true.plant.Fc, rel=0.02)


# ================================================================ 4. validate, limits
@pytest.mark.parametrize("config, sets", [
    (VEL, ["compensation.feedforward=measured", "compensation.deadzone=0.01",
           "compensation.estimator=adaptive", "limits.u_max=0.5"]),
    (POS, ["compensation.feedforward=reference", "compensation.shape=tanh",
           "compensation.estimator=observer", "limits.u_max=20"]),
])
def test_validate_agrees_with_the_twin_and_u_max_bounds_the_total_force(config, sets):
    cfg = load_config(config, sets)
    ctl = generated_controller(cfg)
    rep = validate(cfg, ctl, duration=0.3)
    assert rep.ok and set(rep.differences) == {"digital/none", "digital/step", "digital/sine"}
    tr = simulate(cfg, generated_controller(cfg), Scenario(duration=0.3, inner="digital",
                                                           disturbance="step"))
    assert np.max(np.abs(tr.u)) <= cfg.limits.u_max
    assert np.max(np.abs(tr.u)) == pytest.approx(cfg.limits.u_max)      # the limit is reached


def test_simulate_defaults_to_the_digital_inner_loop_with_compensation(capsys):
    argv = ["simulate", str(VEL), "--set", "compensation.estimator=observer", "--duration", "0.2",
            "--json"]
    assert main(argv) == 0
    digital = capsys.readouterr().out
    assert main(argv + ["--inner", "digital"]) == 0
    assert capsys.readouterr().out == digital
    assert main(argv[:-1] + ["--set", "compensation.estimator=none", "--json"]) == 0
    assert capsys.readouterr().out != digital
