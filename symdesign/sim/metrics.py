"""Scalar performance metrics of a simulated loop, read off a :class:`~symdesign.sim.trajectory.Trajectory`.

Every metric is a small function of the trajectory; :func:`metrics` gathers them in one
plain dict (keys :data:`METRIC_KEYS`, values ``float``, ``int`` for ``events``, or
``None`` when the metric does not apply to the run).  Integrals are trapezoids over
the *dense* series, which holds the located friction-mode switches, so no event falls
between two integration points.  Duplicated time points (left and right limits at an
event) are allowed: they add zero width.  Times are on the trajectory's own clock
(runs start at ``t = 0``).

Keys
----
settling_time : float or None
    Seconds.  Step reference: the last time ``|y - r_final| > band |r_final|``
    (``r_final = r[-1]``), linearly interpolated between the two dense points around
    the last exit from the band.  Ramp and sine: the time after which
    ``|e| = |r - y|`` stays within ``band * max|r|``.  ``inf`` when the run ends
    outside the band, ``t[0]`` when it never leaves it, ``None`` when the reference
    is zero (``r_final = 0`` for a step, ``max|r| = 0`` otherwise).
overshoot : float or None
    Percent overshoot of ``y`` beyond ``r_final``, in the direction of ``r_final``
    (``0.0`` when ``y`` never passes it).  Step reference only, ``None`` otherwise or
    when ``r_final = 0``.
iae : float
    ``integral |e| dt`` over the run.
itae : float
    ``integral t |e| dt`` over the run.
steady_state_error : float
    Time-weighted mean of ``|e|`` over the last 10 % of the duration.
reversal_error : float or None
    The largest ``|e|`` within ``± reversal_window`` seconds of any velocity reversal
    of the *reference motion* (:func:`velocity_reversal_times`): in the position loop
    an instant where ``dr/dt`` changes sign (:func:`reversal_times`; for
    ``A sin(w t)`` they are ``(k + 1/2) pi / w``), in the velocity loop, whose
    reference *is* the velocity, an instant where ``r`` changes sign
    (:func:`sign_changes`; ``k pi / w``, ``k >= 1``).  This is where Coulomb friction
    flips and the body may stick.  ``None`` when the reference motion does not reverse
    during the run (step, ramp, a short sine).
peak_force : float
    ``max |u|``, the motor force (dense).
peak_command : float
    ``max |c|``, the held outer command (dense).
intersample_ripple : float or None
    ``max_k max_{kT <= t <= (k+1)T} |y(t) - l_k(t)|`` where ``l_k`` is the straight
    line joining the samples ``(kT, y_k)`` and ``((k+1)T, y_{k+1})``: what the samples
    do not show.  ``None`` with fewer than two samples.
stick_time : float
    Total time spent in friction mode ``0`` (stick).
events : int
    Number of friction-mode switches, ``len(traj.events)``.

Examples
--------
A first-order step response ``y = 1 - exp(-t / tau)`` settles into the 2 % band at
``tau ln 50``:

>>> import math
>>> import numpy as np
>>> from symdesign.sim.trajectory import Trajectory
>>> tau, T = 0.01, 0.01
>>> t = np.linspace(0.0, 0.2, 20001)
>>> y = 1.0 - np.exp(-t / tau)
>>> zero, one = np.zeros_like(t), np.ones_like(t)
>>> k = slice(None, None, 100)                       # the samples kT, T = 100 dense steps
>>> traj = Trajectory(loop="velocity", T=T, t=t, r=one, y=y, c=one, u=2 * one, q=zero, v=y,
...                   d=zero, friction=zero, mode=np.ones(t.size, dtype=int),
...                   tk=t[k], rk=one[k], yk=y[k], ck=one[k], uk=2 * one[k], qk=zero[k], vk=y[k])
>>> m = metrics(traj, reference_kind="step")
>>> round(m["settling_time"] / tau, 4), round(math.log(50), 4)
(3.912, 3.912)
>>> m["overshoot"], m["reversal_error"], m["peak_force"], m["stick_time"], m["events"]
(0.0, None, 2.0, 0.0, 0)
>>> round(m["iae"], 6)                               # integral of exp(-t/tau): ~tau
0.01
>>> list(m) == list(METRIC_KEYS)
True
"""

from __future__ import annotations

import math

