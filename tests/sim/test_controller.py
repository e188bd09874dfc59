"""The Controller protocol: every controller the simulator runs states its facts, and
the simulator reads them (and nothing else) of it."""

import re
from dataclasses import replace
from pathlib import Path

import pytest

from symdesign.config import load_config
from symdesign.designs.pid import pid_controller
from symdesign.sim.controller import PROTOCOL_ATTRIBUTES, Controller, Gains, check_controller
from symdesign.sim.exact import Scenario, SimulationError, simulate
from symdesign.sim.loader import generated_controller, load_module
from symdesign.twin.design import numeric_design
from symdesign.twin.law import twin_law

ROOT = Path(__file__).resolve().parents[2]
GENERATED = sorted((ROOT / "generated").glob("*.py"))
VEL, POS = ROOT / "examples/velocity_settling.toml", ROOT / "examples/position_settling.toml"


@pytest.mark.parametrize("path", GENERATED, ids=lambda p: p.stem)
def test_every_generated_controller_states_the_protocol(path):
    ctl = load_module(path).Controller()
    assert isinstance(ctl, Controller)
    assert ctl.loop in ("velocity", "position") and ctl.inner_ratio == ctl.INNER_RATIO
    assert len(ctl.K) == (1 if ctl.loop == "velocity" else 2)
    assert list(ctl.K) == [getattr(ctl, f"K_{i}") for i in range(len(ctl.K))]
    assert (ctl.Pp is None) == (ctl.loop == "velocity")
    assert abs(ctl.T - ctl.inner_ratio * ctl.Ti) < 1e-15


@pytest.mark.parametrize("path", GENERATED, ids=lambda p: p.stem)
def test_the_c_header_states_the_same_facts(path):
    """NAME.h's macros say what NAME.py's class attributes say."""
    ctl = load_module(path).Controller()
    name = path.stem.upper()
    text = (path.with_suffix(".h")).read_text()
    macros = dict(re.findall(rf"^#define {name}_(\w+) (.+)$", text, flags=re.M))
    assert macros["LOOP"] == f'"{ctl.loop}"'
    assert float(macros["T"]) == ctl.T and float(macros["TI"]) == ctl.Ti
    assert int(macros["INNER_RATIO"]) == ctl.inner_ratio
    assert [float(macros[f"K_{i}"]) for i in range(len(ctl.K))] == list(ctl.K)
    assert float(macros["PV"]) == ctl.Pv
    assert ("PP" in macros) == (ctl.Pp is not None)
    if ctl.Pp is not None:
        assert float(macros["PP"]) == ctl.Pp


@pytest.mark.parametrize("config", [VEL, POS])
def test_pid_baselines_and_the_twin_satisfy_the_protocol(config):
    cfg = load_config(config)
    for ctl in (pid_controller(cfg, "pid"), pid_controller(cfg, "pid_ff"),
                twin_law(cfg, numeric_design(cfg))):
        assert isinstance(ctl, Controller)
        check_controller(ctl, cfg)
    with pytest.raises(SimulationError, match="no continuous inner loop"):
        Gains.of(pid_controller(cfg, "pid"))


def test_a_controller_for_another_configuration_is_refused():
    cfg = load_config(VEL)
    ctl = generated_controller(cfg)
    other = replace(cfg, design=replace(cfg.design, sample_time=0.02, inner_sample_time=0.001))
    with pytest.raises(SimulationError, match="T = 0.01 but the configuration's is 0.02"):
        simulate(other, ctl, Scenario(duration=0.05))
    with pytest.raises(SimulationError, match="loop = 'velocity'"):
        simulate(load_config(POS), ctl, Scenario(duration=0.05))


def test_a_controller_without_the_protocol_is_named():
    class Bare:
        def reset(self):
            pass

        def outer_step(self, r, y):
            return 0.0

        def inner_step(self, c, q, v):
            return 0.0
    with pytest.raises(SimulationError, match=", ".join(PROTOCOL_ATTRIBUTES)):
        simulate(load_config(VEL), Bare(), Scenario(duration=0.05, inner="digital"))


def test_the_continuous_inner_loop_uses_the_protocols_gains():
    """Gains.of reads K, Pv, Pp: overriding them changes the run exactly as gains= does."""
    cfg = load_config(POS)
    ctl = generated_controller(cfg)
    gains = Gains.of(ctl)
    assert gains == Gains(K=tuple(ctl.K), Pv=ctl.Pv, Pp=ctl.Pp)
    a = simulate(cfg, ctl, Scenario(duration=0.1))
    b = simulate(cfg, generated_controller(cfg), Scenario(duration=0.1), gains=gains)
    assert (a.q == b.q).all() and (a.u == b.u).all()
