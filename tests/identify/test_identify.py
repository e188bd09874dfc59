"""symdesign identify: known plants simulated, their parameters recovered inside the intervals.

Traces come from the project's own simulator (an open-loop force program or a generated
controller in closed loop, digital inner loop, one row per inner sample), with noise on
``v`` or an encoder's quantization on ``q``.
"""

from __future__ import annotations

import json
import subprocess
import sys

import numpy as np
import pytest

from symdesign.cli import main
from symdesign.config import config_from_dict, load_config
from symdesign.identify.estimate import identify
from symdesign.identify.trace import MeasuredTrace, TraceError, parse_trace
from symdesign.sim.exact import Scenario, simulate

COULOMB = {"J": 0.0023, "Fc": 0.28, "Fv": 0.0176}
STRIBECK = {**COULOMB, "model": "stribeck", "Fs": 0.4, "vs": 0.5}
VEL = "examples/velocity_settling.toml"


class ForceProgram:
    """An open-loop experiment: the force ``f(t)`` at each inner sample, held over ``Ti``."""

    loop, T, Ti, inner_ratio = "velocity", 0.01, 0.0005, 20
    K, Pv, Pp = (), None, None

    def __init__(self, f):
        self.f, self.n = f, 0

    def reset(self):
        self.n = 0

    def outer_step(self, r, y):
        return 0.0

    def inner_step(self, c, q, v):
        u = float(self.f(self.n * self.Ti))
        self.n += 1
        return u


def open_loop(plant, f, duration):
    cfg = config_from_dict({"plant": plant, "design": {"loop": "velocity", "Pv": 50.975}})
    tr = simulate(cfg, ForceProgram(f), Scenario(duration=duration, inner="digital"))
    rows = np.array(tr.inner_trace_rows(20))
    return rows[:, 0], rows[:, 4], rows[:, 5], rows[:, 6]


@pytest.fixture(scope="module")
def coulomb_run():
    # Slips both ways with varying speed, and sticks at each reversal.
    return open_loop(COULOMB, lambda t: 0.55 * np.sign(np.sin(4 * np.pi * t))
                     + 0.25 * np.sin(2 * np.pi * 5.3 * t), 1.0)


def inside(est, truth, widen=1.0):
    """Whether each true value lies in the estimate's interval (``widen`` times as wide)."""
    out = {}
    for k in ("J", "Fc", "Fv", "Fs", "vs"):
        if k in est.ci95:
            lo, hi = est.ci95[k]
            mid, half = (lo + hi) / 2, widen * (hi - lo) / 2
            out[k] = mid - half <= truth[k] <= mid + half
    return out


#: A single trace is checked against its intervals widened from 95 % to 99.9 % (a normal
#: quantile 3.29 instead of 1.96), so it fails by chance about once in a thousand per
#: parameter; the 95 % level itself is what the coverage test checks over many seeds.
WIDE = 3.29 / 1.96


def test_noise_on_v_is_recovered_inside_the_intervals(coulomb_run):
    t, u, _, v = coulomb_run
    rng = np.random.default_rng(7)
    est = identify(MeasuredTrace(t, u, None, v + rng.normal(0, 0.01, len(v))))
    assert all(inside(est, COULOMB, WIDE).values()), (est.params, est.ci95)
    assert est.residual_rms == pytest.approx(0.01, rel=0.1)


def test_quantized_position_only_is_recovered_without_differentiating(coulomb_run):
    t, u, q, _ = coulomb_run
    counts = 2 * np.pi / 4096                      # a 4096-count encoder
    est = identify(MeasuredTrace(t, u, np.round(q / counts) * counts, None))
    assert est.channel == "q" and all(inside(est, COULOMB, WIDE).values()), (est.params, est.ci95)
    assert est.params["Fc"] == pytest.approx(0.28, rel=0.05)


@pytest.fixture(scope="module")
def coarse_run():
    # The force held over 4 inner samples (2 ms), so every 4th row is a trace of its own.
    held = 4 * ForceProgram.Ti
    run = open_loop(COULOMB, lambda t: 0.55 * np.sign(np.sin(4 * np.pi * held * np.floor(t / held + 1e-9)))
                    + 0.25 * np.sin(2 * np.pi * 5.3 * held * np.floor(t / held + 1e-9)), 1.0)
    return tuple(x[::4] for x in run)


def test_the_intervals_have_about_their_stated_coverage(coarse_run):
    t, u, _, v = coarse_run
    hits, est_fc, half = [], [], []
    for seed in range(30):
        rng = np.random.default_rng(1000 + seed)
        est = identify(MeasuredTrace(t, u, None, v + rng.normal(0, 0.02, len(v))))
        hits.append(list(inside(est, COULOMB).values()))
        est_fc.append(est.params["Fc"])
        half.append((est.ci95["Fc"][1] - est.ci95["Fc"][0]) / 2)
    coverage = np.mean(hits, axis=0)
    assert np.all(coverage >= 0.8), coverage
    # The stated half-width (1.96 sigma) matches the seeds' spread of the estimate.
    ratio = np.std(est_fc) * 1.96 / np.mean(half)
    assert 0.6 < ratio < 1.6, ratio


