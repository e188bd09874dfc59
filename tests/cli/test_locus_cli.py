"""``symdesign locus``: the JSON contract, the text, the figure and one-line errors."""

import json

import pytest
import sympy as sp

from symdesign.cli import main

VEL, POS = "examples/velocity_settling.toml", "examples/position_settling.toml"


def run(capsys, *argv):
    code = main(list(argv))
    out = capsys.readouterr()
    return code, out.out, out.err


@pytest.mark.parametrize("cfg,gain", [(VEL, "Pv"), (POS, "Pp"), (POS, "Pv")])
def test_json_contract(capsys, cfg, gain):
    argv = ["locus", cfg, "--json"] + (["--gain", gain] if gain == "Pv" and cfg == POS else [])
    code, out, _ = run(capsys, *argv)
    assert code == 0
    data = json.loads(out)
    assert set(data) == {"gain", "polynomial", "breakaway", "chosen"}
    assert data["gain"] == gain
    assert sp.sympify(data["polynomial"]).free_symbols <= {sp.Symbol("s"), sp.Symbol(gain)}
    assert all(len(b) == 3 for b in data["breakaway"])
    assert set(data["chosen"]) == {"gain", "poles"}
    assert all(len(p) == 2 for p in data["chosen"]["poles"])


def test_velocity_numbers(capsys):
    _, out, _ = run(capsys, "locus", VEL, "--json")
    data = json.loads(out)
    assert data["breakaway"] == [[pytest.approx(92.0), pytest.approx(-200.0), 0.0]]
    assert data["chosen"]["gain"] == 50.975
    assert sorted(p[0] for p in data["chosen"]["poles"]) == pytest.approx([-333.555, -66.4449], rel=1e-5)


def test_text_names_the_marks(capsys):
    code, out, _ = run(capsys, "locus", POS)
    assert code == 0
    for needle in ("characteristic polynomial: s**3", "asymptotes: 3", "design: Pp = 1500",
                   "automatic tuning: Pp =", "thesis, Figure 3.27: Pp = 1500"):
        assert needle in out


def test_plot(tmp_path, capsys):
    path = tmp_path / "locus.png"
    code, _, _ = run(capsys, "locus", VEL, "--range", "0:200", "--plot", str(path))
    assert code == 0 and path.read_bytes()[:4] == b"\x89PNG"


@pytest.mark.parametrize("argv,needles", [
    (["--gain", "Pp"], ("--gain Pp", "velocity loop has only Pv")),
    (["--gain", "K"], ("invalid choice: 'K'",)),
    (["--range", "5"], ("--range '5'", "LO:HI")),
    (["--range", "9:1"], ("--range '9:1'",)),
    (["--range=-1:1"], ("--range '-1:1'",)),
    (["--range", "0:nan"], ("--range '0:nan'",)),
    (["--range", "0:1e308"], ("not finite at Pv =", "smaller --range")),
])
def test_bad_flags_are_one_line(capsys, one_line_error, argv, needles):
    one_line_error(main(["locus", VEL, *argv]), *needles)


def test_bad_plot_writes_nothing(tmp_path, one_line_error):
    path = tmp_path / "locus.jpg"
    one_line_error(main(["locus", VEL, "--plot", str(path)]), "unknown extension '.jpg'")
    assert not path.exists()
