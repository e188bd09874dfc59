"""The ``exact`` settling rule: the natural frequency whose placed poles settle at ``Ts``.

Under ``[design] settling_rule = "exact"`` the placed characteristic polynomial's unit-step
response settles in the 2 % band (:data:`BAND`) exactly at the requested settling time
``Ts`` (docs/method.md §2).  Its natural frequency ``wn`` is a number, not a closed form,
because the normalized settling time ``tau(zeta)`` of the prototype
``1 / (s^2 + 2 zeta s + 1)`` has none: the derivation takes it as the primary input
``wn_spec`` (:func:`design_numbers` adds it to a configuration's numbers).

- velocity loop (first order ``s + wn``): ``wn = ln(1/BAND) / Ts`` (closed form);
- position loop, ``method = "settling"``: ``wn = tau(zeta) / Ts`` with ``zeta`` of the
  overshoot (eq. 2.21), so the overshoot is the requested one;
- position loop, ``method = "itae"``: ``wn = tau(0.7) / Ts``, the ITAE polynomial's own
  normalized 2 % settling time.

:func:`normalized_settling_time` computes ``tau(zeta)`` from the closed-form step response
``y(t) = 1 - e^{-zeta t} (cosh(t sqrt(D)) + zeta t sinhc(t sqrt(D)))``, ``D = zeta^2 - 1``
(entire in ``D``: complex, repeated and real poles alike).  ``tau`` is discontinuous in
``zeta``: below one, the error's extrema are at the peaks ``t_k = k pi / sqrt(1 - zeta^2)``
with ``|e(t_k)| = PO^k``, and the last band exit jumps from one half-period to the next
where a peak equals the band.  So the last crossing is bracketed between the last peak
outside the band and the next one (where the error is monotone) and polished with
:func:`scipy.optimize.brentq`; for ``zeta >= 1`` the error is monotone from ``t = 0``.

Examples
--------
>>> round(normalized_settling_time(0.690107), 4)    # 5 % overshoot
5.9953
>>> round(normalized_settling_time(1.0), 4)         # critically damped
5.8339
>>> round(natural_frequency("velocity", "settling", 0.05, 0.01), 3)
391.202
"""

from __future__ import annotations

import functools
import math
from typing import Any

import numpy as np

from symdesign.config import Config
from symdesign.errors import ParameterError
from symdesign.symbolic.numeric import NUMERIC

__all__ = ["BAND", "ITAE_ZETA", "normalized_settling_time", "damping_ratio", "natural_frequency",
           "design_numbers", "placed_step_metrics", "placed_settling_time"]

#: The settling band (2 %), as in :data:`symdesign.designs.tuning.BAND`.
BAND = 0.02
#: The damping ratio of the second-order ITAE polynomial ``s^2 + 1.4 s + 1``.
ITAE_ZETA = 0.7
# brentq's absolute tolerance on the normalized time (far below the 0.1 % asked).
_XTOL = 1e-14


def _error(t: float, zeta: float) -> float:
    """``y(t) - 1`` of ``1 / (s^2 + 2 zeta s + 1)``, closed form, entire in ``zeta^2 - 1``."""
    w = (zeta * zeta - 1.0) * t * t
    return -math.exp(-zeta * t) * (float(NUMERIC["coshsqrt"](w)) + zeta * t
                                   * float(NUMERIC["sinhcsqrt"](w)))


@functools.lru_cache(maxsize=4096)
def _tau(zeta: float, band: float) -> float:
    from scipy.optimize import brentq
    if zeta < 1.0:
        wd = math.sqrt(1.0 - zeta * zeta)
        # |e(t_k)| = exp(-zeta k pi / wd): the last peak k with |e| > band, then the
        # crossing lies in (t_k, t_{k+1}), where s e(t) falls monotonically through band.
        decay = zeta * math.pi / wd
        k = 0 if decay == 0 else max(0, math.ceil(math.log(1.0 / band) / decay) - 1)
        while k > 0 and math.exp(-decay * k) <= band:
            k -= 1
        while math.exp(-decay * (k + 1)) > band:
            k += 1
        lo, hi = k * math.pi / wd, (k + 1) * math.pi / wd
        sign = 1.0 if _error(lo, zeta) > 0 else -1.0
    else:
        # Monotone from e(0) = -1: bracket by doubling.
        lo, hi, sign = 0.0, 1.0, -1.0
        while -_error(hi, zeta) > band:
            lo, hi = hi, 2.0 * hi
    return float(brentq(lambda t: sign * _error(t, zeta) - band, lo, hi, xtol=_XTOL,
                        rtol=4 * np.finfo(float).eps, maxiter=200))