def test_a_stribeck_plant():
    t, u, _, v = open_loop(STRIBECK, lambda t: 0.45 * np.sign(np.sin(3 * np.pi * t))
                           + 0.15 * np.sin(2 * np.pi * 4.1 * t), 0.7)
    rng = np.random.default_rng(5)
    est = identify(MeasuredTrace(t, u, None, v + rng.normal(0, 0.005, len(v))), "stribeck")
    assert set(est.params) == {"J", "Fc", "Fv", "Fs", "vs"}
    assert all(inside(est, STRIBECK, WIDE).values()), (est.params, est.ci95)


def test_closed_loop_trace_of_simulate_through_the_command_line(tmp_path, capsys):
    trace, plant = tmp_path / "run.csv", tmp_path / "plant.toml"
    assert main(["simulate", VEL, "--set", "reference.kind=sine", "--set", "reference.amplitude=3",
                 "--set", "true_plant.Fc=0.25", "--inner", "digital", "--duration", "1",
                 "--trace", str(trace), "--trace-every", "inner"]) == 0
    capsys.readouterr()
    # A tachometer's noise on v; q as the simulator recorded it.
    lines = trace.read_text().splitlines()
    head, rows = lines[:2], [r.split(",") for r in lines[2:]]
    rng = np.random.default_rng(11)
    for r in rows:
        r[6] = repr(float(r[6]) + float(rng.normal(0, 0.01)))
    noisy = tmp_path / "noisy.csv"
    noisy.write_text("\n".join(head + [",".join(r) for r in rows]) + "\n")
    assert main(["identify", str(noisy), "--json", "--out", str(plant)]) == 0
    out = json.loads(capsys.readouterr().out)
    assert set(out) == {"model", "J", "Fc", "Fv", "ci95", "residual_rms", "samples"}
    assert set(out["ci95"]) == {"J", "Fc", "Fv"} and out["samples"] == 2001
    truth = {**COULOMB, "Fc": 0.25}            # the true plant, not the design's
    for k, val in truth.items():
        lo, hi = out["ci95"][k]
        mid, half = (lo + hi) / 2, WIDE * (hi - lo) / 2
        assert mid - half <= val <= mid + half and out[k] == pytest.approx(val, rel=0.01)
    # The [plant] table is one that design accepts.
    cfg = load_config(VEL, [f"plant.{k}={v!r}" for k, v in
                            load_config_plant(plant).items()])
    assert cfg.plant.Fc == pytest.approx(0.25, rel=0.01)
    assert main(["design", _with_design(tmp_path, plant), "--json"]) == 0


def load_config_plant(path):
    import tomllib
    return tomllib.loads(path.read_text())["plant"]


def _with_design(tmp_path, plant):
    cfg = tmp_path / "identified.toml"
    cfg.write_text(plant.read_text() + '\n[design]\nloop = "velocity"\nPv = 50.975\n')
    return str(cfg)


def test_plot_and_text_output(tmp_path, coulomb_run, capsys):
    t, u, q, v = coulomb_run
    csv = tmp_path / "t.csv"
    csv.write_text("t,u,q,v,extra\n" + "".join(f"{float(a)!r},{float(b)!r},{float(c)!r},{float(d)!r},x\n"
                                              for a, b, c, d in zip(t, u, q, v)))
    png = tmp_path / "id.png"
    assert main(["identify", str(csv), "--plot", str(png)]) == 0
    out = capsys.readouterr().out
    assert "Fc" in out and "95 % interval" in out
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


@pytest.mark.parametrize(("text", "words"), [
    ("t,u,q\n" + "".join(f"{k * 0.01},0.5,{k}\n" for k in range(30)) + "0.3,0.5\n", "truncated"),
    ("t,u,q\n" + "".join(f"{(k % 25) * 0.01},0.5,{k}\n" for k in range(30)), "not strictly increasing"),
    ("t,u,q\n" + "".join(f"{k * 0.01},{'nan' if k == 7 else 0.5},{k}\n" for k in range(30)), "not finite"),
    ("t,u,q\n" + "".join(f"{k * 0.01},0.5,{k}\n" for k in range(5)), "at least 20"),
    ("t,u\n" + "".join(f"{k * 0.01},0.5\n" for k in range(30)), "neither a q nor a v"),
    ("time,u,q\n0,1,2\n", "no column 't'"),
    ("", "empty"),
])
def test_bad_traces_are_one_line_errors(text, words):
    with pytest.raises(TraceError) as info:
        parse_trace(text, "x.csv")
    assert words in str(info.value) and "\n" not in str(info.value)


