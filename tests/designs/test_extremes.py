"""Extreme but legal values: a typed one-line error or an honest report, never a traceback
or a silent NaN; and the Python API refuses arguments of the wrong type with typed errors."""

from __future__ import annotations

import math

import numpy as np
import pytest

import symdesign
from symdesign.cli import main
from symdesign.errors import ConfigError, UnknownQuantityError

VEL, POS = "examples/velocity_settling.toml", "examples/position_settling.toml"


@pytest.mark.parametrize("config, override", [
    (VEL, "design.settling_time=1e-300"),
    (VEL, "design.sample_time=1e300"),
    (POS, "design.sample_time=1e300"),
    (POS, "plant.J=1e-300"),
    (VEL, "design.peak_command=1e-300"),
    (POS, "design.peak_command=1e-300"),
])
def test_extreme_values_are_one_line_errors(capsys, config, override):
    code = main(["design", config, "--set", override])
    out, err = capsys.readouterr()
    assert code == 2 and out == "", (code, out, err)
    assert err.count("\n") == 1 and err.startswith("symdesign: error: ") and "Traceback" not in err


def test_a_huge_deadbeat_design_is_a_one_line_error(capsys):
    # Finite Np, Dp too large for the Python-float powers of the resultants and deadbeat
    # closed forms (a very fast position loop, a very long settling time).
    overrides = ["plant.J=1e-6", "plant.Fc=0", "plant.Fv=0", "design.Pv=50", "design.Pp=1e6",
                 "design.settling_time=1000", "design.settling_rule=exact"]
    code = main(["design", POS] + [a for o in overrides for a in ("--set", o)])
    out, err = capsys.readouterr()
    assert code == 2 and out == "", (code, out, err)
    assert err.startswith("symdesign: error: the parameters give a non-finite deadbeat design")
    assert err.count("\n") == 1


def test_a_very_slow_pole_settles_when_it_should():
    # Pv = 1e-9 leaves a pole at -1.09e-9 rad/s: the scaled ZOH forms keep the step
    # response finite, so it settles (2 %) at ln(50) / 1.09e-9 s instead of overflowing.
    d = symdesign.design(symdesign.load_config(VEL, ["design.Pv=1e-9"]))
    slow = float(np.max(np.roots(d.Tf_den).real))
    assert d.achieved["settling_time"] == pytest.approx(math.log(50.0) / -slow, rel=1e-3)


@pytest.mark.parametrize("override", ["design.settling_time=1e300"])
def test_a_loop_that_does_not_settle_is_said_so_not_nan(capsys, override):
    assert main(["design", VEL, "--set", override]) == 0
    out = capsys.readouterr().out
    assert "nan" not in out and "does not settle" in out
    d = symdesign.design(symdesign.load_config(VEL, [override]))
    assert not math.isnan(d.achieved["settling_time"])


@pytest.mark.parametrize("call", [
    lambda: symdesign.design("examples/velocity_settling.toml"),
    lambda: symdesign.design(None),
    lambda: symdesign.batch_design("examples/velocity_settling.toml", {"J": [0.002]}),
])
def test_the_api_refuses_what_is_not_a_config(call):
    with pytest.raises(ConfigError, match="takes a Config"):
        call()


def test_an_unknown_quantity_is_a_typed_key_error():
    der = symdesign.derive(symdesign.load_config(VEL).structure())
    with pytest.raises(UnknownQuantityError, match="'nope' is not a design quantity; choose one of zeta") as info:
        der.quantity("nope")
    assert isinstance(info.value, KeyError) and isinstance(info.value, symdesign.SymdesignError)
    assert str(info.value).startswith("'nope' is not")


@pytest.mark.parametrize("config", [VEL, POS])
def test_check_at_an_extreme_inertia_is_one_line(capsys, config):
    code = main(["check", config, "--set", "plant.J=1e-300"])
    out, err = capsys.readouterr()
    assert code == 2 and err.count("\n") == 1 and err.startswith("symdesign: error: "), err