def normalized_settling_time(zeta: Any, band: float = BAND) -> Any:
    """``tau(zeta)``: the 2 % settling time of ``1 / (s^2 + 2 zeta s + 1)`` (``wn = 1``).

    The last time the unit-step response is outside ``1 +- band``; a loop placed at
    ``wn`` settles in ``tau(zeta) / wn``.  ``zeta`` may be an array (one root search per
    distinct value: a batch whose overshoot is fixed costs one).

    Raises
    ------
    ParameterError
        ``zeta`` is not positive and finite, or ``band`` not in (0, 1).

    Examples
    --------
    >>> [round(float(t), 4) for t in normalized_settling_time([0.5, 0.7, 2.0])]
    [8.0763, 5.9788, 14.8779]
    """
    z = np.asarray(zeta, dtype=float)
    if not (0.0 < band < 1.0):
        raise ParameterError(f"the settling band {band!r} must lie in (0, 1)")
    if z.size and not (np.all(np.isfinite(z)) and np.all(z > 0)):
        raise ParameterError(f"the damping ratio {zeta!r} must be positive and finite for a "
                             "settling time")
    values, inverse = np.unique(z.ravel(), return_inverse=True)
    taus = np.array([_tau(float(v), float(band)) for v in values])
    out = taus[inverse].reshape(z.shape)
    return float(out) if out.ndim == 0 else out


def damping_ratio(po: float) -> float:
    """``zeta`` of a second-order loop overshooting by ``po`` (a fraction; eq. 2.21).

    Examples
    --------
    >>> round(damping_ratio(0.05), 6)
    0.690107
    """
    lp = math.log(po)
    return math.sqrt(lp * lp / (lp * lp + math.pi ** 2))


def natural_frequency(loop: str, method: str, po: Any, ts: Any) -> Any:
    """``wn`` of the ``exact`` rule: the placed polynomial settles (2 %) at ``ts``.

    ``po`` (a fraction) and ``ts`` (seconds) may be arrays; they broadcast.  Each
    distinct overshoot costs one root search, with scalar arithmetic, so a row of a
    batch gets the very number a single design of that row gets.

    Examples
    --------
    >>> round(float(natural_frequency("position", "settling", 0.05, 0.01)), 2)
    599.53
    >>> round(float(natural_frequency("position", "itae", 0.05, 0.01)), 2)
    597.88
    """
    ts = np.asarray(ts, dtype=float)
    if loop == "velocity":
        tau: Any = math.log(1.0 / BAND)
    elif method == "itae":
        tau = normalized_settling_time(ITAE_ZETA)
    else:
        p = np.asarray(po, dtype=float)
        if p.size and not np.all((p > 0) & (p < 1)):
            raise ParameterError(f"the overshoot {po!r} must lie in (0, 1) as a fraction")
        values, inverse = np.unique(p.ravel(), return_inverse=True)
        taus = np.array([normalized_settling_time(damping_ratio(float(v))) for v in values])
        tau = taus[inverse].reshape(p.shape)
    out = tau / ts
    return float(out) if np.ndim(out) == 0 else out


