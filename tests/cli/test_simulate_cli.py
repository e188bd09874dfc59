"""simulate / compare / validate on the command line, and validation of generated/."""

import csv
import json

import pytest

from symdesign import load_config
from symdesign.cli import main
from symdesign.codegen.generate import plan
from symdesign.sim.loader import load_module
from symdesign.sim.metrics import METRIC_KEYS
from symdesign.verify.validate import validate

VEL = "examples/velocity_settling.toml"


def run(capsys, *argv):
    code = main(list(argv))
    out = capsys.readouterr()
    return code, out.out, out.err


def test_simulate_json_trace_and_plot(tmp_path, capsys):
    trace, png = tmp_path / "t.csv", tmp_path / "r.png"
    code, out, _ = run(capsys, "simulate", VEL, "--duration", "0.2", "--disturbance", "step",
                       "--inner", "digital", "--json", "--trace", str(trace), "--plot", str(png))
    assert code == 0
    m = json.loads(out)
    assert set(METRIC_KEYS) <= set(m) and m["peak_force"] > 0
    rows = list(csv.reader(trace.open()))
    assert rows[0] == ["t", "r", "y", "c", "u", "q", "v"]
    assert len(rows) == 1 + 21 and float(rows[1][0]) == 0.0 and float(rows[-1][0]) == pytest.approx(0.2)
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" and png.stat().st_size > 10_000


def test_compare_four_cases(tmp_path, capsys):
    png = tmp_path / "c.png"
    code, out, _ = run(capsys, "compare", VEL, "--duration", "0.2", "--json", "--plot", str(png))
    assert code == 0 and sorted(json.loads(out)) == ["case 1", "case 2", "case 3", "case 4"]
    assert png.stat().st_size > 10_000


@pytest.mark.parametrize("argv, words", [
    (["--duration", "-1"], ["duration", "positive"]),
    (["--disturbance", "gust"], ["--disturbance", "'sine'"]),
    (["--inner", "fast"], ["--inner"]),
    (["--trace", "/no/such/dir/t.csv"], ["trace", "does not exist"]),
])
def test_simulate_bad_input(capsys, argv, words):
    code, out, err = run(capsys, "simulate", VEL, *argv)
    assert code == 2 and err.count("\n") == 1
    for w in words:
        assert w in err


def test_validate_fails_above_tolerance(capsys):
    code, out, _ = run(capsys, "validate", VEL, "--duration", "0.1", "--tol", "1e-300")
    assert code == 1 and "DISAGREE" in out


def test_validate_missing_controller_file(capsys):
    code, _, err = run(capsys, "validate", VEL, "--controller", "nope.py")
    assert code == 2 and "nope.py" in err


@pytest.mark.parametrize("item", plan("examples/generated.toml"), ids=lambda i: i["name"])
def test_every_committed_controller_validates(item):
    """CI: each controller in generated/ against the numeric twin's law, on every
    scenario (continuous and digital inner loop x no, step and sine disturbance)."""
    cfg = load_config(f"examples/{item['config']}", item["set"])
    ctl = load_module(f"generated/{item['name']}.py").Controller()
    rep = validate(cfg, ctl, duration=0.5)
    assert rep.ok, rep.differences


def test_controller_returning_nan_is_named_by_sample(tmp_path, capsys):
    bad = tmp_path / "bad.py"
    bad.write_text(
        "class Controller:\n"
        "    loop, T, Ti, inner_ratio = 'velocity', 0.01, 0.0005, 20\n"
        "    K, Pv, Pp = (0.3,), 50.0, None\n"
        "    def __init__(self):\n        self.k = 0\n"
        "    def reset(self):\n        self.k = 0\n"
        "    def outer_step(self, r, y):\n"
        "        self.k += 1\n"
        "        return float('nan') if self.k == 6 else r\n"
        "    def inner_step(self, c, q, v):\n        return 0.0\n")
    code, out, err = run(capsys, "validate", VEL, "--controller", str(bad), "--duration", "0.1")
    assert code == 2 and out == "" and err.count("\n") == 1
    assert "k=5" in err and "nan" in err
