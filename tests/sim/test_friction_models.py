"""The Stribeck, Dahl and LuGre true plants (``[plant] model``) and their configuration."""

import math
import subprocess
import sys
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from symdesign import load_config
from symdesign.cli import main
from symdesign.config import config_from_dict
from symdesign.errors import ConfigError, ParameterError
from symdesign.sim.exact import Scenario, simulate
from symdesign.sim.friction_laws import stribeck_curve
from symdesign.sim.loader import generated_controller
from symdesign.sim.trajectory import STICK
from symdesign.verify.validate import trajectory_difference

EX = Path(__file__).resolve().parents[2] / "examples"
PLANT = {"J": 0.0023, "Fc": 0.28, "Fv": 0.0176}
STRIBECK = {"model": "stribeck", "Fs": 0.35, "vs": 0.01}


def with_plant(cfg, **plant):
    return replace(cfg, plant=replace(cfg.plant, **plant))


class ConstantForce:
    """A 'controller' applying a constant force at every inner sample (no continuous
    inner loop), at the default rates of a velocity loop."""

    loop, T, Ti, inner_ratio = "velocity", 0.01, 0.0005, 20
    K, Pv, Pp = (), None, None

    def __init__(self, u):
        self.u = u

    def reset(self):
        pass

    def outer_step(self, r, y):
        return 0.0

    def inner_step(self, c, q, v):
        return self.u


def open_loop(u, plant, *, duration):
    cfg = config_from_dict({"plant": plant, "design": {"loop": "velocity", "Pv": 1.0}})
    return simulate(cfg, ConstantForce(u), Scenario(duration=duration, inner="digital"))


# ----------------------------------------------------------------------------- Stribeck

@pytest.mark.parametrize("example, inner, disturbance, extra", [
    ("velocity_settling", "continuous", "step", ["reference.kind=sine", "reference.amplitude=3.0"]),
    ("velocity_settling", "digital", "none", []),
    ("position_settling", "continuous", "sine", []),
    ("position_settling", "digital", "step", ["reference.kind=sine", "reference.amplitude=3.0"]),
])
def test_stribeck_with_static_equal_to_coulomb_is_the_coulomb_model(example, inner, disturbance, extra):
    coulomb = load_config(EX / f"{example}.toml", ["design.friction=omit", *extra])
    stribeck = load_config(EX / f"{example}.toml", ["design.friction=omit", *extra,
                                                    "plant.model=stribeck", "plant.Fs=0.28",
                                                    "plant.vs=0.01"])
    sc = Scenario(duration=0.6, inner=inner, disturbance=disturbance)
    exact = simulate(coulomb, generated_controller(coulomb), sc)
    ode = simulate(stribeck, generated_controller(stribeck), sc)
    assert ode.info["plant"] == "stribeck" and "plant" not in exact.info
    assert len(exact.events) >= 1 and np.sum(exact.mode == STICK) > 0
    # Measured: at most 2.2e-8 over these and the other scenario combinations.
    assert trajectory_difference(ode, exact) < 1e-7
    np.testing.assert_allclose(ode.t, exact.t, atol=1e-9)


def test_stribeck_holds_between_coulomb_and_static_friction():
    tr = open_loop(0.34, PLANT | STRIBECK, duration=0.2)        # Fc < 0.34 < Fs
    assert np.all(tr.v == 0.0) and np.all(tr.mode == STICK)
    np.testing.assert_allclose(tr.friction, 0.34)               # static friction balances it
    moving = open_loop(0.34, PLANT, duration=0.05)              # the Coulomb plant slips
    assert moving.v[-1] > 0


