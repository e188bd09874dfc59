"""`symdesign report`: the chapter-3 grid, its figures, tables and the thesis's claims."""

from __future__ import annotations

import base64
import json
import re
from html import unescape
from html.parser import HTMLParser

import numpy as np
import pytest

from symdesign import cli
from symdesign.sim.metrics import METRIC_KEYS
from symdesign.studies.cases import CASES
from symdesign.studies.chapter3 import Run, ScenarioSpec, scenario_grid
from symdesign.studies.claims import evaluate_claims, sine_lag, verdict


@pytest.fixture(scope="module")
def report_dir(tmp_path_factory):
    out = tmp_path_factory.mktemp("report")
    assert cli.main(["report", "--out", str(out), "--quiet"]) == 0
    return out


@pytest.fixture(scope="module")
def report_json(report_dir):
    return json.loads((report_dir / "report.json").read_text())


def test_grid_is_chapter_3():
    grid = scenario_grid()
    assert len(grid) == 12
    assert {(s.loop, s.reference, s.disturbance) for s in grid} == {
        (lp, rf, d) for lp in ("velocity", "position") for rf in ("step", "sine")
        for d in ("none", "step", "sine")}
    with pytest.raises(Exception, match="loop 'torque'"):
        ScenarioSpec("torque", "step", "none", 1.0)


def test_report_holds_every_scenario_and_case(report_dir, report_json):
    assert [s["key"] for s in report_json["scenarios"]] == [s.key for s in scenario_grid()]
    for s in report_json["scenarios"]:
        assert [r["case"] for r in s["runs"]] == list(CASES)
        for r in s["runs"]:
            assert sorted(r["metrics"]) == sorted(METRIC_KEYS)
        assert (report_dir / s["figure"]).is_file()


def test_metrics_equal_simulate_json(report_json, capsys):
    # One run per scenario, cycling through the cases: every scenario and every case is covered.
    for i, s in enumerate(report_json["scenarios"]):
        run = s["runs"][i % 4]
        capsys.readouterr()
        assert cli.main(run["command"].split()[1:]) == 0
        assert json.loads(capsys.readouterr().out) == run["metrics"], run["command"]


class _Page(HTMLParser):
    def __init__(self):
        super().__init__()
        self.images, self.tables, self.open = [], 0, []

    def handle_starttag(self, tag, attrs):
        if tag == "img":
            self.images.append(dict(attrs)["src"])
        if tag == "table":
            self.tables += 1


def test_html_is_self_contained_with_real_figures(report_dir, report_json):
    html = (report_dir / "report.html").read_text()
    page = _Page()
    page.feed(html)
    loci = report_json["loci"]
    assert [entry["thesis_figure"] for entry in loci] == ["3.1", "3.27", "3.30"]
    assert len(page.images) == 12 + len(loci)
    assert not re.search(r'(src|href)="(?!data:|#)', html), "the page must not reference other files"
    for src, entry in zip(page.images, loci):           # the root loci come before the scenarios
        assert base64.b64decode(src.removeprefix("data:image/png;base64,")) == \
            (report_dir / entry["figure"]).read_bytes()
        assert entry["statement"] in unescape(html)
    for src, s in zip(page.images[len(loci):], report_json["scenarios"]):
        png = base64.b64decode(src.removeprefix("data:image/png;base64,"))
        assert png == (report_dir / s["figure"]).read_bytes()
    # A figure is a real plot: many colours (lines of four cases), not a blank canvas.
    from matplotlib.image import imread
    img = imread(report_dir / "figures" / "velocity-sine-none.png")
    colours = np.unique((img[..., :3] * 255).astype(int).reshape(-1, 3), axis=0)
    assert len(colours) > 50
    # Tables: the claims, the designs of both loops, one per root locus, the robustness
    # margins of the four example designs, one per scenario, and the cases' key.
    assert len(report_json["margins"]) == 4
    assert page.tables == 1 + 1 + 2 + len(loci) + 1 + 12


def test_claims_state_a_verdict_with_the_measured_figure(report_json):
    claims = report_json["claims"]
    statements = {c["statement"] for c in claims}
    assert statements == {"pole placement settles the velocity step in", "deadbeat settles the velocity step in",
                          "pole placement lags the sinusoid by", "a step disturbance adds to the settling time"}
    for c in claims:
        assert c["verdict"].startswith(("reproduced", "not reproduced"))
        assert c["measured"] is not None
        assert c["verdict"] == verdict(c["thesis"], c["measured"])
    by = {(c["statement"], c["loop"], c["case"]): c for c in claims}
    velocity = next(s for s in report_json["scenarios"] if s["key"] == "velocity-step-none")
    for run in velocity["runs"]:
        text = ("pole placement" if run["case"] in (1, 2) else "deadbeat") + " settles the velocity step in"
        assert by[(text, "velocity", run["case"])]["measured"] == run["metrics"]["settling_time"]
    summary = report_json["claims_summary"]
    assert summary["reproduced"] == sum(c["verdict"] == "reproduced" for c in claims)


def test_verdict_rule():
    assert verdict(0.02, 0.026) == "reproduced"
    assert verdict(0.02, 0.0261) == "not reproduced: larger than claimed"
    assert verdict(0.02, 0.01) == "not reproduced: smaller than claimed"
    assert verdict(0.02, None) == "not reproduced: not measurable"
    assert verdict(0.02, float("inf")) == "not reproduced: not measurable"


def test_sine_lag_of_a_simulated_first_order_loop():
    # Case 1's velocity loop is first order with pole a = (Fv + K) / J while slipping;
    # its lag behind a sine is atan(w / a) / w, up to the sampled command's half-sample delay.
    from symdesign.studies.chapter3 import run_grid
    spec = ScenarioSpec("velocity", "sine", "none", 4.0)
    res = run_grid([spec])[spec.key][1]
    lag = sine_lag(res.trajectory, 2.0)
    assert 0.0 < lag < 0.05
    assert evaluate_claims({spec.key: {1: res, 2: res}})[0].measured == pytest.approx(lag)


def test_run_command_is_the_cli_invocation():
    run = Run(ScenarioSpec("position", "sine", "step", 4.0), case=2, root=".")
    assert run.command() == (
        "symdesign simulate examples/position_settling.toml --set design.friction=tanh "
        "--set design.controller=pole_placement --set reference.kind=sine --set reference.amplitude=3.0 "
        "--set reference.omega=2.0 --disturbance step --duration 4.0 --json")
    cfg = run.config()
    assert (cfg.design.loop, cfg.design.controller, cfg.reference.kind) == ("position", "pole_placement", "sine")
    # Without a root, the configuration shipped with symdesign: the same file as examples/'s.
    shipped = Run(run.scenario, case=2)
    assert shipped.command().split()[2] == "symdesign/studies/configs/position_settling.toml"
    assert shipped.config() == cfg


def test_bad_output_folder_is_one_line_exit_2(tmp_path, capsys, monkeypatch):
    f = tmp_path / "file"
    f.write_text("x")
    import symdesign.studies.report as report

    def no_runs(*args, **kwargs):
        raise AssertionError("a bad --out must fail before the simulations run")

    monkeypatch.setattr(report, "build_report", no_runs)
    assert cli.main(["report", "--out", str(f), "--quiet"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "is a file" in err


def test_missing_examples_is_one_line_exit_2(tmp_path, capsys):
    assert cli.main(["report", "--out", str(tmp_path / "r"), "--root", str(tmp_path), "--quiet"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "examples/velocity_settling.toml" in err
    assert not (tmp_path / "r").exists()