import numpy as np

from symdesign.config.vocabulary import REFERENCE_KINDS as KINDS
from symdesign.errors import ConfigError, ParameterError
from symdesign.sim.trajectory import STICK, Trajectory

__all__ = [
    "METRIC_KEYS",
    "metrics",
    "settling_time",
    "overshoot",
    "iae",
    "itae",
    "steady_state_error",
    "reversal_times",
    "sign_changes",
    "velocity_reversal_times",
    "reversal_error",
    "peak_force",
    "peak_command",
    "intersample_ripple",
    "stick_time",
    "event_count",
]

METRIC_KEYS = (
    "settling_time",
    "overshoot",
    "iae",
    "itae",
    "steady_state_error",
    "reversal_error",
    "peak_force",
    "peak_command",
    "intersample_ripple",
    "stick_time",
    "events",
)

# numpy < 2 has only np.trapz; the project supports numpy >= 1.26.
_trapezoid = getattr(np, "trapezoid", None) or np.trapz

# A slope below this fraction of the largest slope of r counts as flat (rounding noise
# on a plateau must not look like a reversal).
_FLAT_SLOPE = 1e-9


def metrics(
    traj: Trajectory,
    *,
    reference_kind: str,
    band: float = 0.02,
    reversal_window: float = 0.1,
) -> dict[str, float | None]:
    """All metrics of ``traj`` as a plain dict (keys :data:`METRIC_KEYS`, in that order).

    Parameters
    ----------
    traj : Trajectory
        The simulated run.
    reference_kind : {"step", "ramp", "sine"}
        The kind of the reference ``r``; decides how settling time and overshoot read.
    band : float
        Relative settling band (``0.02``: 2 %).
    reversal_window : float
        Half-width, in seconds, of the window around each reference reversal in which
        ``reversal_error`` looks for the largest error.

    Returns
    -------
    dict
        See the module docstring for each key; ``None`` marks "not applicable".
    """
    kind = _checked_kind(reference_kind)
    _check_trajectory(traj)
    return {
        "settling_time": settling_time(traj, reference_kind=kind, band=band),
        "overshoot": overshoot(traj, reference_kind=kind),
        "iae": iae(traj),
        "itae": itae(traj),
        "steady_state_error": steady_state_error(traj),
        "reversal_error": reversal_error(traj, window=reversal_window),
        "peak_force": peak_force(traj),
        "peak_command": peak_command(traj),
        "intersample_ripple": intersample_ripple(traj),
        "stick_time": stick_time(traj),
        "events": event_count(traj),
    }


def settling_time(traj: Trajectory, *, reference_kind: str, band: float = 0.02) -> float | None:
    """The time after which the output stays within the ``band`` (see the module docstring)."""
    kind = _checked_kind(reference_kind)
    if not (math.isfinite(band) and band > 0):
        raise ParameterError(f"settling band {band!r} must be a positive number (0.02 for 2 %)")
    t, r, y = _dense(traj.t), _dense(traj.r), _dense(traj.y)
    if kind == "step":
        scale = abs(float(r[-1]))
        dev = np.abs(y - r[-1])
    else:
        scale = float(np.max(np.abs(r)))
        dev = np.abs(r - y)
    if scale == 0.0:
        return None
    tol = band * scale
    outside = np.flatnonzero(~(dev <= tol))  # NaN counts as outside
    if outside.size == 0:
        return float(t[0])
    i = int(outside[-1])
    if i == t.size - 1:
        return math.inf
    # dev[i] > tol >= dev[i + 1]: the crossing of the band's edge on the segment.
    frac = (dev[i] - tol) / (dev[i] - dev[i + 1])
    return float(t[i] + (t[i + 1] - t[i]) * frac)


def overshoot(traj: Trajectory, *, reference_kind: str) -> float | None:
    """Percent overshoot of ``y`` beyond the final reference value (step reference only)."""
    if _checked_kind(reference_kind) != "step":
        return None
    y = _dense(traj.y)
    target = float(_dense(traj.r)[-1])
    if target == 0.0:
        return None
    excess = float(np.max(math.copysign(1.0, target) * (y - target)))
    return max(0.0, 100.0 * excess / abs(target))


def iae(traj: Trajectory) -> float:
    """Integral of ``|e|`` over the dense series (trapezoid)."""
    return float(_trapezoid(np.abs(traj.error), _dense(traj.t)))


