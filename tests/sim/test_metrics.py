"""Metrics and plots of a Trajectory, on synthetic runs with known answers."""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest

from symdesign.errors import ConfigError, ParameterError
from symdesign.sim import metrics as M
from symdesign.sim.plots import compare_figure, plot_compare, plot_response, response_figure, save_png
from symdesign.sim.trajectory import SLIP_BACKWARD, SLIP_FORWARD, STICK, Trajectory

PNG_SIGNATURE = b"\x89PNG\r\n\x1a\n"


def make_traj(t, r, y, *, T=0.01, u=None, c=None, mode=None, events=(), tk=None, yk=None, loop="velocity"):
    """A Trajectory from dense arrays; samples every ``T`` unless ``tk``/``yk`` are given."""
    t = np.asarray(t, dtype=float)
    r = np.broadcast_to(np.asarray(r, dtype=float), t.shape).copy()
    y = np.asarray(y, dtype=float)
    zero = np.zeros_like(t)
    u = zero if u is None else np.asarray(u, dtype=float)
    c = r if c is None else np.asarray(c, dtype=float)
    mode = np.full(t.shape, SLIP_FORWARD) if mode is None else np.asarray(mode)
    if tk is None:
        tk = np.arange(t[0], t[-1] + T / 2, T)
    tk = np.asarray(tk, dtype=float)
    yk = np.interp(tk, t, y) if yk is None else np.asarray(yk, dtype=float)

    def sample(a):
        return np.interp(tk, t, a)

    return Trajectory(
        loop=loop, T=T, t=t, r=r, y=y, c=c, u=u, q=zero, v=y, d=zero, friction=zero, mode=mode,
        tk=tk, rk=sample(r), yk=yk, ck=sample(c), uk=sample(u), qk=sample(zero), vk=yk,
        events=list(events),
    )


def first_order(tau=0.01, t_end=0.2, n=200001, amplitude=1.0):
    t = np.linspace(0.0, t_end, n)
    return make_traj(t, amplitude, amplitude * (1.0 - np.exp(-t / tau)))


def second_order(zeta, wn, t_end=0.1, n=200001):
    t = np.linspace(0.0, t_end, n)
    wd = wn * math.sqrt(1 - zeta**2)
    y = 1 - np.exp(-zeta * wn * t) / math.sqrt(1 - zeta**2) * np.sin(wd * t + math.acos(zeta))
    return make_traj(t, 1.0, y)


def lagged_sine(lag, *, amplitude=3.0, w=2.0, t_end=5.0, n=50001):
    t = np.linspace(0.0, t_end, n)
    return make_traj(t, amplitude * np.sin(w * t), amplitude * np.sin(w * (t - lag)))


# -- settling time ---------------------------------------------------------------------

@pytest.mark.parametrize("tau", [0.005, 0.01, 0.03])
def test_settling_time_of_first_order_step_is_tau_ln50(tau):
    traj = first_order(tau=tau, t_end=10 * tau)
    assert M.settling_time(traj, reference_kind="step") == pytest.approx(tau * math.log(50), rel=1e-6)


def test_settling_time_scales_with_band_and_negative_steps():
    tau = 0.01
    traj = first_order(tau=tau, amplitude=-2.5)
    assert M.settling_time(traj, reference_kind="step", band=0.05) == pytest.approx(tau * math.log(20), rel=1e-6)


def test_settling_time_interpolates_between_coarse_points():
    # |y - 1| = 1 - t on [0, 1]: leaves the 2 % band for good at t = 0.98 exactly.
    t = np.array([0.0, 0.5, 1.0])
    traj = make_traj(t, 1.0, t, T=0.5)
    assert M.settling_time(traj, reference_kind="step") == pytest.approx(0.98, abs=1e-12)


def test_settling_time_special_cases():
    t = np.linspace(0.0, 1.0, 101)
    assert M.settling_time(make_traj(t, 0.0, 0.1 * t), reference_kind="step") is None
    assert M.settling_time(make_traj(t, 0.0, 0.1 * t), reference_kind="sine") is None
    assert M.settling_time(make_traj(t, 1.0, 0.5 * t), reference_kind="step") == math.inf
    assert M.settling_time(make_traj(t, 1.0, np.ones_like(t)), reference_kind="step") == 0.0


