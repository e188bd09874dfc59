"""simulate, compare, validate and sweep on [true_plant] from the command line."""

import csv
import json
import subprocess
import sys

import numpy as np
import pytest

from symdesign import load_config
from symdesign.cli import main
from symdesign.sim.exact import Scenario, simulate
from symdesign.sim.loader import generated_controller

VEL = "examples/velocity_settling.toml"


def run(capsys, *argv):
    code = main(list(argv))
    out = capsys.readouterr()
    return code, out.out, out.err


def test_simulate_runs_the_true_plant_and_says_which(tmp_path, capsys):
    trace = tmp_path / "t.csv"
    code, out, _ = run(capsys, "simulate", VEL, "--duration", "0.2", "--json",
                       "--set", "true_plant.Fc=0.224", "--trace", str(trace))
    assert code == 0
    m = json.loads(out)
    assert m["true_plant"] == {"J": 0.0023, "Fc": 0.224, "Fv": 0.0176, "model": "coulomb"}
    lines = trace.read_text().splitlines()
    assert lines[0] == "# true_plant: J=0.0023 Fc=0.224 Fv=0.0176 model=coulomb"
    assert lines[1] == "t,r,y,c,u,q,v"
    # The numbers are those of the design's controller on the true plant.
    cfg = load_config(VEL, ["true_plant.Fc=0.224"])
    tr = simulate(cfg, generated_controller(load_config(VEL)), Scenario(duration=0.2))
    rows = list(csv.reader(lines[1:]))[1:]
    assert np.allclose([float(r[6]) for r in rows], tr.vk)
    nominal = simulate(load_config(VEL), generated_controller(load_config(VEL)), Scenario(duration=0.2))
    assert not np.allclose(nominal.vk, tr.vk)


def test_without_true_plant_the_outputs_are_unchanged(tmp_path, capsys):
    trace = tmp_path / "t.csv"
    code, out, _ = run(capsys, "simulate", VEL, "--duration", "0.1", "--json", "--trace", str(trace))
    assert code == 0 and "true_plant" not in json.loads(out)
    assert trace.read_text().splitlines()[0] == "t,r,y,c,u,q,v"


def test_compare_and_validate_and_sweep_use_the_true_plant(capsys):
    code, out, _ = run(capsys, "compare", VEL, "--duration", "0.2", "--json", "--set", "true_plant.Fc=0.1")
    code0, out0, _ = run(capsys, "compare", VEL, "--duration", "0.2", "--json")
    assert code == code0 == 0 and json.loads(out)["case 1"] != json.loads(out0)["case 1"]
    code, out, _ = run(capsys, "validate", VEL, "--duration", "0.2", "--set", "true_plant.Fc=0.1")
    assert code == 0 and out.strip().splitlines()[-1].startswith("agree")
    code, out, _ = run(capsys, "sweep", VEL, "--vary", "Fc=±0%", "--samples", "1", "--workers", "1",
                       "--duration", "0.2", "--json", "--no-progress", "--set", "true_plant.Fc=0.1")
    m = simulate(load_config(VEL, ["true_plant.Fc=0.1"]), generated_controller(load_config(VEL)),
                 Scenario(duration=0.2))
    from symdesign.sim.metrics import metrics
    assert code == 0
    # The sweep's batched simulation equals the per-row one to rounding (docs/sweeps.md).
    iae = metrics(m, reference_kind="step")["iae"]
    assert json.loads(out)["distribution"]["iae"]["p50"] == pytest.approx(iae, rel=1e-12)


def test_sweep_perturbs_on_top_of_the_true_plant():
    from symdesign.sweep.spec import parse_vary
    v = parse_vary("Fc=±10%", load_config(VEL, ["true_plant.Fc=0.2"]))
    assert (round(v.lo, 12), round(v.hi, 12)) == (0.18, 0.22)


def test_bad_true_plant_on_the_command_line_is_one_line_exit_2(tmp_path):
    for bad in ("true_plant.Fx=1", "true_plant.Fc=-1", "true_plant.model=stribeck"):
        res = subprocess.run([sys.executable, "-m", "symdesign", "simulate", VEL, "--set", bad,
                              "--trace", str(tmp_path / "x.csv")], capture_output=True, text=True)
        assert res.returncode == 2 and res.stdout == ""
        assert len(res.stderr.strip().splitlines()) == 1 and "true_plant." in res.stderr
        assert not (tmp_path / "x.csv").exists()


def test_a_rigid_design_simulates_on_a_two_mass_true_plant_end_to_end(tmp_path, capsys):
    pos = "examples/position_settling.toml"
    two_mass = ["true_plant.structure=two_mass", "true_plant.J_l=0.0069", "true_plant.k=40",
                "true_plant.c=0.01", "true_plant.Fv_l=0"]
    trace = tmp_path / "t.csv"
    sets = [x for s in two_mass for x in ("--set", s)]
    code, out, _ = run(capsys, "simulate", pos, "--duration", "0.2", "--json", *sets,
                       "--trace", str(trace))
    assert code == 0
    m = json.loads(out)
    assert m["true_plant"]["structure"] == "two_mass" and m["true_plant"]["k"] == 40.0
    lines = trace.read_text().splitlines()
    assert lines[0].startswith("# true_plant: ") and "structure=two_mass" in lines[0]
    assert lines[1] == "t,r,y,c,u,q,v,q_l,v_l"            # the existing columns, then the load's
    cfg = load_config(pos, two_mass)
    tr = simulate(cfg, generated_controller(load_config(pos)), Scenario(duration=0.2))
    rows = [[float(x) for x in r] for r in csv.reader(lines[2:])]
    assert np.allclose([r[7] for r in rows], tr.statesk["q_l"], rtol=0, atol=0)
    assert np.allclose([r[2] for r in rows], tr.yk, rtol=0, atol=0)
    from symdesign.sim.metrics import metrics
    assert m["iae"] == metrics(tr, reference_kind="step")["iae"]
    # The rigid true plant of the same design moves otherwise.
    rigid = simulate(load_config(pos), generated_controller(load_config(pos)), Scenario(duration=0.2))
    assert not np.allclose(rigid.yk, tr.yk)
    # The digital inner loop's trace at each inner sample has the load's columns too.
    code, _, _ = run(capsys, "simulate", pos, "--duration", "0.05", "--inner", "digital", *sets,
                     "--trace", str(trace), "--trace-every", "inner")
    assert code == 0 and trace.read_text().splitlines()[1] == "t,r,y,c,u,q,v,q_l,v_l"
