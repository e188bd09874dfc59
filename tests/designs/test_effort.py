"""Effort-limited deadbeat: higher-degree Diophantine solutions."""

import json
from dataclasses import replace

import numpy as np
import pytest

from symdesign import load_config
from symdesign.cli import main
from symdesign.designs.effort import effort_table, table_of
from symdesign.designs.evaluate import design
from symdesign.errors import ConfigError, EffortLimitError
from symdesign.sim.exact import Scenario, simulate
from symdesign.sim.loader import generated_controller

EX = "examples"
SINE = ["reference.kind=sine", "reference.amplitude=3"]
CASES = {
    "velocity-step": ("velocity_settling", [], {}),
    "position-step": ("position_settling", [], {}),
    "position-step-force": ("position_settling", [], {"peak_force": 1e3}),
    "velocity-sine": ("velocity_settling", SINE, {}),
    "position-sine-force": ("position_settling", SINE, {"peak_force": 1e3}),
}
LINEAR = ["plant.Fc=0", "design.friction=omit"]


def run(capsys, *argv):
    code = main(list(argv))
    out = capsys.readouterr()
    return code, out.out, out.err


def poly_residual(a, x, b, y):
    """``max |a x + b y - 1|`` with numpy's polynomial product (independent of effort.py)."""
    P = np.polynomial.Polynomial
    s = (P(a) * P(x) + P(b) * P(y) - 1).coef
    return float(np.max(np.abs(s)))


@pytest.fixture(scope="module", params=list(CASES))
def case(request):
    example, sets, limits = CASES[request.param]
    d = design(load_config(f"{EX}/{example}.toml", sets))
    return d, effort_table(d, **limits)


def test_both_identities_hold_for_every_degree(case):
    d, tab = case
    assert [r.extra_degree for r in tab.rows] == list(range(5))
    for r in tab.rows:
        assert r.tracking_degrees == (len(d.Dr) - 2 + r.extra_degree, len(d.Np) - 2 + r.extra_degree)
        assert poly_residual(d.Np, r.N1, d.Dr, r.Q1) < 1e-13
        assert poly_residual(d.Np, d.N2, d.Dp, d.Dc) < 1e-13
        assert max(r.residual.values()) < 1e-13


def test_the_minimal_row_is_the_minimal_design(case):
    d, tab = case
    np.testing.assert_array_equal(tab.rows[0].N1, d.N1)
    np.testing.assert_array_equal(tab.rows[0].Q1, d.Q1)


def test_the_objective_never_increases_with_degree(case):
    d, tab = case
    lc, lu = tab.peak_command_limit, tab.peak_force_limit
    key = (lambda r: r.peak_force) if lu is not None and lc is None else (lambda r: r.peak_command)
    values = [key(r) for r in tab.rows]
    assert all(b <= a * (1 + 1e-9) for a, b in zip(values, values[1:])), values


def test_step_peak_command_falls_with_degree_and_costs_a_sample_each():
    d = design(load_config(f"{EX}/velocity_settling.toml"))
    tab = effort_table(d)
    peaks = [r.peak_command for r in tab.rows]
    assert all(b < a - 1e-3 for a, b in zip(peaks, peaks[1:])), peaks
    assert [r.settling_samples for r in tab.rows] == [2, 3, 4, 5, 6]
    assert peaks[-1] >= 1.0                     # never below the step's own steady command


def test_the_chosen_free_parameters_are_a_local_minimum():
    """Perturbing the optimiser's free parameters never lowers the peak command."""
    d = design(load_config(f"{EX}/velocity_settling.toml"))
    row = effort_table(d, max_extra_degree=2).rows[2]
    rng = np.random.default_rng(0)
    from scipy.signal import lfilter
    impulse = np.zeros(60)
    impulse[0] = 1.0

    def peak(N1):
        return float(np.max(np.abs(lfilter(np.convolve(d.Dp, N1), d.Dr, impulse))))
    assert peak(row.N1) == pytest.approx(row.peak_command, rel=1e-12)
    for _ in range(50):
        t = 1e-3 * rng.standard_normal(2)
        assert peak(np.array(row.N1) + np.convolve(d.Dr, t)) >= row.peak_command - 1e-12