def test_bad_trace_on_the_command_line_is_one_line_exit_2(tmp_path):
    bad = tmp_path / "bad.csv"
    bad.write_text("t,u,v\n" + "".join(f"{k * 0.01},0.5,{'x' if k == 3 else k}\n" for k in range(30)))
    out = tmp_path / "p.toml"
    res = subprocess.run([sys.executable, "-m", "symdesign", "identify", str(bad), "--out", str(out)],
                         capture_output=True, text=True)
    assert res.returncode == 2 and len(res.stderr.strip().splitlines()) == 1
    assert "is not a number" in res.stderr and not out.exists()


def test_a_trace_that_never_slips_is_refused():
    t = np.arange(100) * 0.001
    with pytest.raises(TraceError, match="slip"):
        identify(MeasuredTrace(t, np.full(100, 0.1), np.zeros(100), None))


def test_sweep_vary_from_draws_inside_the_identified_intervals(tmp_path, capsys):
    from symdesign.sweep.spec import SweepSpec, draw, vary_from
    ident = tmp_path / "ident.json"
    ident.write_text(json.dumps({"model": "coulomb", "J": 0.0023, "Fc": 0.25, "Fv": 0.0176,
                                 "ci95": {"J": [0.0022, 0.0024], "Fc": [0.24, 0.26],
                                          "Fv": [0.017, 0.018]}, "residual_rms": 0.01, "samples": 100}))
    cfg = load_config(VEL)
    vary = vary_from(str(ident), cfg)
    assert [(v.name, v.lo, v.hi) for v in vary] == [("J", 0.0022, 0.0024), ("Fc", 0.24, 0.26),
                                                    ("Fv", 0.017, 0.018)]
    vals = draw(SweepSpec(cfg, vary, samples=50))
    assert np.all(vals[:, 1] >= 0.24) and np.all(vals[:, 1] <= 0.26)
    assert main(["sweep", VEL, "--vary-from", str(ident), "--samples", "2", "--workers", "1",
                 "--duration", "0.1", "--json", "--no-progress"]) == 0
    assert json.loads(capsys.readouterr().out)["computed"] == 2
    ident.write_text("{}")
    res = subprocess.run([sys.executable, "-m", "symdesign", "sweep", VEL, "--vary-from", str(ident),
                          "--samples", "2"], capture_output=True, text=True)
    assert res.returncode == 2 and "ci95" in res.stderr and len(res.stderr.strip().splitlines()) == 1


def test_vary_from_draws_a_truncated_normal_where_the_json_says_so(tmp_path):
    from scipy import stats

    from symdesign.sweep.spec import SweepSpec, draw, vary_from
    ident = tmp_path / "ident.json"
    base = {"model": "coulomb", "ci95": {"J": [0.0022, 0.0024], "Fc": [0.0, 0.4]}}
    ident.write_text(json.dumps(base))
    cfg = load_config(VEL)
    uniform = draw(SweepSpec(cfg, vary_from(str(ident), cfg), samples=4000, seed=3))
    ident.write_text(json.dumps({**base, "distribution": {"Fc": "normal"}}))
    vary = vary_from(str(ident), cfg)
    assert [v.distribution for v in vary] == ["uniform", "normal"]
    assert "distribution" not in vary[0].plain() and vary[1].plain()["distribution"] == "normal"
    vals = draw(SweepSpec(cfg, vary, samples=4000, seed=3))
    np.testing.assert_array_equal(vals[:, 0], uniform[:, 0])      # J untouched by Fc's kind
    fc = vals[:, 1]
    assert np.all(fc >= 0.0)                                       # truncated at Fc = 0
    # The normal with [0, 0.4] as its 95 % interval, truncated to Fc >= 0.
    mean, sd = 0.2, 0.4 / (2 * 1.959963984540054)
    law = stats.truncnorm((0.0 - mean) / sd, np.inf, loc=mean, scale=sd)
    assert stats.kstest(fc, law.cdf).pvalue > 1e-3
    assert stats.kstest(uniform[:, 1], law.cdf).pvalue < 1e-6     # the test tells them apart
    ident.write_text(json.dumps({**base, "distribution": "normal"}))
    assert [v.distribution for v in vary_from(str(ident), cfg)] == ["normal", "normal"]
    for bad in ({"Fc": "cauchy"}, {"lam": "normal"}, 3):
        ident.write_text(json.dumps({**base, "distribution": bad}))
        res = subprocess.run([sys.executable, "-m", "symdesign", "sweep", VEL, "--vary-from", str(ident),
                              "--samples", "2"], capture_output=True, text=True)
        assert res.returncode == 2 and "distribution" in res.stderr, res.stderr
        assert len(res.stderr.strip().splitlines()) == 1