def test_settling_time_of_tracking_reference_uses_amplitude():
    # ramp r = t, y = t - exp(-t/tau): |e| = exp(-t/tau) leaves band*max|r| = 0.02 at tau ln 50.
    tau = 0.05
    t = np.linspace(0.0, 1.0, 100001)
    traj = make_traj(t, t, t - np.exp(-t / tau))
    assert M.settling_time(traj, reference_kind="ramp") == pytest.approx(tau * math.log(50), rel=1e-6)
    # a sine lagging by a constant error amplitude 2A sin(w lag / 2) above the band never settles
    assert M.settling_time(lagged_sine(0.02), reference_kind="sine") == math.inf
    assert M.settling_time(lagged_sine(0.002), reference_kind="sine") == 0.0


def test_bad_reference_kind_and_band_are_named():
    traj = first_order()
    with pytest.raises(ConfigError, match="'square'.*step, ramp, sine"):
        M.metrics(traj, reference_kind="square")
    with pytest.raises(ParameterError, match="band"):
        M.settling_time(traj, reference_kind="step", band=-0.02)


# -- overshoot -------------------------------------------------------------------------

@pytest.mark.parametrize("zeta", [0.2, 0.5, 0.690107])
def test_overshoot_of_second_order_underdamped_step(zeta):
    traj = second_order(zeta, wn=480.955)
    expected = 100 * math.exp(-zeta * math.pi / math.sqrt(1 - zeta**2))
    assert M.overshoot(traj, reference_kind="step") == pytest.approx(expected, rel=1e-6)


def test_overshoot_thesis_design_is_five_percent():
    # docs/method.md §2: PO = 0.05 gives zeta = 0.690107.
    assert M.overshoot(second_order(0.690107, 480.955), reference_kind="step") == pytest.approx(5.0, abs=1e-4)


def test_overshoot_none_or_zero_when_not_applicable():
    assert M.overshoot(first_order(), reference_kind="step") == 0.0
    assert M.overshoot(first_order(amplitude=-1.0), reference_kind="step") == 0.0
    assert M.overshoot(lagged_sine(0.02), reference_kind="sine") is None
    t = np.linspace(0, 1, 11)
    assert M.overshoot(make_traj(t, 0.0, t), reference_kind="step") is None


def test_overshoot_of_negative_step():
    t = np.linspace(0.0, 1.0, 11)
    y = -np.minimum(1.5 * t * 10, 1.2)  # reaches -1.2 against r = -1: 20 %
    assert M.overshoot(make_traj(t, -1.0, y), reference_kind="step") == pytest.approx(20.0)


# -- IAE, ITAE, steady-state error -------------------------------------------------------

def test_iae_itae_of_constant_error_on_nonuniform_grid_with_event_duplicates():
    t = np.array([0.0, 0.1, 0.1, 0.35, 1.0, 1.0, 1.7, 2.0])
    traj = make_traj(t, 1.0, np.full(t.shape, 0.5))
    assert M.iae(traj) == pytest.approx(0.5 * 2.0, abs=1e-14)
    assert M.itae(traj) == pytest.approx(0.5 * 2.0**2 / 2, abs=1e-14)


def test_iae_of_first_order_step_is_tau():
    tau = 0.01
    traj = first_order(tau=tau, t_end=30 * tau)
    assert M.iae(traj) == pytest.approx(tau, rel=1e-6)
    assert M.itae(traj) == pytest.approx(tau**2, rel=1e-6)


def test_steady_state_error_is_time_weighted():
    # |e| = t on [0, 10]; the last 10 % is [9, 10], mean 9.5.  Points crowd near t = 10,
    # so a plain average of the samples would be close to 10.
    t = np.concatenate((np.linspace(0.0, 9.95, 200), np.linspace(9.951, 10.0, 1000)))
    traj = make_traj(t, 0.0, -t)
    assert M.steady_state_error(traj) == pytest.approx(9.5, abs=1e-12)
    assert np.mean(t[t >= 9]) > 9.9


def test_steady_state_error_of_constant_offset():
    t = np.linspace(0.0, 3.0, 301)
    y = np.where(t < 1.0, 0.0, 0.97)
    assert M.steady_state_error(make_traj(t, 1.0, y)) == pytest.approx(0.03, abs=1e-12)


# -- reversal error ----------------------------------------------------------------------

