"""Runs that never end or end wrong: divergence, unbounded and empty durations refused
with one stderr line, exit status 2 and nothing written."""

import subprocess
import sys

import pytest

from symdesign.cli import main
from symdesign.sim.sampling import MAX_OUTER_SAMPLES

VEL = "examples/velocity_settling.toml"
POS = "examples/position_settling.toml"


def run(capsys, *argv):
    code = main(list(argv))
    out = capsys.readouterr()
    return code, out.out, out.err


@pytest.mark.parametrize("argv", [
    ("simulate", VEL, "--set", "design.Pv=1e7", "--set", "design.inner_sample_time=0.01",
     "--inner", "digital", "--json"),
    ("compare", POS, "--set", "design.Pv=1e6"),
])
def test_divergence_is_one_line_in_a_real_process(tmp_path, argv):
    # A subprocess, so that numpy's RuntimeWarnings would reach stderr as they do for users.
    trace, png = tmp_path / "t.csv", tmp_path / "p.png"
    extra = ("--trace", str(trace)) if argv[0] == "simulate" else ()
    proc = subprocess.run([sys.executable, "-m", "symdesign", *argv, *extra, "--plot", str(png)],
                          capture_output=True, text=True, timeout=300)
    assert proc.returncode == 2 and proc.stdout == ""
    assert proc.stderr.count("\n") == 1 and proc.stderr.startswith("symdesign: error: ")
    assert "diverged" in proc.stderr and "sample k=" in proc.stderr and "bound" in proc.stderr
    assert "Traceback" not in proc.stderr and "Warning" not in proc.stderr
    assert not trace.exists() and not png.exists()


@pytest.mark.parametrize("argv, words", [
    (("simulate", VEL, "--duration", "1e9"), ("--duration 1e+09", f"limited to {MAX_OUTER_SAMPLES}")),
    (("compare", VEL, "--duration", "1e9"), ("--duration 1e+09", "limited to")),
    (("validate", VEL, "--duration", "1e9"), ("--duration 1e+09", "limited to")),
    (("effort", VEL, "--true-plant", "1e9"), ("--true-plant 1e+09", "limited to")),
    (("sweep", VEL, "--vary", "J=±10%", "--samples", "4", "--duration", "1e9"),
     ("--duration 1e+09", "limited to")),
    (("simulate", VEL, "--duration", "2", "--set", "design.inner_sample_time=0.000001"),
     ("inner steps", "limited to 1000000")),
    (("simulate", VEL, "--duration", "0.001"), ("--duration 0.001", "one outer sample", "T = 0.01")),
    (("sweep", VEL, "--vary", "J=±10%", "--samples", "4", "--duration", "0.001"),
     ("--duration 0.001", "one outer sample")),
    (("effort", VEL, "--true-plant", "0.001"), ("--true-plant 0.001", "one outer sample")),
    (("validate", VEL, "--duration", "1e-9"), ("--duration 1e-09", "10 outer samples")),
    (("validate", VEL, "--duration", "0.05"), ("--duration 0.05", "10 outer samples")),
])
def test_work_out_of_bounds_is_refused_before_running(tmp_path, capsys, argv, words):
    out_table = tmp_path / "s.csv"
    extra = ("--out", str(out_table)) if argv[0] == "sweep" else ()
    code, out, err = run(capsys, *argv, *extra)
    assert code == 2 and out == "" and err.count("\n") == 1, err
    assert err.startswith("symdesign: error: ") and all(w in err for w in words), err
    assert not out_table.exists() and list(tmp_path.iterdir()) == []


def test_sweep_workers_beyond_the_limit_refused(capsys):
    code, out, err = run(capsys, "sweep", VEL, "--vary", "J=±10%", "--samples", "2",
                         "--duration", "0.05", "--workers", "100000")
    assert code == 2 and out == "" and err.count("\n") == 1 and "--workers 100000" in err


def test_ctrl_c_is_one_line_and_status_130(monkeypatch, capsys):
    import symdesign.cli.design as design_commands

    def interrupted(args):
        raise KeyboardInterrupt
    monkeypatch.setitem(design_commands.COMMANDS, "design", interrupted)
    from symdesign.cli import main
    assert main(["design", "examples/velocity_settling.toml"]) == 130
    assert capsys.readouterr().err == "symdesign: interrupted\n"