def itae(traj: Trajectory) -> float:
    """Integral of ``t |e|`` over the dense series (trapezoid)."""
    t = _dense(traj.t)
    return float(_trapezoid(t * np.abs(traj.error), t))


def steady_state_error(traj: Trajectory, *, fraction: float = 0.1) -> float:
    """Time-weighted mean of ``|e|`` over the last ``fraction`` of the duration."""
    if not 0.0 < fraction <= 1.0:
        raise ParameterError(f"steady-state fraction {fraction!r} must be in (0, 1]")
    t = _dense(traj.t)
    ae = np.abs(traj.error)
    start = t[-1] - fraction * (t[-1] - t[0])
    if not t[-1] > start:
        return float(ae[-1])
    after = t > start
    ts = np.concatenate(([start], t[after]))
    es = np.concatenate(([np.interp(start, t, ae)], ae[after]))
    return float(_trapezoid(es, ts) / (t[-1] - start))


def reversal_times(t: np.ndarray, r: np.ndarray) -> np.ndarray:
    """Instants where ``dr/dt`` changes sign, from the dense reference.

    The slope of each segment of positive width is placed at the segment's midpoint;
    flat segments are skipped; a reversal lies where the slope's linear interpolation
    between two consecutive non-flat segments of opposite sign crosses zero.

    Examples
    --------
    >>> t = np.linspace(0.0, 4.0, 40001)
    >>> np.round(reversal_times(t, 3 * np.sin(2 * t)), 6)
    array([0.785398, 2.356194, 3.926991])
    >>> reversal_times(t, np.ones_like(t)).size
    0
    """
    t, r = _dense(t), _dense(r)
    dt = np.diff(t)
    wide = dt > 0
    slope = np.diff(r)[wide] / dt[wide]
    mid = (t[:-1] + dt / 2)[wide]
    finite = np.isfinite(slope)
    slope, mid = slope[finite], mid[finite]
    if slope.size == 0:
        return np.empty(0)
    scale = float(np.max(np.abs(slope)))
    steep = np.abs(slope) > _FLAT_SLOPE * scale
    slope, mid = slope[steep], mid[steep]
    flips = np.flatnonzero(np.sign(slope[:-1]) != np.sign(slope[1:]))
    sa, sb = slope[flips], slope[flips + 1]
    ta, tb = mid[flips], mid[flips + 1]
    return ta + (tb - ta) * sa / (sa - sb)


def sign_changes(t: np.ndarray, x: np.ndarray) -> np.ndarray:
    """Instants where ``x`` changes sign, linearly interpolated between dense points.

    Points where ``x`` is zero (to ``1e-12`` of its largest magnitude) are skipped, so
    a sine that starts at ``0`` does not reverse at ``t = 0``.

    Examples
    --------
    >>> t = np.linspace(0.0, 4.0, 40001)
    >>> np.round(sign_changes(t, 3 * np.sin(2 * t)), 6)
    array([1.570796, 3.141593])
    >>> sign_changes(t, np.ones_like(t)).size
    0
    """
    t, x = _dense(t), _dense(x)
    keep = np.isfinite(x)
    t, x = t[keep], x[keep]
    if x.size == 0:
        return np.empty(0)
    keep = np.abs(x) > 1e-12 * float(np.max(np.abs(x)))
    t, x = t[keep], x[keep]
    flips = np.flatnonzero(np.sign(x[:-1]) != np.sign(x[1:]))
    xa, xb = x[flips], x[flips + 1]
    ta, tb = t[flips], t[flips + 1]
    return ta + (tb - ta) * xa / (xa - xb)


def velocity_reversal_times(traj: Trajectory) -> np.ndarray:
    """Where the reference motion's velocity reverses: :func:`sign_changes` of ``r`` in the
    velocity loop, :func:`reversal_times` (sign changes of ``dr/dt``) in the position loop."""
    if traj.loop == "velocity":
        return sign_changes(traj.t, traj.r)
    return reversal_times(traj.t, traj.r)