def test_reversal_times_of_a_sine():
    t = np.linspace(0.0, 10.0, 100001)
    w = 2.0
    times = M.reversal_times(t, 3 * np.sin(w * t))
    expected = [(k + 0.5) * math.pi / w for k in range(6)]  # the 7th, 10.21 s, is past the end
    np.testing.assert_allclose(times, expected, atol=1e-9)


def test_reversal_times_ignore_plateaus_and_zero_width_segments():
    t = np.array([0.0, 1.0, 1.0, 2.0, 3.0, 4.0])
    r = np.array([0.0, 1.0, 1.0, 1.0, 1.0, 0.0])  # up, flat, down: one reversal
    assert M.reversal_times(t, r).size == 1
    assert M.reversal_times(t, np.ones_like(t)).size == 0
    assert M.reversal_times(t, t).size == 0


@pytest.mark.parametrize("lag", [0.005, 0.02, -0.02])
@pytest.mark.parametrize("window", [0.05, 0.1])
def test_reversal_error_of_lagged_sine_position(lag, window):
    # Position loop: the motion reverses where dr/dt changes sign, t_r = (k + 1/2) pi / w.
    # e = 2A sin(w lag / 2) cos(w (t - lag / 2)); around t_r its largest |e| is at the
    # window's edge farthest from the zero of e at t_r + lag / 2.
    A, w = 3.0, 2.0
    traj = replace(lagged_sine(lag, amplitude=A, w=w, n=500001), loop="position")
    expected = 2 * A * math.sin(w * abs(lag) / 2) * math.sin(w * (window + abs(lag) / 2))
    assert M.reversal_error(traj, window=window) == pytest.approx(expected, rel=1e-6)


@pytest.mark.parametrize("lag", [0.005, 0.02, -0.02])
def test_reversal_error_of_lagged_sine_velocity(lag):
    # Velocity loop: r is the velocity, which reverses where r changes sign, t_r = k pi / w;
    # there |e| = |2A sin(w lag / 2) cos(w (t - lag / 2))| peaks at t_r + lag / 2, inside the window.
    A, w = 3.0, 2.0
    traj = lagged_sine(lag, amplitude=A, w=w, n=500001)
    assert traj.loop == "velocity"
    times = M.velocity_reversal_times(traj)
    np.testing.assert_allclose(times, math.pi / w * np.arange(1, times.size + 1), atol=1e-9)
    assert times.size >= 2
    assert M.reversal_error(traj) == pytest.approx(2 * A * math.sin(w * abs(lag) / 2), rel=1e-6)


def test_sign_changes_skip_zeros_and_interpolate():
    t = np.array([0.0, 1.0, 2.0, 3.0, 4.0])
    assert M.sign_changes(t, np.array([0.0, 1.0, -1.0, 0.0, -2.0])).tolist() == [1.5]
    assert M.sign_changes(t, np.array([0.0, 1.0, 0.0, 1.0, 3.0])).size == 0
    assert M.sign_changes(t, np.zeros(5)).size == 0


@pytest.mark.parametrize("loop, at", [("position", 3 * math.pi / 4), ("velocity", math.pi)])
def test_reversal_error_picks_the_worst_reversal_and_none_without_reversal(loop, at):
    t = np.linspace(0.0, 5.0, 50001)
    r = np.sin(2 * t)
    bump = 0.3 * np.exp(-(((t - at) / 0.01) ** 2))  # glitch at the 2nd reversal
    traj = make_traj(t, r, r - bump, loop=loop)
    assert M.reversal_error(traj) == pytest.approx(0.3, rel=1e-4)
    assert M.reversal_error(first_order()) is None
    assert M.reversal_error(make_traj(t, t, t, loop=loop)) is None


# -- peaks, ripple, stick time, events ----------------------------------------------------

def test_peaks_are_absolute_maxima():
    t = np.linspace(0.0, 1.0, 101)
    traj = make_traj(t, 1.0, t, u=np.sin(2 * np.pi * t) * 4 - 1, c=-3 * t)
    assert M.peak_force(traj) == pytest.approx(5.0)
    assert M.peak_command(traj) == 3.0


@pytest.mark.parametrize("T", [0.01, 0.05])
def test_intersample_ripple_of_parabola_is_quarter_T_squared(T):
    # y = t^2: the chord over [a, a + T] misses it by (t - a)(a + T - t), at most T^2/4.
    t = np.linspace(0.0, 1.0, 20001)
    traj = make_traj(t, 1.0, t**2, T=T)
    assert M.intersample_ripple(traj) == pytest.approx(T**2 / 4, rel=1e-9)


