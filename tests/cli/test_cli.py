"""The command line: outputs, contracts, and one-line errors with exit status 2."""

import json
import math
import os
import subprocess
import sys

import pytest
import sympy as sp

from symdesign.cli import main

EX = "examples"
DESIGN_KEYS = {"zeta", "wn", "K", "Pv", "Pp", "Tf", "Np", "Dp", "Nr", "Dr", "N1", "Q1", "N2",
               "Dc", "controllable", "observable"}


def run(capsys, *argv):
    code = main(list(argv))
    out = capsys.readouterr()
    return code, out.out, out.err


def test_design_json_contract(capsys):
    code, out, _ = run(capsys, "design", f"{EX}/position_settling.toml", "--json")
    assert code == 0
    data = json.loads(out)
    assert DESIGN_KEYS <= set(data)
    assert set(data["Tf"]) == {"num", "den"} and data["Tf"]["den"][0] == pytest.approx(1.0)
    assert data["Np"][0] == 0 and data["Dp"][0] == 1          # ascending powers of q
    assert len(data["K"]) == 2 and data["Pp"] == 1500
    assert data["controllable"] is True and data["observable"] is True


def test_design_text(capsys):
    code, out, _ = run(capsys, "design", f"{EX}/velocity_settling.toml")
    assert code == 0 and "N1 = [2.136004" in out


def test_set_overrides_one_key(capsys):
    _, out, _ = run(capsys, "design", f"{EX}/velocity_settling.toml", "--set", "design.Pv=60", "--json")
    data = json.loads(out)
    assert data["Pv"] == 60 and data["Tf"]["num"][0] == pytest.approx(60 / 0.0023)


def test_automatic_gain_is_reported(tmp_path, capsys):
    text = open(f"{EX}/velocity_settling.toml").read()
    cfg = tmp_path / "auto.toml"
    cfg.write_text("\n".join(line for line in text.splitlines() if not line.startswith("Pv")))
    code, out, _ = run(capsys, "design", str(cfg), "--json")
    data = json.loads(out)
    assert code == 0 and data["tuning"]["tuned"] == ["Pv"]
    assert data["tuning"]["overshoot"] <= 5.0 + 1e-9
    assert data["tuning"]["settling_time"] == pytest.approx(data["achieved"]["settling_time"])
    assert data["Pv"] == pytest.approx(data["tuning"]["Pv"])


def test_pole_placement_has_no_deadbeat_polynomials(capsys):
    _, out, _ = run(capsys, "design", f"{EX}/velocity_settling.toml", "--set",
                    "design.controller=pole_placement", "--json")
    data = json.loads(out)
    assert data["N1"] is None and data["Dc"] is None and data["Np"] is not None


def test_derive_json_sympifies_back(capsys):
    code, out, _ = run(capsys, "derive", f"{EX}/position_settling.toml", "--json")
    assert code == 0
    data = json.loads(out)
    assert DESIGN_KEYS <= set(data) and "definitions" in data
    primary = {"J", "Fc", "Fv", "lam", "T", "Ts", "PO", "Pv", "Pp", "A", "omega"}
    known = set(primary)
    for name, text in data["definitions"].items():          # in dependency order
        assert {s.name for s in sp.sympify(text).free_symbols} <= known
        known.add(name)
    for text in data["N1"] + data["Np"] + data["K"] + data["Tf"]["den"]:
        assert {s.name for s in sp.sympify(text).free_symbols} <= known


def test_derive_latex(capsys):
    code, out, _ = run(capsys, "derive", f"{EX}/velocity_settling.toml", "--latex")
    assert code == 0 and "\\frac" in out and "N_{1}(q)" in out


def test_check_agrees(capsys):
    code, out, _ = run(capsys, "check", f"{EX}/position_itae.toml")
    assert code == 0 and "agree" in out


def test_check_fails_above_tolerance(capsys):
    code, out, _ = run(capsys, "check", f"{EX}/velocity_settling.toml", "--tol", "1e-30")
    assert code == 1 and "DISAGREE" in out


