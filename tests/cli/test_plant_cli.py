"""derive on a described plant prints its linear model; design, check, generate, simulate and
validate run on it; the other commands refuse it in one line."""

from __future__ import annotations

import json

import pytest

from symdesign.cli import main

PLANT = """[plant]
J = 0.0023
Fc = 0.28
Fv = 0.0176
structure = "rigid_current"
L = 0.002
R = 1.2
Kt = 0.05
Ke = 0.05

[design]
loop = "position"
"""


@pytest.fixture
def config(tmp_path):
    path = tmp_path / "plant.toml"
    path.write_text(PLANT)
    return str(path)


def test_derive_shows_the_linear_model_and_its_conditions(config, capsys):
    assert main(["derive", config, "--json", "--set", "plant.Kt=0.07"]) == 0
    data = json.loads(capsys.readouterr().out)
    assert data["plant"] == "rigid_current" and data["states"] == ["q", "v", "i"]
    assert data["values"]["Kt"] == 0.07 and data["parameters"]["L"] == "positive"
    assert data["controllability"]["condition"] == "Ne(Kt, 0)"
    assert data["observability"]["i"]["condition"] == "False"
    assert data["B"] == [["0"], ["0"], ["1/L"]]
    assert main(["derive", config]) == 0
    assert "controllable iff Ne(Kt, 0)" in capsys.readouterr().out


@pytest.mark.parametrize("command", [["locus"], ["effort"], ["compare"],
                                     ["sweep", "--vary", "J=±10%", "--samples", "2"]])
def test_commands_not_available_for_it_yet_refuse_it_in_one_line(config, capsys, command):
    argv = [command[0], config, *command[1:]]
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "is not available yet for this structure" in err
    assert ("'symdesign design', 'check', 'generate', 'simulate', 'validate', 'margins' and 'derive' "
            "run on it") in err


def test_the_example_runs_through_check_generate_simulate_and_validate(tmp_path, capsys):
    example = "examples/rigid_current.toml"
    assert main(["check", example]) == 0
    assert capsys.readouterr().out.rstrip().splitlines()[-1].startswith("agree")
    assert main(["generate", example, "--out", str(tmp_path / "gen")]) == 0
    text = (tmp_path / "gen" / "rigid_current.py").read_text()
    assert "def inner_step(self, c: float, q: float, v: float, i: float) -> float:" in text
    assert '#define RIGID_CURRENT_STATES "q,v,i"' in (tmp_path / "gen" / "rigid_current.h").read_text()
    capsys.readouterr()
    trace = tmp_path / "trace.csv"
    assert main(["simulate", example, "--duration", "0.2", "--json", "--trace", str(trace)]) == 0
    m = json.loads(capsys.readouterr().out)
    assert m["settling_time"] < 0.05 and abs(m["steady_state_error"]) < 0.01
    assert trace.read_text().splitlines()[0] == "t,r,y,c,u,q,v,i"
    assert main(["validate", example, "--duration", "0.1"]) == 0
    assert capsys.readouterr().out.rstrip().splitlines()[-1].startswith("agree")


def test_a_bad_equation_is_one_line_on_derive(tmp_path, capsys):
    path = tmp_path / "bad.toml"
    path.write_text('[plant]\nJ = 1.0\nFc = 0.1\nFv = 0.0\nequations = ["diff(q, t) = v", '
                    '"J*diff(v, t)**2 = u"]\nstates = ["q", "v"]\ninput = "u"\noutputs = ["q"]\n'
                    '[design]\nloop = "position"\n')
    assert main(["derive", str(path)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "not linear in the highest derivatives" in err


def test_design_prints_and_jsons_the_feedback_states(config, capsys):
    sets = ["--set", "design.Pv=0.5", "--set", "design.Pp=20", "--set", "design.settling_time=0.2"]
    assert main(["design", config, "--json", *sets]) == 0
    data = json.loads(capsys.readouterr().out)
    assert data["states"] == ["q", "v", "i"] and len(data["K"]) == 3 and len(data["Np"]) == 5
    assert set(data["margins"]) == {"outer", "inner", "inner_digital"}
    assert isinstance(data["controller_stable"], bool)
    assert main(["design", config, *sets]) == 0
    assert "(on q, v, i)" in capsys.readouterr().out


def test_design_refuses_what_a_described_plant_cannot_take_in_one_line(config, one_line_error):
    one_line_error(main(["design", config, "--set", "design.settling_rule=thesis"]),
                   "settling_rule = 'exact'")
    one_line_error(main(["design", config, "--set", "design.pole_ratio=1.0"]), "design.pole_ratio = 1.0")