def test_intersample_ripple_of_sampled_sine_and_edge_cases():
    # y = sin(2 pi t / T) is zero at every sample: the ripple is the full amplitude.
    T = 0.01
    t = np.linspace(0.0, 0.1, 10001)
    traj = make_traj(t, 0.0, 0.2 * np.sin(2 * np.pi * t / T), T=T)
    assert M.intersample_ripple(traj) == pytest.approx(0.2, rel=1e-6)
    # straight lines have no ripple; points past the last sample are no interval's
    line = make_traj(t, 0.0, 3 * t + 1, T=T, tk=[0.0, 0.05], yk=[1.0, 1.15])
    assert M.intersample_ripple(line) == pytest.approx(0.0, abs=1e-12)
    one = make_traj(t, 0.0, t, tk=[0.0], yk=[0.0])
    assert M.intersample_ripple(one) is None


STICK_CASES = {
    # slip on [0, 0.3], stick on [0.3, 0.7], slip backward on [0.7, 1]; 0.4 s of stick
    "event point carries the new mode": (
        [0.0, 0.1, 0.2, 0.3, 0.5, 0.7, 0.9, 1.0],
        [1, 1, 1, 0, 0, -1, -1, -1],
    ),
    "event point carries the old mode": (
        [0.0, 0.1, 0.2, 0.3, 0.5, 0.7, 0.9, 1.0],
        [1, 1, 1, 1, 0, 0, -1, -1],
    ),
    "event point duplicated": (
        [0.0, 0.1, 0.2, 0.3, 0.3, 0.5, 0.7, 0.7, 0.9, 1.0],
        [1, 1, 1, 1, 0, 0, 0, -1, -1, -1],
    ),
}


@pytest.mark.parametrize("case", sorted(STICK_CASES))
def test_stick_time_counts_stick_segments_whatever_the_event_convention(case):
    t, mode = STICK_CASES[case]
    events = [(0.3, SLIP_FORWARD, STICK), (0.7, STICK, SLIP_BACKWARD)]
    traj = make_traj(t, 0.0, np.zeros(len(t)), mode=mode, events=events, T=0.1)
    assert M.stick_time(traj) == pytest.approx(0.4, abs=1e-12)
    assert M.event_count(traj) == 2


def test_stick_time_without_events_uses_left_end_mode():
    t = np.linspace(0.0, 1.0, 11)
    mode = np.where(t < 0.45, STICK, SLIP_FORWARD)
    traj = make_traj(t, 0.0, np.zeros_like(t), mode=mode)
    assert M.stick_time(traj) == pytest.approx(0.5)
    assert M.event_count(traj) == 0
    assert M.stick_time(make_traj(t, 0.0, np.zeros_like(t), mode=np.zeros(11, int))) == pytest.approx(1.0)


# -- the dict ----------------------------------------------------------------------------

def test_metrics_dict_has_exactly_the_keys_and_plain_values():
    m = M.metrics(lagged_sine(0.02), reference_kind="sine")
    assert tuple(m) == M.METRIC_KEYS
    assert set(M.METRIC_KEYS) == {
        "settling_time", "overshoot", "iae", "itae", "steady_state_error", "reversal_error",
        "peak_force", "peak_command", "intersample_ripple", "stick_time", "events",
    }
    for key, value in m.items():
        assert value is None or type(value) in (float, int), (key, type(value))
    assert m["overshoot"] is None
    assert type(m["events"]) is int
    assert m["reversal_error"] == pytest.approx(M.reversal_error(lagged_sine(0.02), window=0.1))


def test_metrics_passes_band_and_window_through():
    traj = lagged_sine(0.02)
    m = M.metrics(traj, reference_kind="sine", band=0.05, reversal_window=0.02)
    assert m["settling_time"] == 0.0  # |e| <= 2A sin(0.02) = 0.12 < 0.05 * 3
    assert m["reversal_error"] == pytest.approx(M.reversal_error(traj, window=0.02))


