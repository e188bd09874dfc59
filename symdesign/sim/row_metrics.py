"""The metrics of many simulated rows at once, from their dense arrays.

:func:`metrics_rows` gives, for each row of a stack of dense series of one length, the
dict :func:`symdesign.sim.metrics.metrics` gives for that row's
:class:`~symdesign.sim.trajectory.Trajectory`, without making one: a sweep that keeps
only the metric columns reads them straight off the batched simulation's arrays.

The values are the same bits as :func:`~symdesign.sim.metrics.metrics`'s.  Each metric
does the same floating-point operations in the same order per row: the elementwise parts
over the whole stack, the sums as numpy's sum over each row's last axis (the same
pairwise summation as for the row alone), and what reads a subset of a row whose length
differs from row to row (the steady-state tail, the stick segments, the reference
reversals) row by row with the scalar code.  So a row's values depend only on the row,
never on the rows stacked with it (``tests/sim/test_row_metrics.py``).

Examples
--------
>>> import numpy as np
>>> t = np.linspace(0.0, 1.0, 101)[None].repeat(2, axis=0)
>>> y = np.stack([1.0 - np.exp(-t[0] / 0.1), 1.0 - np.exp(-t[0] / 0.2)])
>>> one = np.ones_like(t)
>>> tk = t[0, ::10]
>>> m = metrics_rows(t, one, y, one, 2 * one, np.ones(t.shape, dtype=int), tk, y[:, ::10],
...                  [[], []], loop="velocity", reference_kind="step")
>>> [round(x["settling_time"], 2) for x in m], m[0]["overshoot"], m[1]["events"]
([0.39, 0.78], 0.0, 0)
"""

from __future__ import annotations

import math
from types import SimpleNamespace

import numpy as np

from symdesign.errors import ParameterError
from symdesign.sim.metrics import METRIC_KEYS, _checked_kind, reversal_error
from symdesign.sim.trajectory import STICK

__all__ = ["metrics_rows"]


def metrics_rows(
    t: np.ndarray,
    r: np.ndarray,
    y: np.ndarray,
    c: np.ndarray,
    u: np.ndarray,
    mode: np.ndarray,
    tk: np.ndarray,
    yk: np.ndarray,
    events: list[list],
    *,
    loop: str,
    reference_kind: str,
    band: float = 0.02,
    reversal_window: float = 0.1,
) -> list[dict[str, float | None]]:
    """The metrics of each row, as :func:`~symdesign.sim.metrics.metrics` of its trajectory.

    Parameters
    ----------
    t, r, y, c, u, mode : numpy.ndarray
        The dense series of the rows, ``(rows, points)`` each (as a
        :class:`~symdesign.sim.trajectory.Trajectory`'s ``t``, ``r``, ``y``, ``c``,
        ``u``, ``mode``).
    tk : numpy.ndarray
        The sample times, ``(samples,)`` (the same for every row) or ``(rows, samples)``.
    yk : numpy.ndarray
        The sampled outputs, ``(rows, samples)``.
    events : list
        Per row, its friction-mode events ``(t, old, new)``.
    loop : {"position", "velocity"}
        The loop (decides what a reversal of the reference motion is).
    reference_kind, band, reversal_window
        As for :func:`~symdesign.sim.metrics.metrics`.

    Returns
    -------
    list of dict
        Per row, the dict of :data:`~symdesign.sim.metrics.METRIC_KEYS`.

    Examples
    --------
    >>> t = np.array([[0.0, 0.5, 1.0]])
    >>> one = np.ones_like(t)
    >>> m, = metrics_rows(t, one, 0.5 * one, one, one, np.zeros((1, 3), dtype=int),
    ...                   t[0], 0.5 * one, [[]], loop="velocity", reference_kind="step")
    >>> m["iae"], m["stick_time"], m["settling_time"]
    (0.5, 1.0, inf)
    """
    kind = _checked_kind(reference_kind)
    if not (math.isfinite(band) and band > 0):
        raise ParameterError(f"settling band {band!r} must be a positive number (0.02 for 2 %)")
    if not (math.isfinite(reversal_window) and reversal_window >= 0):
        raise ParameterError(f"reversal window {reversal_window!r} must be a non-negative "
                             "number of seconds")
    t, r, y, c, u = (np.asarray(a, dtype=float) for a in (t, r, y, c, u))
    g = t.shape[0]
    if t.ndim != 2 or t.shape[1] < 2:
        raise ValueError(f"rows need a 2-D dense time of at least 2 points each, got {t.shape}")
    d = np.diff(t, axis=1)
    if np.any(d < 0):
        raise ValueError("trajectory dense time t must be non-decreasing")
    tk = np.broadcast_to(np.asarray(tk, dtype=float), np.shape(yk))
    yk = np.asarray(yk, dtype=float)
    e = r - y
    ae = np.abs(e)
    settle = _settling(t, r, y, kind, band)
    over = _overshoot(r, y, kind)
    iae = (d * (ae[:, 1:] + ae[:, :-1]) / 2.0).sum(axis=1)
    tae = t * ae
    itae = (d * (tae[:, 1:] + tae[:, :-1]) / 2.0).sum(axis=1)
    peak_force = np.abs(u).max(axis=1)
    peak_command = np.abs(c).max(axis=1)
    ripple = _ripple(t, y, tk, yk)
    flat = (r == r[:, :1]).all(axis=1)      # a constant reference never reverses
    steady = _steady(t, ae)
    stick = _stick(t, np.asarray(mode), d, events)
    out = []
    for i in range(g):
        row = SimpleNamespace(t=t[i], r=r[i], y=y[i], error=e[i], mode=mode[i],
                              events=events[i], loop=loop)
        out.append(dict(zip(METRIC_KEYS, (
            settle[i],
            over[i],
            float(iae[i]),
            float(itae[i]),
            steady[i],
            None if flat[i] else reversal_error(row, window=reversal_window),
            float(peak_force[i]),
            float(peak_command[i]),
            ripple[i],
            float(stick[i]),
            len(events[i]),
        ))))
    return out