@pytest.mark.parametrize("example, sets", [("velocity_settling", []), ("position_settling", []),
                                           ("velocity_settling", SINE)])
def test_reaches_the_reference_in_the_predicted_samples_on_the_linear_model(example, sets):
    """The generated controller of each degree, on the plant without Coulomb friction
    (the design model of ``omit``): ``y_k = r_k`` exactly from the predicted sample on,
    not one sample earlier; its command peaks as the table says."""
    cfg = load_config(f"{EX}/{example}.toml", sets + LINEAR)
    d = design(cfg)
    tab = effort_table(d, peak_force=1.0 if sets else None, max_extra_degree=3)
    for r in tab.rows:
        ctl = generated_controller(cfg, design=replace(d, N1=r.N1, Q1=r.Q1))
        tr = simulate(cfg, ctl, Scenario(duration=0.3 if not sets else 0.9))
        e = np.abs(tr.yk - tr.rk)
        n = r.settling_samples
        assert np.max(e[n:]) <= 1e-12 * np.max(np.abs(tr.rk)), (r.extra_degree, e[: n + 2])
        assert e[n - 1] > 1e-8
        assert np.max(np.abs(tr.ck)) == pytest.approx(r.peak_command, rel=1e-10)
        # the simulator's dense force (40 points per T) against the table's (20 per T)
        assert np.max(np.abs(tr.u)) == pytest.approx(r.peak_force, rel=1e-2)


def test_design_uses_the_lowest_degree_that_meets_the_limit(capsys):
    cfg = load_config(f"{EX}/position_settling.toml", ["design.peak_force=30"])
    d = design(cfg)
    tab = table_of(cfg)
    assert [r.meets_limit for r in tab.rows] == [False, False, True, True, True]
    assert d.effort["chosen_extra_degree"] == 2 and len(d.N1) == 3 and len(d.Q1) == 5
    assert tab.rows[2].peak_force <= 30 < tab.rows[1].peak_force
    np.testing.assert_array_equal(d.N1, tab.rows[2].N1)
    code, out, _ = run(capsys, "design", f"{EX}/position_settling.toml", "--set",
                       "design.peak_force=30", "--json")
    data = json.loads(out)
    assert code == 0 and data["effort"]["chosen_extra_degree"] == 2 and len(data["N1"]) == 3


def test_no_limit_leaves_the_design_unchanged():
    d = design(load_config(f"{EX}/velocity_settling.toml"))
    assert d.effort is None and len(d.N1) == 1 and d.to_dict()["effort"] is None


def test_effort_command_table_and_json(capsys):
    code, out, _ = run(capsys, "effort", f"{EX}/velocity_settling.toml", "--set",
                       "design.peak_command=1.2")
    assert code == 0
    assert "chosen: extra degree 2" in out and "settling samples" in out
    code, out, _ = run(capsys, "effort", f"{EX}/velocity_settling.toml", "--json")
    data = json.loads(out)
    assert code == 0 and data["chosen_extra_degree"] is None and len(data["rows"]) == 5
    assert set(data["rows"][0]) >= {"extra_degree", "tracking_degrees", "settling_samples",
                                    "peak_command", "peak_force", "meets_limit"}


@pytest.mark.parametrize("command", ["design", "effort", "generate"])
def test_a_limit_no_degree_meets_is_one_line_and_exit_2(capsys, tmp_path, command):
    extra = ["--out", str(tmp_path)] if command == "generate" else []
    code, out, err = run(capsys, command, f"{EX}/velocity_settling.toml", "--set",
                         "design.peak_command=0.5", *extra)
    assert code == 2 and out == "" and err.count("\n") == 1
    assert err.startswith("symdesign: error: design.peak_command = 0.5 cannot be met")
    assert "peak command 1.039" in err                    # the best achieved, at minimal + 4
    assert list(tmp_path.iterdir()) == []


def test_unmet_limit_is_a_typed_error():
    with pytest.raises(EffortLimitError, match="peak_force = 5"):
        design(load_config(f"{EX}/position_settling.toml", ["design.peak_force=5"]))


