"""Numeric implementations of the entire functions of :mod:`~symdesign.symbolic.expfuncs`.

numpy only (no SymPy): the printed closed forms a new parameter set evaluates call
these, so evaluating a cached derivation never imports SymPy.  Each is accurate where
the elementary quotient loses all digits (by power series near the removable
singularities) and broadcasts over arrays, element by element exactly as for scalars.

Examples
--------
>>> import numpy as np
>>> float(NUMERIC["expdd3"](np.array(0.0), np.array(0.0)))   # exp[0, 0, 0] = 1/2
0.5
>>> float(NUMERIC["coshsqrt"](np.array(-np.pi ** 2)))        # cos(pi)
-1.0
"""

from __future__ import annotations

import math

import numpy as np

__all__ = ["NUMERIC"]


def _coshsqrt_num(w):
    w = np.asarray(w, dtype=float)
    r = np.sqrt(np.abs(w))
    return np.where(w >= 0, np.cosh(r), np.cos(r))


def _sinhcsqrt_num(w):
    w = np.asarray(w, dtype=float)
    r = np.sqrt(np.abs(w))
    safe = np.where(r == 0, 1.0, r)
    # sinh(r)/r and sin(r)/r have no cancellation; only r == 0 needs its limit.
    val = np.where(w >= 0, np.sinh(safe), np.sin(safe)) / safe
    return np.where(r == 0, 1.0, val)


_SERIES_TERMS = 70
_INV_FACT = np.array([1.0 / math.factorial(k + 2) for k in range(_SERIES_TERMS)])


def _terms(radius, offset: int, cap: int):
    """How many series terms make ``(k+1) radius^k / (k+offset)!`` negligible (< 1e-18).

    Element by element for an array of radii, so that each element of an array gets
    the terms it would get alone: a batch evaluation equals the single ones bit for bit.
    """
    radius = np.asarray(radius, dtype=float)
    out = np.full(radius.shape, cap)
    open_ = np.ones(radius.shape, dtype=bool)
    term = np.ones(radius.shape)
    for k in range(1, cap):
        term = term * (radius / (k + offset))
        hit = open_ & ((k + 1) * term < 1e-18)
        out = np.where(hit, k + 1, out)
        open_ &= ~hit
        if not open_.any():
            break
    return out


def _expdd3_series(x, w):
    """sum_k h_k(x, y, -y)/(k+2)!, with h_k(x, y, -y) = sum_{i+2j=k} x^i w^j."""
    # Generating function 1/((1 - x t)(1 - w t^2)): h_k = x h_{k-1} + (w^(k/2) if k even).
    h = np.ones_like(x)
    wpow = np.ones_like(x)
    total = h * _INV_FACT[0]
    terms = _terms(np.maximum(np.abs(x), np.sqrt(np.abs(w))), 2, _SERIES_TERMS)
    for k in range(1, int(np.max(terms, initial=1))):
        h = x * h
        if k % 2 == 0:
            wpow = wpow * w
            h = h + wpow
        # Adding 0 leaves an element that needs no more terms exactly as it is.
        total = total + np.where(k < terms, h * _INV_FACT[k], 0.0)
    return total


def _phi1(z):
    """expm1(z)/z, 1 at 0."""
    safe = np.where(z == 0, 1.0, z)
    return np.where(z == 0, 1.0, np.expm1(safe) / safe)


def _expdd3_num(x, w):
    x, w = np.broadcast_arrays(np.asarray(x, dtype=float), np.asarray(w, dtype=float))
    y = np.sqrt(np.abs(w))
    radius = np.maximum(np.abs(x), y)
    if np.all(radius <= 4.0):
        return _expdd3_series(x, w)
    with np.errstate(all="ignore"):
        # Closed form, fine away from x**2 = w.
        closed = (np.exp(x) - _coshsqrt_num(w) - x * _sinhcsqrt_num(w)) / (x * x - w)
        # Near x = +y (w > 0): (exp[x, y] - exp[y, -y]) / (x + y); x + y is large there.
        near_plus = (np.exp(y) * _phi1(x - y) - _sinhcsqrt_num(w)) / (x + y)
        near_minus = (np.exp(-y) * _phi1(x + y) - _sinhcsqrt_num(w)) / (x - y)
        series = _expdd3_series(np.where(radius <= 4.0, x, 0.0), np.where(radius <= 4.0, w, 0.0))
    out = closed
    out = np.where((w > 0) & (np.abs(x - y) < 0.5), near_plus, out)
    out = np.where((w > 0) & (np.abs(x + y) < 0.5), near_minus, out)
    out = np.where(radius <= 4.0, series, out)
    return out


_SERIES4_TERMS = 90
_INV_FACT4 = np.array([1.0 / math.factorial(k + 3) for k in range(_SERIES4_TERMS)])