def _step_matrices(den: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The augmented matrix ``[[A, B], [0, 0]]`` of ``P(0) / P(s)`` in companion form, and
    the output row over its state ``(x, 1)``: ``y(t) = c expm(M t) e_last``."""
    n = len(den) - 1
    M = np.zeros((n + 1, n + 1))
    M[:n - 1, 1:n] = np.eye(n - 1)
    M[n - 1, :n] = -den[:0:-1]
    M[n - 1, n] = 1.0
    c = np.zeros(n + 1)
    c[0] = den[-1]
    return M, c


def placed_step_metrics(den: Any, band: float = BAND) -> tuple[float, float]:
    """The 2 % settling time (s) and the percent overshoot of the unit-DC-gain step response
    ``P(0) / P(s)`` of the monic polynomial ``den`` (descending ``s``), of any order.

    The response is exact at the points of a grid (``expm`` of the augmented companion
    matrix, a step apart); the last exit from the band is bracketed on the grid and
    polished with :func:`scipy.optimize.brentq` on the exact response.  Repeated roots
    are no special case.

    Raises
    ------
    ParameterError
        ``den`` is not monic with finite coefficients, or has a root with a real part >= 0.

    Examples
    --------
    >>> ts, po = placed_step_metrics([1.0, 1.0])          # 1/(s + 1): ln(50)
    >>> round(ts, 9), po
    (3.912023005, 0.0)
    >>> round(placed_step_metrics([1.0, 2 * 0.690107, 1.0])[0], 4)
    5.9953
    """
    from scipy.linalg import expm
    from scipy.optimize import brentq
    den = np.asarray(den, dtype=float)
    if den.ndim != 1 or len(den) < 2 or den[0] != 1.0 or not np.all(np.isfinite(den)):
        raise ParameterError(f"the placed polynomial {den.tolist()!r} must be monic of degree >= 1 "
                             "with finite coefficients")
    poles = np.roots(den)
    if np.any(poles.real >= 0):
        raise ParameterError(f"the placed polynomial {den.tolist()!r} has a root with a real part >= 0")
    M, c = _step_matrices(den)
    z0 = np.zeros(len(den))
    z0[-1] = 1.0
    horizon = 40.0 / float(np.min(-poles.real))
    samples = 8000
    for _ in range(8):
        h = horizon / samples
        phi = expm(M * h)
        z, ys = z0, np.empty(samples + 1)
        for k in range(samples + 1):
            ys[k] = c @ z
            z = phi @ z
        err = ys - 1.0
        outside = np.nonzero(np.abs(err) > band)[0]
        if outside.size == 0 or outside[-1] < samples:
            break
        horizon *= 2.0
    overshoot = max(0.0, float(np.max(ys)) - 1.0) * 100.0
    if outside.size == 0:
        return 0.0, overshoot
    k = int(outside[-1])
    sign = 1.0 if err[k] > 0 else -1.0

    def excess(t: float) -> float:
        return sign * (float(c @ expm(M * t)[:, -1]) - 1.0) - band

    ts = brentq(excess, k * h, (k + 1) * h, xtol=_XTOL, rtol=4 * np.finfo(float).eps, maxiter=200)
    return float(ts), overshoot


@functools.lru_cache(maxsize=1024)
def _placed_tau(den: tuple[float, ...], band: float) -> float:
    return placed_step_metrics(den, band)[0]


def placed_settling_time(loop: str, method: str, den: Any, band: float = BAND) -> float:
    """``tau_P``: the 2 % settling time of the placed polynomial normalized to ``wn = 1``
    (descending ``den``), so that ``wn = tau_P / Ts`` under the ``exact`` rule.

    For the rigid axis's targets (order 1 of the velocity loop, order 2 of the position
    loop) it is the closed-form rule of :func:`natural_frequency`; otherwise
    :func:`placed_step_metrics`.

    Examples
    --------
    >>> round(placed_settling_time("velocity", "settling", [1.0, 1.0]), 6)
    3.912023
    >>> round(placed_settling_time("velocity", "settling", [1.0, 6.0, 5.0]), 4)  # (s+1)(s+5)
    4.1352
    """
    den = tuple(float(c) for c in den)
    if loop == "velocity" and len(den) == 2:
        return math.log(1.0 / band)
    if loop == "position" and len(den) == 3 and den[2] == 1.0:
        return float(normalized_settling_time(den[1] / 2.0, band))
    return _placed_tau(den, band)


def design_numbers(cfg: Config, derivation: Any = None) -> dict[str, float]:
    """``cfg.numbers()`` with ``wn_spec`` when the configuration's rule is ``exact``.

    For a described plant (docs/plants.md) ``wn_spec = tau_P / Ts``, ``tau_P`` the
    normalized placed polynomial's settling time (:func:`placed_settling_time`), read from
    ``derivation`` (the configuration's, derived when not given) at ``wn_spec = 1``.

    Examples
    --------
    >>> from symdesign.config import config_from_dict
    >>> cfg = config_from_dict({"plant": {"J": 0.0023, "Fc": 0.28, "Fv": 0.0176},
    ...                         "design": {"loop": "velocity"}})
    >>> round(design_numbers(cfg)["wn_spec"], 3)
    391.202
    """
    numbers = cfg.numbers()
    d = cfg.design
    if not cfg.plant.is_rigid:
        if derivation is None:
            from symdesign.symbolic.cache import derive
            derivation = derive(cfg.structure())
        unit = derivation.evaluate({**numbers, "wn_spec": 1.0})["target"]
        tau = placed_settling_time(d.loop, d.method, [float(c) for c in unit])
        numbers["wn_spec"] = tau / numbers["Ts"]
        return numbers
    if d.settling_rule == "exact":
        numbers["wn_spec"] = float(natural_frequency(d.loop, d.method, numbers["PO"],
                                                     numbers["Ts"]))
    return numbers