def test_stribeck_breakaway_follows_the_stribeck_curve():
    u0 = 0.36                                                    # just above Fs
    tr = open_loop(u0, PLANT | STRIBECK, duration=0.3)
    assert tr.events[0][1:] == (STICK, 1) and tr.events[0][0] == 0.0
    J, Fc, Fv = PLANT["J"], PLANT["Fc"], PLANT["Fv"]

    def rhs(t, y):
        return [(u0 - stribeck_curve(y[0], Fc=Fc, Fs=0.35, vs=0.01) - Fv * y[0]) / J]
    ref = solve_ivp(rhs, (0, 0.3), [0.0], t_eval=tr.t, method="LSODA", rtol=1e-11, atol=1e-14)
    np.testing.assert_allclose(tr.v, ref.y[0], rtol=1e-7, atol=1e-9)
    # The friction force starts at Fs and falls towards Fc + Fv v as the body speeds up.
    assert tr.friction[1] == pytest.approx(0.35, abs=1e-3)
    assert tr.friction[-1] == pytest.approx(Fc + Fv * tr.v[-1], rel=1e-6)


# ----------------------------------------------------------------------------- Dahl, LuGre

def lugre(sigma0, J=PLANT["J"]):
    return {"model": "lugre", "Fs": PLANT["Fc"], "vs": 0.01, "sigma0": sigma0,
            "sigma1": 2 * math.sqrt(sigma0 * J)}


@pytest.mark.parametrize("model", ["lugre", "dahl"])
def test_stiff_bristles_approach_coulomb_plus_viscous(model):
    """With Fs = Fc and growing sigma0, LuGre (and Dahl) tend to the Coulomb plant.

    Measured (velocity loop, case 3, unit step, 0.3 s; largest sampled difference of
    v relative to its peak): LuGre 2.5e-2, 2.2e-3, 5.1e-4 and Dahl 1.9e-2, 3.9e-3,
    7.4e-4 for sigma0 = 1e3, 1e4, 1e5 (1.1e-4 and 1.4e-4 at 1e6).
    """
    base = load_config(EX / "velocity_settling.toml", ["design.friction=omit"])
    sc = Scenario(duration=0.3)
    exact = simulate(base, generated_controller(base), sc)
    distances = []
    for sigma0 in (1e3, 1e4, 1e5):
        params = lugre(sigma0) if model == "lugre" else {"model": "dahl", "sigma0": sigma0}
        cfg = with_plant(base, **(dict.fromkeys(("Fs", "vs", "sigma1")) | params))
        tr = simulate(cfg, generated_controller(cfg), sc)
        distances.append(float(np.max(np.abs(tr.yk - exact.yk)) / np.max(np.abs(exact.yk))))
    assert distances[0] > 1e-2 and distances[-1] < 1e-3, distances
    assert distances[0] > 3 * distances[1] and distances[1] > 3 * distances[2], distances


def test_lugre_slides_on_the_stribeck_curve():
    u0, plant = 0.5, {"J": 0.0023, "Fc": 0.28, "Fv": 0.5, "model": "lugre", "Fs": 0.35, "vs": 0.1,
                      "sigma0": 1e4, "sigma1": 5.0}
    tr = open_loop(u0, plant, duration=0.2)                     # tau = J / Fv ~ 5 ms
    v = tr.v[-1]
    g = stribeck_curve(v, Fc=0.28, Fs=0.35, vs=0.1)
    assert v > 0 and u0 == pytest.approx(g + 0.5 * v, rel=1e-6)   # steady sliding
    assert tr.friction[-1] == pytest.approx(u0, rel=1e-6)


def test_lugre_presliding_below_breakaway_is_a_bounded_deflection():
    sigma0 = 1e4
    tr = open_loop(0.2, PLANT | lugre(sigma0) | {"Fs": 0.35}, duration=0.2)
    # The bristles deflect by about u / sigma0 and the body does not slide away.
    assert 0 < tr.q[-1] < 2 * 0.2 / sigma0
    assert abs(tr.v[-1]) < 1e-6


def test_lugre_and_dahl_run_with_the_digital_inner_loop_and_disturbances():
    base = load_config(EX / "position_settling.toml")
    for params in (lugre(1e4), {"model": "dahl", "sigma0": 1e4}):
        cfg = with_plant(base, **(dict.fromkeys(("Fs", "vs", "sigma1")) | params))
        tr = simulate(cfg, generated_controller(cfg), Scenario(duration=0.1, inner="digital",
                                                               disturbance="sine"))
        assert np.all(np.isfinite(tr.y)) and abs(tr.yk[-1] - 1.0) < 0.05


