"""``design --json``'s margins and compensator keys, ``symdesign margins``, and ``generate``'s
warning for an unstable compensator."""

import json

import pytest

from symdesign.cli import main
from symdesign.designs.margins import MARGIN_KEYS

EX = "examples"
KEYS = {"gain_margin", "gain_margin_frequency", "phase_margin", "phase_margin_frequency",
        "modulus_margin", "modulus_margin_frequency", "delay_margin", "peak_sensitivity",
        "peak_complementary_sensitivity", "bandwidth"}


def run(capsys, *argv):
    code = main(list(argv))
    out = capsys.readouterr()
    return code, out.out, out.err


def test_the_margin_keys_are_the_contract():
    assert set(MARGIN_KEYS) == KEYS and len(MARGIN_KEYS) == len(KEYS)


@pytest.mark.parametrize("name, stable", [("position_settling", True), ("position_itae", False)])
def test_design_json_has_margins_and_the_compensator(capsys, name, stable):
    code, out, _ = run(capsys, "design", f"{EX}/{name}.toml", "--json")
    data = json.loads(out)
    assert code == 0
    assert {"outer", "inner"} <= set(data["margins"])
    for loop in data["margins"].values():
        assert set(loop) == KEYS
        assert all(v is None or isinstance(v, float) for v in loop.values())
    assert data["controller_stable"] is stable
    assert all(isinstance(p, list) and len(p) == 2 for p in data["controller_poles"])
    assert len(data["controller_poles"]) == len(data["Dc"]) - 1
    assert any(abs(complex(*p)) >= 1 for p in data["controller_poles"]) is not stable


def test_no_crossing_is_null_in_json(capsys):
    # The velocity loop's outer |L| stays below 1: no phase margin, no delay margin.
    _, out, _ = run(capsys, "design", f"{EX}/velocity_settling.toml", "--json")
    outer = json.loads(out)["margins"]["outer"]
    assert outer["phase_margin"] is None and outer["phase_margin_frequency"] is None
    assert outer["delay_margin"] is None and outer["gain_margin"] > 1


def test_design_text_prints_margins_and_the_compensator(capsys):
    _, out, _ = run(capsys, "design", f"{EX}/position_itae.toml")
    assert "margins" in out and "gain margin" in out and "delay margin s" in out
    assert "compensator 1/Dc: UNSTABLE" in out
    _, out, _ = run(capsys, "design", f"{EX}/position_settling.toml")
    assert "compensator 1/Dc: stable" in out


def test_margins_command_json_equals_design_json(capsys):
    _, out, _ = run(capsys, "margins", f"{EX}/position_settling.toml", "--json")
    m = json.loads(out)
    _, out, _ = run(capsys, "design", f"{EX}/position_settling.toml", "--json")
    d = json.loads(out)
    assert set(m) == {"margins", "controller_poles", "controller_stable"}
    assert all(m[k] == d[k] for k in m)


def test_margins_plot_is_written(tmp_path, capsys):
    path = tmp_path / "m.png"
    code, out, _ = run(capsys, "margins", f"{EX}/position_itae.toml", "--plot", str(path))
    assert code == 0 and path.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert "phase margin" in out and "UNSTABLE" in out
    assert [p.name for p in tmp_path.iterdir()] == ["m.png"]          # no temporary left


def test_margins_bad_plot_is_one_line(tmp_path, capsys):
    code, _, err = run(capsys, "margins", f"{EX}/position_itae.toml", "--plot", str(tmp_path / "m.jpg"))
    assert code == 2 and err.count("\n") == 1 and "m.jpg" in err


def test_generate_warns_about_an_unstable_compensator(tmp_path, capsys):
    code, _, err = run(capsys, "generate", f"{EX}/position_itae.toml", "--out", str(tmp_path))
    assert code == 0 and "warning: the compensator 1/Dc(q) is UNSTABLE (pole z = 1.22633" in err
    assert "Warning: the compensator 1/Dc(q) is UNSTABLE" in (tmp_path / "position_itae.py").read_text()
    assert " * Warning: the compensator 1/Dc(q) is UNSTABLE" in (tmp_path / "position_itae.c").read_text()
    entry = json.loads((tmp_path / "MANIFEST.json").read_text())["controllers"]["position_itae"]
    assert entry["controller_stable"] is False and "UNSTABLE" in entry["compensator_note"]


def test_generate_says_nothing_for_a_stable_compensator(tmp_path, capsys):
    code, _, err = run(capsys, "generate", f"{EX}/position_settling.toml", "--out", str(tmp_path))
    # The only line on stderr is the quantization report, which says the loop is stable.
    assert code == 0 and "warning" not in err and "UNSTABLE" not in err
    assert err.splitlines() == [line for line in err.splitlines() if line.startswith("quantization ")]
    assert "UNSTABLE" not in (tmp_path / "position_settling.py").read_text()
    entry = json.loads((tmp_path / "MANIFEST.json").read_text())["controllers"]["position_settling"]
    assert "controller_stable" not in entry and "compensator_note" not in entry