def test_metrics_rejects_malformed_trajectories():
    t = np.linspace(0.0, 1.0, 11)
    good = make_traj(t, 1.0, t)
    with pytest.raises(ValueError, match="non-decreasing"):
        M.metrics(make_traj(t[::-1], 1.0, t), reference_kind="step")
    bad = Trajectory(**{**good.__dict__, "y": t[:5]})
    with pytest.raises(ValueError, match="trajectory y has shape"):
        M.metrics(bad, reference_kind="step")


# -- plots -------------------------------------------------------------------------------

def four_cases():
    t = np.linspace(0.0, 0.1, 2001)
    return {f"case {i}": make_traj(t, 1.0, 1 - np.exp(-t / (0.005 * i))) for i in range(1, 5)}


def test_plot_response_writes_a_real_png(tmp_path):
    traj = second_order(0.5, 480.955, n=5001)
    path = plot_response(traj, tmp_path / "response.png", title="velocity step")
    data = path.read_bytes()
    assert path == tmp_path / "response.png"
    assert data[:8] == PNG_SIGNATURE
    assert len(data) > 10_000
    assert b"matplotlib" not in data.lower()  # no version in the metadata
    assert sorted(p.name for p in tmp_path.iterdir()) == ["response.png"]  # no temp file left


def test_response_figure_holds_reference_output_samples_and_error():
    traj = second_order(0.5, 480.955, n=5001)
    fig = response_figure(traj, title="velocity step")
    ax_y, ax_e = fig.axes
    labels = [line.get_label() for line in ax_y.get_lines()]
    assert labels == ["reference r", "output y", "samples y(kT)"]
    np.testing.assert_array_equal(ax_y.get_lines()[1].get_ydata(), traj.y)
    np.testing.assert_array_equal(ax_y.get_lines()[2].get_xdata(), traj.tk)
    errors = [line for line in ax_e.get_lines() if line.get_label() == "error e"]
    assert len(errors) == 1
    np.testing.assert_allclose(errors[0].get_ydata(), traj.r - traj.y)
    assert fig.get_suptitle() == "velocity step"
    assert ax_e.get_xlabel() == "time t [s]"


def test_plot_compare_overlays_cases_with_legend(tmp_path):
    cases = four_cases()
    fig = compare_figure(cases, title="four cases")
    ax_y, ax_e = fig.axes
    legend = [text.get_text() for text in ax_y.get_legend().get_texts()]
    assert legend == ["reference r", "case 1", "case 2", "case 3", "case 4"]
    assert [line.get_label() for line in ax_e.get_lines() if line.get_label().startswith("case")] == list(cases)
    path = plot_compare(cases, tmp_path / "compare.png", title="four cases")
    data = path.read_bytes()
    assert data[:8] == PNG_SIGNATURE and len(data) > 10_000


def test_plots_are_deterministic_and_replace_existing_files(tmp_path):
    cases = four_cases()
    a = plot_compare(cases, tmp_path / "a.png").read_bytes()
    target = tmp_path / "b.png"
    target.write_bytes(b"old")
    b = plot_compare(cases, target).read_bytes()
    assert a == b


def test_plot_into_missing_folder_is_a_config_error(tmp_path):
    missing = tmp_path / "nope" / "plot.png"
    with pytest.raises(ConfigError, match="does not exist"):
        plot_response(four_cases()["case 1"], missing)
    with pytest.raises(ConfigError, match="does not exist"):
        plot_compare(four_cases(), missing)
    with pytest.raises(ConfigError, match="at least one"):
        plot_compare({}, tmp_path / "empty.png")
    assert not (tmp_path / "empty.png").exists()


def test_failed_save_leaves_no_temp_file(tmp_path):
    class Broken:
        def savefig(self, *args, **kwargs):
            raise RuntimeError("disk full")

    with pytest.raises(RuntimeError, match="disk full"):
        save_png(Broken(), tmp_path / "x.png")
    assert list(tmp_path.iterdir()) == []


def test_importing_symdesign_does_not_import_matplotlib():
    import subprocess
    import sys

    code = "import sys, symdesign.sim.plots, symdesign.sim.metrics; print('matplotlib' in sys.modules)"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "False"


def test_long_runs_mark_one_sample_in_n():
    traj = lagged_sine(0.02, n=5001)  # 501 samples
    marks = response_figure(traj).axes[0].get_lines()[2]
    assert marks.get_label() == "samples y(kT), 1 in 4"
    assert marks.get_markevery() == 4
    np.testing.assert_array_equal(marks.get_xdata(), traj.tk)  # all samples kept as data