# ----------------------------------------------------------------------------- configuration

def test_default_model_keeps_the_configuration_and_structure():
    cfg = load_config(EX / "velocity_settling.toml")
    lg = load_config(EX / "velocity_settling.toml",
                     ["plant.model=lugre", "plant.Fs=0.35", "plant.vs=0.01", "plant.sigma0=1e5",
                      "plant.sigma1=30"])
    assert cfg.plant.model == "coulomb" and cfg.to_dict()["plant"] == PLANT
    assert lg.structure() == cfg.structure()
    assert lg.numbers() == cfg.numbers()
    assert lg.to_dict()["plant"]["model"] == "lugre"


@pytest.mark.parametrize("plant, error, words", [
    (STRIBECK | {"vs": -0.01}, ParameterError, ["plant.vs = -0.01", "> 0"]),
    (STRIBECK | {"Fs": 0.2}, ParameterError,
     ["static friction below Coulomb friction", "plant.Fs = 0.2", "plant.Fc = 0.28"]),
    ({"model": "stribeck", "Fs": 0.35}, ConfigError, ["plant.vs is missing", "Fs, vs"]),
    ({"model": "lugre", "Fs": 0.35, "vs": 0.01, "sigma1": 1.0}, ConfigError,
     ["plant.sigma0 is missing", "Fs, vs, sigma0, sigma1"]),
    ({"Fs": 0.35}, ConfigError, ["plant.Fs is not used", "'coulomb'"]),
    ({"model": "dahl", "sigma0": 1e4, "vs": 0.1}, ConfigError, ["plant.vs is not used", "sigma0"]),
    ({"model": "dahl", "sigma0": 0.0}, ParameterError, ["plant.sigma0", "> 0"]),
    (lugre(1e4) | {"sigma1": -1.0}, ParameterError, ["plant.sigma1", "negative"]),
    ({"model": "leuven"}, ConfigError, ["plant.model", "'lugre'"]),
    ({"model": "dahl", "sigma0": 1e4, "Fc": 0.0}, ParameterError, ["plant.Fc", "dahl"]),
    (lugre(1e4) | {"Fc": 0.0}, ParameterError, ["plant.Fc = 0.0", "lugre"]),
])
def test_bad_friction_parameters_name_the_value(plant, error, words):
    with pytest.raises(error) as exc:
        config_from_dict({"plant": PLANT | plant, "design": {"loop": "velocity"}})
    for w in words:
        assert w in str(exc.value), (w, str(exc.value))


@pytest.mark.parametrize("overrides, words", [
    (["plant.model=stribeck", "plant.Fs=0.35", "plant.vs=-0.01"], ["plant.vs", "> 0"]),
    (["plant.model=stribeck", "plant.Fs=0.1", "plant.vs=0.01"],
     ["static friction below Coulomb friction", "plant.Fs = 0.1", "plant.Fc = 0.28"]),
])
def test_bad_friction_on_the_command_line_is_one_line_exit_2(capsys, overrides, words):
    argv = ["simulate", str(EX / "velocity_settling.toml"), "--duration", "0.05"]
    for o in overrides:
        argv += ["--set", o]
    code = main(argv)
    out, err = capsys.readouterr()
    assert code == 2 and out == ""
    assert err.count("\n") == 1 and err.startswith("symdesign: error: ")
    for w in words:
        assert w in err, (w, err)


def test_simulate_and_compare_run_on_the_lugre_example():
    exe = str(Path(sys.executable).with_name("symdesign"))
    for cmd in (["simulate", "--json"], ["compare"]):
        res = subprocess.run([exe, cmd[0], str(EX / "velocity_lugre.toml"), "--duration", "0.1",
                              *cmd[1:]], capture_output=True, text=True, timeout=300)
        assert res.returncode == 0, res.stderr
        assert "settling_time" in res.stdout