def _sums_of_selected(x: np.ndarray, sel: np.ndarray) -> np.ndarray:
    """``x[i][sel[i]].sum()`` of each row: rows with as many selected points summed
    together (numpy's sum of each row of the same length: the same bits)."""
    out = np.zeros(x.shape[0])
    count = sel.sum(axis=1)
    for m in np.unique(count):
        if m == 0:
            continue
        rows = np.nonzero(count == m)[0]
        out[rows] = x[rows][sel[rows]].reshape(len(rows), int(m)).sum(axis=1)
    return out


def _steady(t, ae, fraction: float = 0.1) -> list:
    """:func:`~symdesign.sim.metrics.steady_state_error` of each row."""
    g = t.shape[0]
    start = t[:, -1] - fraction * (t[:, -1] - t[:, 0])
    out: list = [None] * g
    after = t > start[:, None]
    count = after.sum(axis=1)
    for i in np.nonzero(~(t[:, -1] > start))[0]:
        out[i] = float(ae[i, -1])
    for m in np.unique(count):
        rows = np.nonzero((count == m) & (t[:, -1] > start))[0]
        if not len(rows):
            continue
        m = int(m)
        first = np.array([np.interp(start[i], t[i], ae[i]) for i in rows])
        ts = np.concatenate([start[rows, None], t[rows][after[rows]].reshape(-1, m)], axis=1)
        es = np.concatenate([first[:, None], ae[rows][after[rows]].reshape(-1, m)], axis=1)
        dt = np.diff(ts, axis=1)
        val = (dt * (es[:, 1:] + es[:, :-1]) / 2.0).sum(axis=1) / (t[rows, -1] - start[rows])
        for i, v in zip(rows, val):
            out[i] = float(v)
    return out


def _stick(t, mode, d, events) -> np.ndarray:
    """:func:`~symdesign.sim.metrics.stick_time` of each row (its event points found as
    :func:`~symdesign.sim.metrics._near_any` finds them: a point within the tolerance of
    an event time is within it of one of the two event times around it)."""
    g = t.shape[0]
    at = np.zeros(t.shape, dtype=bool)
    n_ev = max((len(ev) for ev in events), default=0)
    if n_ev:
        pts = np.full((g, n_ev), np.nan)
        for i, ev in enumerate(events):
            pts[i, : len(ev)] = [float(x[0]) for x in ev]
        tol = 1e-12 * np.maximum(1.0, np.abs(t).max(axis=1))
        for j in range(n_ev):
            at |= np.abs(t - pts[:, j, None]) <= tol[:, None]
    seg_mode = np.where(at[:, :-1] & ~at[:, 1:], mode[:, 1:], mode[:, :-1])
    return _sums_of_selected(d, seg_mode == STICK)