@pytest.mark.parametrize("overrides, words", [
    (["plant.J=0"], ["plant.J", "> 0"]),
    (["plant.J=-1"], ["plant.J"]),
    (["plant.J=nan"], ["plant.J", "finite"]),
    (["plant.Fv=inf"], ["plant.Fv", "finite"]),
    (["plant.Fc=-0.1"], ["plant.Fc", "negative"]),
    (["design.lam=0"], ["design.lam", "tanh"]),
    (["design.overshoot=0"], ["design.overshoot", "(0, 100)"]),
    (["design.overshoot=100"], ["design.overshoot"]),
    (["design.sample_time=0"], ["design.sample_time"]),
    (["design.settling_time=-1"], ["design.settling_time"]),
    (["design.Pv=-5"], ["design.Pv"]),
    (["design.loop=speed"], ["design.loop", "'velocity'"]),
    (["design.bogus=1"], ["design.bogus", "valid keys", "sample_time"]),
    (["nosuch.key=1"], ["[nosuch]", "[plant]"]),
    (["design.feedback_degrees=[0, 0]"], ["degrees", "no solution", "minimal"]),
    (["reference.kind=square"], ["reference.kind", "'sine'"]),
    (["reference.omega=0"], ["reference.omega"]),
    (["design.Pv"], ["table.key=value"]),
    # A sine at the Nyquist frequency has Dr = (1 + q)^2; sampled fast enough, the
    # ZOH's sampling zero sits at q = -1 too.
    (["design.sample_time=1e-9", "reference.kind=sine", "reference.omega=3141592653.589793"],
     ["Np and Dr share the root q=-1", "no solution"]),
    (["design.inner_sample_time=0.003"], ["design.inner_sample_time", "whole number"]),
    (["limits.u_max=0"], ["limits.u_max", "> 0"]),
])
def test_bad_input_is_one_line_exit_2(capsys, overrides, words):
    argv = ["design", f"{EX}/velocity_settling.toml"]
    for o in overrides:
        argv += ["--set", o]
    code, out, err = run(capsys, *argv)
    assert code == 2 and out == ""
    assert err.count("\n") == 1 and err.startswith("symdesign: error: ")
    for w in words:
        assert w in err, (w, err)


def test_lam_may_be_zero_without_tanh(capsys):
    code, _, _ = run(capsys, "design", f"{EX}/velocity_settling.toml",
                     "--set", "design.lam=0", "--set", "design.friction=omit")
    assert code == 0


def test_missing_file(capsys):
    code, _, err = run(capsys, "design", "no/such/file.toml")
    assert code == 2 and "no/such/file.toml" in err and err.count("\n") == 1


def test_not_toml(tmp_path, capsys):
    bad = tmp_path / "bad.toml"
    bad.write_text("[plant\nJ = ")
    code, _, err = run(capsys, "design", str(bad))
    assert code == 2 and "not valid TOML" in err


def test_unknown_command_and_flag(capsys):
    assert run(capsys, "frobnicate", "x")[0] == 2
    code, _, err = run(capsys, "design", f"{EX}/velocity_settling.toml", "--jsn")
    assert code == 2 and err.count("\n") == 1


def test_console_script_runs():
    exe = os.path.join(os.path.dirname(sys.executable), "symdesign")
    res = subprocess.run([exe, "design", f"{EX}/velocity_settling.toml", "--json"],
                         capture_output=True, text=True, check=False)
    assert res.returncode == 0, res.stderr
    assert json.loads(res.stdout)["N1"][0] == pytest.approx(2.136004, rel=1e-6)
    res = subprocess.run([exe, "design", f"{EX}/velocity_settling.toml", "--set", "plant.J=0"],
                         capture_output=True, text=True, check=False)
    assert res.returncode == 2 and "Traceback" not in res.stderr


def test_json_has_no_nan(capsys):
    _, out, _ = run(capsys, "design", f"{EX}/position_settling.toml", "--json")
    json.loads(out, parse_constant=lambda c: pytest.fail(f"non-JSON constant {c}"))
    assert not any(isinstance(v, float) and math.isnan(v) for v in json.loads(out).values())