def reversal_error(traj: Trajectory, *, window: float = 0.1) -> float | None:
    """Largest ``|e|`` within ``± window`` of a velocity reversal of the reference motion
    (:func:`velocity_reversal_times`); ``None`` without reversals."""
    if not (math.isfinite(window) and window >= 0):
        raise ParameterError(f"reversal window {window!r} must be a non-negative number of seconds")
    t = _dense(traj.t)
    e = np.asarray(traj.error, dtype=float)
    times = velocity_reversal_times(traj)
    if times.size == 0:
        return None
    worst = 0.0
    for tr in times:
        lo, hi = max(tr - window, t[0]), min(tr + window, t[-1])
        inside = (t >= lo) & (t <= hi)
        # The window's edges and centre too, in case no dense point falls inside.
        edges = np.interp([lo, tr, hi], t, e)
        worst = max(worst, float(np.max(np.abs(np.concatenate((edges, e[inside]))))))
    return worst


def peak_force(traj: Trajectory) -> float:
    """``max |u|`` over the dense series."""
    return float(np.max(np.abs(_dense(traj.u))))


def peak_command(traj: Trajectory) -> float:
    """``max |c|`` over the dense series."""
    return float(np.max(np.abs(_dense(traj.c))))


def intersample_ripple(traj: Trajectory) -> float | None:
    """Largest distance of the dense ``y`` from the chords joining consecutive samples ``yk``.

    The chords together are the piecewise-linear interpolation of ``(tk, yk)``; dense
    points outside ``[tk[0], tk[-1]]`` belong to no interval and are left out.
    """
    tk, yk = _dense(traj.tk), _dense(traj.yk)
    if tk.size < 2:
        return None
    t, y = _dense(traj.t), _dense(traj.y)
    between = (t >= tk[0]) & (t <= tk[-1])
    if not between.any():
        return 0.0
    return float(np.max(np.abs(y[between] - np.interp(t[between], tk, yk))))


def stick_time(traj: Trajectory) -> float:
    """Total time in friction mode ``0`` (stick).

    The mode is constant on each dense segment.  A point at a located event may carry
    either the old or the new mode (or be duplicated, once with each), so a segment
    whose left end is an event point and whose right end is not takes the right end's
    mode; every other segment takes its left end's mode.
    """
    t = _dense(traj.t)
    mode = np.asarray(traj.mode)
    event_t = np.sort(np.array([float(ev[0]) for ev in traj.events], dtype=float))
    at_event = _near_any(t, event_t)
    seg_mode = np.where(at_event[:-1] & ~at_event[1:], mode[1:], mode[:-1])
    return float(np.sum(np.diff(t)[seg_mode == STICK]))


def event_count(traj: Trajectory) -> int:
    """Number of friction-mode switches, ``len(traj.events)``."""
    return len(traj.events)


def _near_any(t: np.ndarray, points: np.ndarray) -> np.ndarray:
    """Which ``t`` coincide (to rounding) with one of the sorted ``points``."""
    if points.size == 0:
        return np.zeros(t.shape, dtype=bool)
    tol = 1e-12 * max(1.0, float(np.max(np.abs(t))))
    i = np.clip(np.searchsorted(points, t), 1, points.size) - 1
    j = np.clip(i + 1, 0, points.size - 1)
    return (np.abs(t - points[i]) <= tol) | (np.abs(t - points[j]) <= tol)


def _checked_kind(kind: str) -> str:
    if kind not in KINDS:
        raise ConfigError(f"reference kind {kind!r} is not one of {', '.join(KINDS)}")
    return kind


def _dense(a: np.ndarray) -> np.ndarray:
    return np.asarray(a, dtype=float)


def _check_trajectory(traj: Trajectory) -> None:
    """Shapes the metrics rely on: a non-decreasing dense time of >= 2 points, aligned series."""
    t = np.asarray(traj.t)
    if t.ndim != 1 or t.size < 2:
        raise ValueError(f"trajectory needs a 1-D dense time of at least 2 points, got shape {t.shape}")
    if np.any(np.diff(t) < 0):
        raise ValueError("trajectory dense time t must be non-decreasing")
    for name in ("r", "y", "c", "u", "mode"):
        if np.shape(getattr(traj, name)) != t.shape:
            raise ValueError(f"trajectory {name} has shape {np.shape(getattr(traj, name))}, t has {t.shape}")
    if np.shape(traj.tk) != np.shape(traj.yk):
        raise ValueError(f"trajectory tk has shape {np.shape(traj.tk)}, yk has {np.shape(traj.yk)}")
