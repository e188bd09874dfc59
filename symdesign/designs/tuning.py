"""Step-response metrics and the automatic choice of ``Pv`` and ``Pp``.

The thesis picked ``Pv`` and ``Pp`` by hand in a root-locus tool.  Here they can be
chosen by a stated criterion (:data:`CRITERION`): the fastest 2 % settling time of the
closed loop ``Tf(s)``'s step response, subject to an overshoot of at most ``PO``.

The step response is computed exactly from the closed forms: the ZOH discretization
of ``Tf`` at a fine step ``h`` reproduces the continuous step response at ``k h``
without error, so the metrics only carry the resolution of the grid.  Candidates are
evaluated as arrays (the closed forms broadcast), on a logarithmic grid that is
refined twice around the best feasible point.

Examples
--------
>>> import numpy as np
>>> ts, po = second_order_step_metrics(663.82, 231317.0)
>>> round(ts, 4), round(po, 2)
(0.0125, 5.0)
"""

from __future__ import annotations

from typing import Any

import numpy as np

from symdesign.symbolic.numeric import NUMERIC

__all__ = ["CRITERION", "BAND", "settling_and_overshoot", "tf_step_metrics",
           "second_order_step_metrics", "choose_gains"]

CRITERION = "fastest 2 % settling time of the step response of Tf(s), subject to overshoot <= PO"
BAND = 0.02
_SAMPLES = 4000


def settling_and_overshoot(y: np.ndarray, h: float, band: float = BAND) -> tuple[float, float]:
    """2 % settling time and percent overshoot of unit-step samples ``y_k = y(k h)``.

    The settling time is the last crossing into the band, linearly interpolated;
    ``inf`` if the response has not settled by the end of the samples.
    """
    err = np.abs(y - 1.0)
    outside = np.nonzero(err > band)[0]
    overshoot = max(0.0, float(np.max(y)) - 1.0) * 100.0
    if outside.size == 0:
        return 0.0, overshoot
    k = int(outside[-1])
    if k >= len(y) - 2:
        return float("inf"), overshoot
    # Interpolate between k (outside) and k + 1 (inside).
    e0, e1 = err[k], err[k + 1]
    frac = (e0 - band) / (e0 - e1) if e0 != e1 else 0.0
    return float((k + frac) * h), overshoot


def _horizon(den: np.ndarray) -> float:
    poles = np.roots(den)
    if np.any(poles.real >= 0):
        return float("nan")
    return 10.0 / float(np.min(-poles.real))


def tf_step_metrics(derivation, numbers: dict[str, Any]) -> tuple[np.ndarray, np.ndarray]:
    """Settling time (s) and overshoot (%) of ``Tf``'s step response, for array inputs.

    ``numbers`` may hold arrays (for example of ``Pv``); the result has their shape.
    Unstable candidates get ``inf`` settling time.
    """
    # Imported here: a design whose metrics are never read needs no scipy.
    from scipy.signal import lfilter
    base = derivation.evaluate(numbers)
    den = [np.asarray(c, dtype=float) for c in base["Tf_den"]]
    shape = np.broadcast(*den).shape
    den = np.stack([np.broadcast_to(c, shape) for c in den], axis=-1).reshape(-1, len(den))
    horizons = np.array([_horizon(d) for d in den])
    h = np.where(np.isfinite(horizons), horizons, 1.0) / _SAMPLES
    sampled = dict(numbers)
    sampled["T"] = h.reshape(shape) if shape else h[0]
    zoh = derivation.evaluate(sampled)
    Np = np.stack([np.broadcast_to(np.asarray(c, dtype=float), shape) for c in zoh["Np"]],
                  axis=-1).reshape(-1, len(zoh["Np"]))
    Dp = np.stack([np.broadcast_to(np.asarray(c, dtype=float), shape) for c in zoh["Dp"]],
                  axis=-1).reshape(-1, len(zoh["Dp"]))
    ts = np.full(len(den), np.inf)
    po = np.full(len(den), np.inf)
    step = np.ones(_SAMPLES + 1)
    for i in range(len(den)):
        if not np.isfinite(horizons[i]):
            continue
        with np.errstate(all="ignore"):
            y = lfilter(Np[i], Dp[i], step)
        if not np.all(np.isfinite(y)):      # the sampled recursion overflowed: not settled
            continue
        ts[i], po[i] = settling_and_overshoot(y, h[i])
    return ts.reshape(shape), po.reshape(shape)