def _settling(t, r, y, kind, band) -> list:
    """:func:`~symdesign.sim.metrics.settling_time` of each row."""
    if kind == "step":
        final = r[:, -1]
        scale = np.abs(final)
        dev = np.abs(y - final[:, None])
    else:
        scale = np.abs(r).max(axis=1)
        dev = np.abs(r - y)
    tol = band * scale
    outside = ~(dev <= tol[:, None])                 # NaN counts as outside
    n = t.shape[1]
    last = n - 1 - np.argmax(outside[:, ::-1], axis=1)
    out = []
    for i in range(t.shape[0]):
        if scale[i] == 0.0:
            out.append(None)
        elif not outside[i].any():
            out.append(float(t[i, 0]))
        elif last[i] == n - 1:
            out.append(math.inf)
        else:
            j = int(last[i])
            frac = (dev[i, j] - tol[i]) / (dev[i, j] - dev[i, j + 1])
            out.append(float(t[i, j] + (t[i, j + 1] - t[i, j]) * frac))
    return out


def _overshoot(r, y, kind) -> list:
    """:func:`~symdesign.sim.metrics.overshoot` of each row."""
    if kind != "step":
        return [None] * r.shape[0]
    target = r[:, -1]
    excess = (np.copysign(1.0, target)[:, None] * (y - target[:, None])).max(axis=1)
    return [None if target[i] == 0.0
            else max(0.0, 100.0 * float(excess[i]) / abs(float(target[i])))
            for i in range(r.shape[0])]


def _ripple(t, y, tk, yk) -> list:
    """:func:`~symdesign.sim.metrics.intersample_ripple` of each row: the chords as
    ``numpy.interp`` evaluates them (the same branches and formula, so the same bits)."""
    g, n = t.shape[0], tk.shape[1]
    if n < 2:
        return [None] * g
    between = (t >= tk[:, :1]) & (t <= tk[:, -1:])
    shared = bool((tk == tk[:1]).all())
    if shared:
        j = np.searchsorted(tk[0], t, side="right") - 1
    else:
        j = np.stack([np.searchsorted(tk[i], t[i], side="right") - 1 for i in range(g)])
    j = np.clip(j, 0, n - 1)
    jn = np.minimum(j + 1, n - 1)
    offset = (np.arange(g) * n)[:, None]
    if shared:
        xa, xb = tk[0][j], tk[0][jn]
    else:
        xa, xb = np.take(tk, j + offset), np.take(tk, jn + offset)
    yf = np.ascontiguousarray(yk).reshape(-1)
    ya = np.take(yf, j + offset)
    with np.errstate(divide="ignore", invalid="ignore"):
        # The slope of each interval once, then read per point (the same division of
        # the same numbers as per point: the same bits); a point at the last sample
        # takes the last interval's, and its chord is ``ya`` below anyway.
        per = (yk[:, 1:] - yk[:, :-1]) / (tk[:, 1:] - tk[:, :-1])
        slope = np.take(np.ascontiguousarray(per).reshape(-1),
                        np.minimum(j, n - 2) + (np.arange(g) * (n - 1))[:, None])
        chord = slope * (t - xa) + ya
        nan = np.isnan(chord)
        if nan.any():
            yb = np.take(yf, jn + offset)
            again = slope * (t - xb) + yb
            again = np.where(np.isnan(again) & (ya == yb), ya, again)
            chord = np.where(nan, again, chord)
    chord = np.where((j == n - 1) | (xa == t), ya, chord)
    dev = np.where(between, np.abs(y - chord), -np.inf)
    worst = dev.max(axis=1)
    return [float(worst[i]) if between[i].any() else 0.0 for i in range(g)]