def _expdd4_series(xa, xb, w):
    """exp[xa, xb, y, -y] = e^c sum_k h_k(nodes - c)/(k+3)!, c the nodes' mean.

    h_k obeys h_k = e1 h_{k-1} - e2 h_{k-2} + e3 h_{k-3} - e4 h_{k-4}, with e_i the
    elementary symmetric polynomials of the shifted nodes, all real.
    """
    c = (xa + xb) / 4.0
    a, b = xa - c, xb - c
    sA, pA = a + b, a * b
    s2, p2 = -2.0 * c, c * c - w          # the pair y - c, -y - c
    e1, e2 = sA + s2, pA + p2 + sA * s2
    e3, e4 = sA * p2 + pA * s2, pA * p2
    h = [np.ones_like(xa), e1.copy()]
    h.append(e1 * h[1] - e2 * h[0])
    h.append(e1 * h[2] - e2 * h[1] + e3 * h[0])
    total = sum(h[k] * _INV_FACT4[k] for k in range(4))
    hm4, hm3, hm2, hm1 = h
    terms = _terms(np.maximum.reduce([np.abs(a), np.abs(b), np.abs(c) + np.sqrt(np.abs(w))]), 3,
                   _SERIES4_TERMS)
    for k in range(4, max(4, int(np.max(terms, initial=4)))):
        hk = e1 * hm1 - e2 * hm2 + e3 * hm3 - e4 * hm4
        total = total + np.where(k < terms, hk * _INV_FACT4[k], 0.0)
        hm4, hm3, hm2, hm1 = hm3, hm2, hm1, hk
    return np.exp(c) * total


def _expdd4_num(xa, xb, w):
    xa, xb, w = np.broadcast_arrays(*(np.asarray(a, dtype=float) for a in (xa, xb, w)))
    c = (xa + xb) / 4.0
    y = np.sqrt(np.abs(w))
    spread = np.maximum.reduce([np.abs(xa - c), np.abs(xb - c), np.abs(c) + y])
    small = spread <= 8.0
    if np.all(small):
        return _expdd4_series(xa, xb, w)
    with np.errstate(all="ignore"):
        diff = np.where(xa == xb, 1.0, xa - xb)
        quotient = (_expdd3_num(xa, w) - _expdd3_num(xb, w)) / diff
        # xa close to xb, far from +-y: (g(y) - g(-y)) / (2y) with g(z) = exp[xa, xb, z],
        # g(z) = (exp[xa, xb] - exp[xb, z]) / (xa - z); complex where w < 0.
        yc = np.sqrt(w.astype(complex))
        yc = np.where(yc == 0, 1.0, yc)
        e_ab = np.exp(xb) * _phi1(xa - xb)

        def g(z):
            d = xb - z
            e_bz = np.exp(z) * np.where(d == 0, 1.0, np.expm1(d) / np.where(d == 0, 1.0, d))
            return (e_ab - e_bz) / (xa - z)

        paired = ((g(yc) - g(-yc)) / (2.0 * yc)).real
        series = _expdd4_series(np.where(small, xa, 0.0), np.where(small, xb, 0.0),
                                np.where(small, w, 0.0))
    close_pair = np.abs(xa - xb) < 0.25 * spread
    out = np.where(close_pair, paired, quotient)
    return np.where(small, series, out)


def _cubicroot_num(a2, a1, a0):
    a2, a1, a0 = np.broadcast_arrays(*(np.asarray(a, dtype=float) for a in (a2, a1, a0)))
    P = a1 - a2 * a2 / 3.0
    Q = 2.0 * a2**3 / 27.0 - a2 * a1 / 3.0 + a0
    D = Q * Q / 4.0 + P**3 / 27.0
    with np.errstate(all="ignore"):
        # One real root: u = cbrt(-Q/2 - sign(Q) sqrt(D)) avoids cancellation.
        sq = np.sqrt(np.maximum(D, 0.0))
        u = np.cbrt(-Q / 2.0 - np.where(Q >= 0, 1.0, -1.0) * sq)
        one = np.where(u == 0, 0.0, u - P / (3.0 * np.where(u == 0, 1.0, u)))
        Pn = np.where(P < 0, P, -1.0)
        arg = np.clip(3.0 * Q / (2.0 * Pn) * np.sqrt(-3.0 / Pn), -1.0, 1.0)
        three = 2.0 * np.sqrt(-Pn / 3.0) * np.cos(np.arccos(arg) / 3.0)
    t = np.where((D >= 0) | (P >= 0), one, three)
    r = t - a2 / 3.0
    # Guarded Newton polish: the ZOH forms need a small residual char(r), not an exact r.
    for _ in range(3):
        f = ((r + a2) * r + a1) * r + a0
        df = (3.0 * r + 2.0 * a2) * r + a1
        with np.errstate(all="ignore"):
            step = np.where(df != 0, f / np.where(df != 0, df, 1.0), 0.0)
        cand = r - step
        fc = ((cand + a2) * cand + a1) * cand + a0
        r = np.where(np.isfinite(cand) & (np.abs(fc) < np.abs(f)), cand, r)
    return r


#: Numeric implementations, by function name, for evaluating printed closed forms.
NUMERIC = {
    "coshsqrt": _coshsqrt_num,
    "sinhcsqrt": _sinhcsqrt_num,
    "expdd3": _expdd3_num,
    "expdd4": _expdd4_num,
    "cubicroot": _cubicroot_num,
}