def second_order_step_metrics(a1: float, a0: float) -> tuple[float, float]:
    """2 % settling time and overshoot (%) of ``a0 / (s^2 + a1 s + a0)`` (closed form).

    ``y(t) = 1 - e^{mt} (cosh(t sqrt(D)) - m t sinhc(t sqrt(D)))``, ``m = -a1/2``,
    ``D = a1^2/4 - a0``, entire in ``D``: real, repeated and complex poles alike.
    """
    m = -a1 / 2.0
    delta = a1 * a1 / 4.0 - a0
    horizon = 10.0 / (-m - np.sqrt(max(delta, 0.0)))
    t = np.linspace(0.0, horizon, 2 * _SAMPLES + 1)
    w = delta * t * t
    y = 1.0 - np.exp(m * t) * (NUMERIC["coshsqrt"](w) - m * t * NUMERIC["sinhcsqrt"](w))
    return settling_and_overshoot(y, t[1] - t[0])


def _grid_search(objective, lo: np.ndarray, hi: np.ndarray, points: int, rounds: int = 3):
    """Minimise ``objective(x) -> (cost, feasible)`` over a box in log10 space."""
    best = None
    for r in range(rounds):
        axes = [np.linspace(a, b, points if r == 0 else 21) for a, b in zip(lo, hi)]
        mesh = np.meshgrid(*axes, indexing="ij")
        cost, feasible = objective(*mesh)
        cost = np.where(feasible, cost, np.inf)
        idx = np.unravel_index(int(np.argmin(cost)), cost.shape)
        if not np.isfinite(cost[idx]):
            if best is None:
                return None
            break
        best = tuple(float(m[idx]) for m in mesh)
        steps = [(b - a) / ((points if r == 0 else 21) - 1) for a, b in zip(lo, hi)]
        lo = np.array([x - 2 * st for x, st in zip(best, steps)])
        hi = np.array([x + 2 * st for x, st in zip(best, steps)])
    return best


def _velocity_gain(derivation, numbers: dict[str, Any], wn: float) -> float:
    """``|G(j wn)|``, ``G(s) = e_v (sI - A + B K)^-1 B``: the placed loop from ``w`` to ``v``."""
    out = derivation.evaluate(numbers)
    A, B = np.array(out["A"], dtype=float), np.array(out["B"], dtype=float)
    K = np.array([float(np.asarray(k)) for k in out["K"]])[None, :]
    C = np.zeros((1, A.shape[0]))
    C[0, derivation.states.index("v")] = 1.0
    G = C @ np.linalg.solve(1j * wn * np.eye(A.shape[0]) - A + B @ K, B)
    return float(abs(G[0, 0]))


def choose_gains(derivation, numbers: dict[str, Any], *, loop: str) -> dict[str, Any]:
    """Choose the missing ``Pv`` (and, for the position loop, ``Pp``) by :data:`CRITERION`.

    Returns a dict with the chosen gains, the list of tuned names, the criterion and the
    settling time (s) and overshoot (%) the choice achieves.

    Raises
    ------
    ValueError
        When no candidate meets the overshoot bound (the caller turns it into a
        :class:`~symdesign.errors.ParameterError`).
    """
    J = float(numbers["J"])
    po_max = float(numbers["PO"]) * 100.0
    wn = float(np.asarray(derivation.evaluate(numbers)["wn"]))
    tune = [k for k in (("Pv", "Pp") if loop == "position" else ("Pv",)) if k not in numbers]
    # Natural scales: Pv/J ~ wn^2, and for the position loop Pp Pv/J ~ wn^3.
    scale = {"Pv": J * wn**2, "Pp": wn}
    if getattr(derivation, "states", ()):
        # A described plant: Pv crosses the placed loop's gain from w to v over at wn.
        scale["Pv"] = wn / _velocity_gain(derivation, numbers, wn)
    span = {"Pv": (-4.0, 1.5), "Pp": (-3.0, 1.5)}

    def objective(*logs):
        trial = dict(numbers)
        for name, lg in zip(tune, logs):
            trial[name] = scale[name] * 10.0**lg
        ts, po = tf_step_metrics(derivation, trial)
        return ts, (po <= po_max + 1e-9) & np.isfinite(ts)

    lo = np.array([span[k][0] for k in tune])
    hi = np.array([span[k][1] for k in tune])
    best = _grid_search(objective, lo, hi, points=161 if len(tune) == 1 else 41)
    if best is None:
        raise ValueError(f"no {' and '.join(tune)} gives a stable loop with overshoot <= {po_max:g} %")
    chosen = {name: scale[name] * 10.0**lg for name, lg in zip(tune, best)}
    final = dict(numbers, **chosen)
    ts, po = tf_step_metrics(derivation, final)
    return {"tuned": tune, "criterion": CRITERION, **chosen,
            "settling_time": float(ts), "overshoot": float(po)}