@pytest.mark.parametrize("sets, words", [
    (["design.peak_command=1", "design.tracking_degrees=[1, 2]"], "tracking_degrees"),
    (["design.peak_command=1", "design.controller=pole_placement"], "pole_placement"),
    (["design.peak_command=-1"], "must be > 0"),
    (["design.max_extra_degree=1.5"], "max_extra_degree"),
    (["design.peak_command=1", "reference.kind=ramp"], "ramp"),
])
def test_bad_effort_keys(capsys, sets, words):
    argv = ["design", f"{EX}/velocity_settling.toml"]
    for s in sets:
        argv += ["--set", s]
    code, out, err = run(capsys, *argv)
    assert code == 2 and err.count("\n") == 1 and words in err


def test_effort_needs_a_deadbeat_design():
    d = design(load_config(f"{EX}/velocity_settling.toml", ["design.controller=pole_placement"]))
    with pytest.raises(ConfigError, match="deadbeat"):
        effort_table(d)


@pytest.mark.parametrize("example, sets", [("velocity_settling", []), ("position_settling", [])])
def test_the_optimum_matches_an_independent_null_space_program(example, sets):
    """The same minimax over every solution of the raised-degree Sylvester system,
    parameterised by its numeric null space (not by ``Dr t``), reaches the same peak."""
    from scipy.linalg import null_space
    from scipy.optimize import linprog
    from scipy.signal import lfilter

    from symdesign.symbolic.diophantine import sylvester_array
    d = design(load_config(f"{EX}/{example}.toml", sets))
    tab = effort_table(d, max_extra_degree=3)
    impulse = np.zeros(tab.horizon)
    impulse[0] = 1.0
    for r in tab.rows[1:]:
        nx, ny = r.tracking_degrees
        M = sylvester_array(d.Np, d.Dr, nx, ny)
        rhs = np.zeros(M.shape[0])
        rhs[0] = 1.0
        zp = np.linalg.lstsq(M, rhs, rcond=None)[0]
        N = null_space(M)
        assert N.shape[1] == r.extra_degree

        def command(z, nx=nx):
            return lfilter(np.convolve(np.convolve(d.Dp, z[: nx + 1]), d.Nr), d.Dr, impulse)
        c_p = command(zp)
        C = np.column_stack([command(zp + N[:, j]) - c_p for j in range(N.shape[1])])
        k = N.shape[1]
        ones = -np.ones((C.shape[0], 1))
        res = linprog(np.r_[np.zeros(k), 1.0],
                      A_ub=np.vstack([np.hstack([C, ones]), np.hstack([-C, ones])]),
                      b_ub=np.r_[-c_p, c_p], bounds=[(None, None)] * k + [(0, None)], method="highs")
        assert res.status == 0
        assert res.x[-1] == pytest.approx(r.peak_command, rel=1e-7)


def test_generated_controller_holds_the_chosen_polynomials():
    cfg = load_config(f"{EX}/velocity_settling.toml", ["design.peak_command=1.2"])
    row = table_of(cfg).chosen
    ctl = generated_controller(cfg)
    assert ctl.outer_step(1.0, 0.0) == pytest.approx(row.N1[0], rel=1e-12)
    assert len(design(cfg).N1) == len(row.N1) == 3


def test_effort_true_plant_columns(capsys):
    """--true-plant simulates each degree on the Coulomb plant; for the position loop the
    linear model's peak force predicts it to within about Fc."""
    code, out, _ = run(capsys, "effort", f"{EX}/position_settling.toml", "--set",
                       "design.max_extra_degree=2", "--true-plant", "0.2", "--json")
    data = json.loads(out)
    assert code == 0 and len(data["rows"]) == 3
    for row in data["rows"]:
        assert set(row["true_plant"]) == {"settling_time", "peak_command", "peak_force"}
        assert abs(row["true_plant"]["peak_force"] - row["peak_force"]) <= 1.5 * 0.28


def test_check_and_validate_accept_an_effort_limited_design():
    from symdesign.verify.check import compare
    from symdesign.verify.validate import validate
    cfg = load_config(f"{EX}/position_settling.toml", ["design.peak_force=30"])
    assert compare(cfg).ok
    rep = validate(cfg, generated_controller(cfg), duration=0.1, inners=("continuous",),
                   disturbances=("none",))
    assert rep.ok, rep.differences
