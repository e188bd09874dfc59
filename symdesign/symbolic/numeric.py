"""Numeric implementations of the entire functions of :mod:`~symdesign.symbolic.expfuncs`.

numpy only (no SymPy): the printed closed forms a new parameter set evaluates call
these, so evaluating a cached derivation never imports SymPy.  Every function
broadcasts over arrays, element by element exactly as for scalars, and takes an
optional *scale* ``s``: it returns ``e^s`` times the function, computed without forming
``e^s`` or the unscaled value, so that ``e^{mT} cosh(T sqrt(Delta))`` is returned
whenever it is representable even where ``e^{mT}`` underflows and ``cosh`` overflows
(docs/numerics.md).

The divided differences of ``exp`` (:func:`divided_difference`) are evaluated by a
recursion that splits the two nodes farthest apart, ``f[x_0..x_n] = (f[x_1..x_n] -
f[x_0..x_{n-1}]) / (x_n - x_0)``, until the nodes of a sub-problem lie within
:data:`CLUSTER_RADIUS` of their mean ``c``; there ``e^c sum_k h_k(x - c)/(k + n - 1)!``
(``h_k`` the complete homogeneous symmetric polynomials) converges fast.  No quotient
has a small divisor, so coinciding, nearly coinciding and complex nodes all keep their
digits.  ``expdd3`` and ``expdd4`` first try their direct formula in real arithmetic
(:func:`_direct3`) with an estimate of its rounding error, and run that recursion only
on the elements where the estimate exceeds :data:`DIRECT_TOL` roundoffs.

Examples
--------
>>> import numpy as np
>>> float(NUMERIC["expdd3"](np.array(0.0), np.array(0.0)))   # exp[0, 0, 0] = 1/2
0.5
>>> float(NUMERIC["coshsqrt"](np.array(-np.pi ** 2)))        # cos(pi)
-1.0
>>> float(NUMERIC["coshsqrt"](np.array(1000.0 ** 2), np.array(-1000.5)))  # e^-1000.5 cosh(1000)
0.30326532985631666
"""

from __future__ import annotations

import cmath
import functools
import itertools
import math

import numpy as np

__all__ = ["NUMERIC", "divided_difference", "polyroots", "CLUSTER_RADIUS", "DIRECT_TOL"]

#: Nodes within this distance of their mean are summed as a series (module docstring).
CLUSTER_RADIUS = 1.0
#: Series terms: for a radius <= 1, term k is at most ``1/k!`` of the first for any number
#: of nodes (``h_k`` of ``n`` nodes is at most ``C(k + n - 1, n - 1)``), so term 24 is
#: below 1e-23 of it.
_SERIES_TERMS = 24
_INV_FACT = [1.0 / math.factorial(k) for k in range(_SERIES_TERMS + 8)]
_LN2 = math.log(2.0)
#: Above this exponent the leaves are computed at a lower scale and multiplied back.
_EXP_SAFE = 600.0
#: A root whose relative residual is below this is left as the eigenvalues give it.
_POLISH_ABOVE = 64 * np.finfo(float).eps


def _f(x):
    return np.asarray(x, dtype=float)


def _series(nodes: list[np.ndarray]) -> np.ndarray:
    """``exp[nodes]`` by its series about the nodes' mean (complex arrays)."""
    n = len(nodes)
    c = sum(nodes) / n
    shifted = [x - c for x in nodes]
    first = shifted[0]
    H = [np.ones_like(first)]
    for _ in range(1, _SERIES_TERMS):
        H.append(H[-1] * first)
    for xj in shifted[1:]:
        for k in range(1, _SERIES_TERMS):
            H[k] = H[k] + xj * H[k - 1]
    total = H[_SERIES_TERMS - 1] * _INV_FACT[_SERIES_TERMS - 1 + n - 1]
    for k in range(_SERIES_TERMS - 2, -1, -1):         # smallest terms first
        total = total + H[k] * _INV_FACT[k + n - 1]
    return np.exp(c) * total


@functools.cache
def _pairs(n: int) -> tuple[list[tuple[int, int]], np.ndarray]:
    """The node pairs of ``n`` nodes, and for each the order putting it first and last."""
    pairs = list(itertools.combinations(range(n), 2))
    perms = np.array([[i, *[k for k in range(n) if k not in (i, j)], j] for i, j in pairs])
    return pairs, perms


def _dd(nodes: list[np.ndarray]) -> np.ndarray:
    """Divided difference of ``exp`` at complex ``nodes`` (same shapes); see the module docstring."""
    n = len(nodes)
    if n == 1:
        return np.exp(nodes[0])
    c = sum(nodes) / n
    radius = np.maximum.reduce([np.abs(x - c) for x in nodes])
    near = radius <= CLUSTER_RADIUS
    if np.all(near):
        return _series(nodes)
    if not np.any(near):
        return _split(nodes)
    # Mixed (arrays only): each element by its own branch, on the compacted elements.
    out = np.empty(np.shape(c), dtype=complex)
    out[near] = _series([x[near] for x in nodes])
    far = ~near
    out[far] = _split([x[far] for x in nodes])
    return out


def _split(nodes: list[np.ndarray]) -> np.ndarray:
    """``(f[x_1..x_n] - f[x_0..x_{n-1}]) / (x_n - x_0)`` at the two nodes farthest apart."""
    n = len(nodes)
    pairs, perms = _pairs(n)
    dist = np.stack([np.abs(nodes[i] - nodes[j]) for i, j in pairs], axis=-1)
    pick = np.argmax(dist, axis=-1)
    # Order the nodes so that the farthest pair comes first and last.
    stacked = np.stack(nodes, axis=-1)
    ordered = np.take_along_axis(stacked, perms[pick], axis=-1)
    xs = [ordered[..., k] for k in range(n)]
    return (_dd(xs[1:]) - _dd(xs[:-1])) / (xs[-1] - xs[0])


def divided_difference(nodes, scale=0.0) -> np.ndarray:
    """``e^scale exp[nodes]``: the divided difference of ``exp`` at ``nodes`` (a list of
    real or complex arrays, broadcast together), times ``e^scale``; complex.

    Where ``scale + max Re(node)`` is above 600 the leaves are computed 600 lower and
    the result multiplied back, so a representable result never overflows on the way.

    Examples
    --------
    >>> import numpy as np
    >>> round(float(divided_difference([0.0, 0.0]).real), 15)            # exp'(0)
    1.0
    >>> x = divided_difference([np.array([1.0, 1.0]), np.array([1.0, 1.0 + 1e-9])])
    >>> bool(np.allclose(x.real, np.e, rtol=1e-8))
    True
    """
    arrays = np.broadcast_arrays(*(np.asarray(x, dtype=complex) for x in nodes),
                                 np.asarray(scale, dtype=float))
    scale = arrays[-1]
    top = scale + np.maximum.reduce([x.real for x in arrays[:-1]])
    lift = np.where(np.isfinite(top), np.maximum(top - _EXP_SAFE, 0.0), 0.0)
    with np.errstate(all="ignore"):
        shifted = [x + (scale - lift) for x in arrays[:-1]]
        val = _dd(shifted)
        half = np.exp(lift / 2.0)
        return val * half * half


def _root(w):
    """``sqrt(w)`` as a complex array: real for ``w >= 0``, imaginary for ``w < 0``."""
    w = np.asarray(w, dtype=float)
    r = np.sqrt(np.abs(w))
    return np.where(w >= 0, r + 0j, 1j * r)


def _held(a: np.ndarray, by: np.ndarray) -> np.ndarray:
    """``a`` as its first element (shape ``(1, ...)``) where it holds one number over the
    rows (a broadcast, all strides 0) and ``by`` does not: element-wise operations with it
    give ``by``'s shape and the numbers of the full array, computed once."""
    if a.ndim and a.size and not any(a.strides) and any(by.strides):
        return a[(slice(0, 1),) * a.ndim]
    return a


def _sqrt_abs(w: np.ndarray) -> np.ndarray:
    """``sqrt(|w|)`` (one new array)."""
    r = np.abs(w)
    return np.sqrt(r, out=r) if w.ndim else np.sqrt(r)


#: The last array call of :func:`_coshsqrt_num`: copies of ``(w, s, value)``.
_LAST_COSHSQRT: tuple | None = None


def _same_bits(a: np.ndarray, b: np.ndarray) -> bool:
    """Whether two float arrays have the same shape and the same bits in every element."""
    return (a.shape == b.shape and a.dtype == b.dtype == np.float64
            and bool(np.array_equal(a.view(np.int64), b.view(np.int64))))


def _coshsqrt_num(w, s=0.0):
    """``e^s cosh(sqrt(w))`` (``e^s cos(sqrt(-w))`` for ``w < 0``).

    Only the branches some element needs are computed (the same operations per element
    as computing both and selecting).  On arrays the value of the last call is reused
    when ``w`` and ``s`` have the same bits (the evaluators take ``coshsqrt`` of the
    pole pair once for ``Dp`` and once inside the first divided difference: the same
    numbers), as a new array: each caller gets its own."""
    global _LAST_COSHSQRT
    w, s = np.broadcast_arrays(_f(w), _f(s))
    last = _LAST_COSHSQRT
    if w.ndim and w.size >= _MEMO_MIN and last is not None and _same_bits(w, last[0]) and _same_bits(s, last[1]):
        return last[2].copy()
    value = _coshsqrt_value(w, s)
    if w.ndim and w.size >= _MEMO_MIN and type(value) is np.ndarray and value.shape == w.shape:
        _LAST_COSHSQRT = (w.copy(), s.copy(), value.copy())
    return value


#: Arrays of fewer elements are not memoized (comparing costs about what it saves).
_MEMO_MIN = 1024


def _coshsqrt_value(w, s):
    s = _held(s, w)
    r = _sqrt_abs(w)
    pos = w >= 0
    with np.errstate(all="ignore"):
        plain = _branch(pos, np.cosh, np.cos, r)
        if w.ndim:
            plain *= np.exp(s)               # e^s times the branch, into its own array
        else:
            plain = np.exp(s) * plain
        fine = (np.abs(s) < 700.0) & (~pos | (r < 700.0))
        if fine.all():
            return np.asarray(plain)
        scaled = np.exp(s + r - _LN2) + np.exp(s - r - _LN2)
    return np.where(fine, plain, np.where(pos, scaled, plain))


def _sinhcsqrt_num(w, s=0.0):
    """``e^s sinh(sqrt(w))/sqrt(w)`` (``e^s`` at ``w = 0``, ``sin`` for ``w < 0``)."""
    w, s = np.broadcast_arrays(_f(w), _f(s))
    s = _held(s, w)
    r = _sqrt_abs(w)
    zero = r == 0
    some_zero = not w.ndim or zero.any()
    safe = np.where(zero, 1.0, r) if some_zero else r
    pos = w >= 0
    with np.errstate(all="ignore"):
        # sinh(r)/r and sin(r)/r have no cancellation; only r == 0 needs its limit.
        if w.ndim:                           # the same operations into their own arrays
            val = _branch(pos, np.sinh, np.sin, safe)
            val /= safe
            plain = np.where(zero, 1.0, val) if some_zero else val
            plain *= np.exp(s)
        else:
            val = _branch(pos, np.sinh, np.sin, safe) / safe
            plain = np.exp(s) * np.where(zero, 1.0, val)
        fine = (np.abs(s) < 700.0) & ((w < 0) | (r < 700.0))
        if fine.all():
            return np.asarray(plain)
        scaled = (np.exp(s + r - _LN2) - np.exp(s - r - _LN2)) / safe
    return np.where(fine | (w < 0) | (r < 1.0), plain, scaled)


def _branch(pos: np.ndarray, f, g, r: np.ndarray) -> np.ndarray:
    """``where(pos, f(r), g(r))``, computing ``f`` and ``g`` only where they are selected."""
    if pos.all():
        return f(r)
    if not pos.any():
        return g(r)
    out = np.empty(r.shape)
    out[pos] = f(r[pos])
    out[~pos] = g(r[~pos])
    return out


#: The direct formulas of ``expdd3``/``expdd4`` (:func:`_direct3`) are kept where their
#: rounding-error estimate is at most this many units of roundoff; the other elements
#: take the recursion of :func:`divided_difference`.
DIRECT_TOL = 32.0


def _direct3(x, w, s, Cs, Ss):
    """``e^s exp[x, sqrt(w), -sqrt(w)]`` as ``(e^{x+s} - Cs - x Ss) / (x^2 - w)`` (``Cs``,
    ``Ss`` the scaled ``coshsqrt``, ``sinhcsqrt`` at ``w``, ``s``: the linear interpolant of
    ``exp`` at the pair, evaluated at ``x``), and the estimate of its relative rounding
    error in units of roundoff (infinite or NaN where the formula cancels completely)."""
    if x.ndim and all(type(a) is np.ndarray and a.dtype == np.float64 for a in (x, w, s, Cs, Ss)):
        return _direct3_arrays(x, w, s, Cs, Ss)
    E = np.exp(x + s)
    xS = x * Ss
    num = (E - Cs) - xS
    xx = x * x
    den = xx - w
    est = (2.0 * np.abs(E) + 3.0 * np.abs(Cs) + 4.0 * np.abs(xS)) / np.abs(num) + (xx + np.abs(w)) / np.abs(den)
    return num / den, est


def _direct3_arrays(x, w, s, Cs, Ss):
    """:func:`_direct3` on float arrays, the same operations in the same order writing into
    its own temporaries (the same numbers bit for bit, fewer new arrays); ``x`` and ``s``
    held over the rows are computed with once."""
    x, s = _held(x, w), _held(s, w)
    E = np.add(x, s)
    np.exp(E, out=E)
    xS = x * Ss
    num = E - Cs
    num -= xS
    xx = x * x
    den = xx - w
    est = np.abs(Cs)
    est *= 3.0
    est += 2.0 * np.abs(E)       # 2|E| + 3|Cs|: the sum is the same either way round
    t = np.abs(xS)
    t *= 4.0
    est += t
    est /= np.abs(num, out=t)
    np.abs(w, out=t)
    t += xx
    est += np.divide(t, np.abs(den), out=t)
    num /= den
    return num, est


def _with_fallback(value, est, nodes, s) -> np.ndarray:
    """``value`` where ``est <= DIRECT_TOL``, the recursion's ``e^s exp[nodes]`` elsewhere."""
    out = np.array(value, dtype=float)
    bad = ~(est <= DIRECT_TOL)
    if bad.any():
        out[bad] = divided_difference([x[bad] for x in nodes], s[bad]).real
    return out


def _expdd3_num(x, w, s=0.0):
    """``e^s exp[x, sqrt(w), -sqrt(w)]`` (real).

    The direct formula (:func:`_direct3`) where its error estimate is within
    :data:`DIRECT_TOL` roundoffs, the recursion (:func:`divided_difference`) elsewhere:
    element by element, so arrays give the scalar calls' results."""
    x, w, s = np.broadcast_arrays(_f(x), _f(w), _f(s))
    with np.errstate(all="ignore"):
        value, est = _direct3(x, w, s, _coshsqrt_num(w, s), _sinhcsqrt_num(w, s))
    y = _LazyRoot(w)
    return _with_fallback(value, est, [x, y, y.neg()], s)


def _expdd4_num(xa, xb, w, s=0.0):
    """``e^s exp[xa, xb, sqrt(w), -sqrt(w)]`` (real).

    ``(F(xa) - F(xb)) / (xa - xb)`` with ``F`` the three-node direct formula, where the
    error estimate is within :data:`DIRECT_TOL` roundoffs; the recursion elsewhere."""
    xa, xb, w, s = np.broadcast_arrays(_f(xa), _f(xb), _f(w), _f(s))
    with np.errstate(all="ignore"):
        Cs, Ss = _coshsqrt_num(w, s), _sinhcsqrt_num(w, s)
        Fa, ea = _direct3(xa, w, s, Cs, Ss)
        Fb, eb = _direct3(xb, w, s, Cs, Ss)
        diff = Fa - Fb
        value = diff / (xa - xb)
        est = (ea * np.abs(Fa) + eb * np.abs(Fb)) / np.abs(diff) + 2.0
    y = _LazyRoot(w)
    return _with_fallback(value, est, [xa, xb, y, y.neg()], s)


class _LazyRoot:
    """``sqrt(w)`` (:func:`_root`) indexed on demand: the fallback needs it only on its rows."""

    def __init__(self, w, sign: float = 1.0):
        self.w, self.sign = w, sign

    def neg(self) -> _LazyRoot:
        return _LazyRoot(self.w, -self.sign)

    def __getitem__(self, index):
        y = _root(self.w[index])
        return y if self.sign > 0 else -y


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
        use_one = (D >= 0) | (P >= 0)
        if use_one.all():           # the trigonometric form only where a row takes it
            t = one
        else:
            Pn = np.where(P < 0, P, -1.0)
            arg = np.clip(3.0 * Q / (2.0 * Pn) * np.sqrt(-3.0 / Pn), -1.0, 1.0)
            three = 2.0 * np.sqrt(-Pn / 3.0) * np.cos(np.arccos(arg) / 3.0)
            t = np.where(use_one, one, three)
    # Where P^3/27 and Q^2/4 cancel (a root far from the other two, D of the wrong sign)
    # Cardano's root can be wrong: start Newton also from the far and the near root's
    # asymptotes and keep the start whose polished residual is smallest.
    with np.errstate(all="ignore"):
        safe2 = np.where(a2 == 0, 1.0, a2)
        safe1 = np.where(a1 == 0, 1.0, a1)
        starts = [t - a2 / 3.0, -a2 + a1 / safe2, -a0 / safe1]
    best_r, best_f = None, None
    for r in starts:
        if best_r is None:
            best_r, best_f = _polished(r, a2, a1, a0)
            continue
        # A start can only replace a root whose residual is not 0 already: the others skip it.
        open_ = np.flatnonzero(~(best_f.reshape(-1) == 0))
        if open_.size == 0:
            break
        if open_.size == best_f.size:
            r, f = _polished(r, a2, a1, a0)
            better = f < best_f
            best_r, best_f = np.where(better, r, best_r), np.where(better, f, best_f)
            continue
        sub = [np.reshape(x, -1)[open_] for x in (r, a2, a1, a0)]
        r, f = _polished(*sub)
        better = f < best_f.reshape(-1)[open_]
        best_r, best_f = best_r.copy(), best_f.copy()
        best_r.reshape(-1)[open_[better]] = r[better]
        best_f.reshape(-1)[open_[better]] = f[better]
    return best_r


def _polished(r, a2, a1, a0):
    """Newton from ``r`` (non-finite starts from 0), and the residual relative to the size of
    the cubic's terms at the root."""
    r, fr = _newton(np.where(np.isfinite(r), r, 0.0), a2, a1, a0, residual=True)
    ar = np.abs(r)
    with np.errstate(all="ignore"):
        # |fr| is |((r + a2) r + a1) r + a0| at the polished root, from Newton's own Horner form.
        f = np.abs(fr) / (((ar + np.abs(a2)) * ar + np.abs(a1)) * ar + np.abs(a0) + 1e-300)
    return r, f


def _horner3(x: np.ndarray, c2, c1, c0) -> np.ndarray:
    """``((x + c2) x + c1) x + c0`` for a 1-D array ``x``, in one new array."""
    f = x + c2
    f *= x
    f += c1
    f *= x
    f += c0
    return f


def _newton(r, a2, a1, a0, steps: int = 6, residual: bool = False):
    """Guarded Newton polish of a root of the cubic: the ZOH forms need a small residual.

    An element whose step is refused is left where it is: its next step would be the same
    and be refused again, so the following steps run on the elements still moving only.
    The cubic at a taken step's point is the next step's value there (the same Horner
    form of the same numbers), so it is evaluated once per point.  With ``residual``,
    also returns the cubic ``((r + a2) r + a1) r + a0`` at the returned ``r``."""
    r = np.array(r, dtype=float)
    flat = r.reshape(-1)
    cs = [np.broadcast_to(c, r.shape).reshape(-1) for c in (a2, a1, a0)]
    with np.errstate(all="ignore"):
        res = _horner3(flat, *cs)                # the cubic at every element's point
    idx = None                                   # every element
    f = res
    for _ in range(steps):
        x = flat if idx is None else flat[idx]
        c2, c1, c0 = cs if idx is None else (c[idx] for c in cs)
        # The Horner forms ((x + c2) x + c1) x + c0 and (3x + 2 c2) x + c1, accumulated in
        # place (the same operations in the same order: the same numbers).
        with np.errstate(all="ignore"):
            df = 3.0 * x
            df += 2.0 * c2
            df *= x
            df += c1
            nonzero = df != 0
            if nonzero.all():
                step = np.divide(f, df, out=df)
            else:
                step = np.where(nonzero, f / np.where(nonzero, df, 1.0), 0.0)
            cand = x - step
            fc = _horner3(cand, c2, c1, c0)
        take = np.isfinite(cand) & (np.abs(fc) < np.abs(f))
        moved = np.flatnonzero(take) if idx is None else idx[take]
        if moved.size == 0:
            break
        flat[moved] = cand[take]
        f = fc[take]
        res[moved] = f
        idx = moved
    return (r, res.reshape(r.shape)) if residual else r


def _series_scalar(nodes: list[complex]) -> complex:
    """:func:`_series` for Python numbers."""
    n = len(nodes)
    c = sum(nodes) / n
    shifted = [x - c for x in nodes]
    H = [1.0 + 0j]
    for _ in range(1, _SERIES_TERMS):
        H.append(H[-1] * shifted[0])
    for xj in shifted[1:]:
        for k in range(1, _SERIES_TERMS):
            H[k] = H[k] + xj * H[k - 1]
    total = H[_SERIES_TERMS - 1] * _INV_FACT[_SERIES_TERMS - 1 + n - 1]
    for k in range(_SERIES_TERMS - 2, -1, -1):
        total = total + H[k] * _INV_FACT[k + n - 1]
    return cmath.exp(c) * total


def _dd_scalar(nodes: list[complex]) -> complex:
    """:func:`_dd` for Python numbers: the same recursion without numpy's per-call cost."""
    n = len(nodes)
    if n == 1:
        return cmath.exp(nodes[0])
    c = sum(nodes) / n
    if max(abs(x - c) for x in nodes) <= CLUSTER_RADIUS:
        return _series_scalar(nodes)
    far, pick = -1.0, (0, 1)
    for i, j in _pairs(n)[0]:                           # the first farthest pair, as argmax
        d = abs(nodes[i] - nodes[j])
        if d > far:
            far, pick = d, (i, j)
    i, j = pick
    xs = [nodes[i], *[nodes[k] for k in range(n) if k not in pick], nodes[j]]
    return (_dd_scalar(xs[1:]) - _dd_scalar(xs[:-1])) / (xs[-1] - xs[0])


def _expdd_num(*nodes):
    """``exp[nodes]`` at any number of real or complex nodes (complex).

    Numbers (0-d) take a pure-Python path of the same recursion, a lone call of order 6
    being dozens of small evaluations; arrays, non-finite nodes and a result that would
    overflow take :func:`divided_difference`.
    """
    if all(np.ndim(x) == 0 for x in nodes):
        xs = [complex(x) for x in nodes]
        if all(cmath.isfinite(x) for x in xs):
            top = max(x.real for x in xs)
            lift = max(top - _EXP_SAFE, 0.0)
            try:
                half = math.exp(lift / 2.0)
                return np.complex128(_dd_scalar([x - lift for x in xs]) * half * half)
            except (OverflowError, ZeroDivisionError):
                pass
    return divided_difference(list(nodes))


def _scaled_residual(r, coeffs):
    """``|D(r)|`` relative to the size of the terms of ``D(r)``, and ``D(r)``, ``D'(r)``."""
    f, df, size = np.ones_like(r), np.zeros_like(r), np.ones(np.shape(r))
    ar = np.abs(r)
    for a in coeffs:                                    # Horner, value and derivative
        df = df * r + f
        f = f * r + a
        size = size * ar + np.abs(a)
    return np.abs(f) / (size + 1e-300), f, df


def polyroots(coeffs) -> np.ndarray:
    """The roots of ``s^n + coeffs[0] s^{n-1} + ... + coeffs[-1]`` (arrays broadcast
    together), stacked on a last axis, ascending in modulus (then in imaginary part).

    The eigenvalues of the balanced companion matrix (LAPACK, batched) of the
    polynomial with its variable scaled by a power of 2 so that the product of the
    roots is about 1, each polished
    by a guarded Newton iteration on the polynomial itself: a step is kept only where it
    lowers the residual relative to the size of the polynomial's terms, that residual is
    above 64 rounding errors and the step is below 1e-3 of the root's distance to the
    others, so a root far from the others gets its
    relative digits back and a cluster of roots is left as the eigenvalues give it
    (roots of a nearby polynomial, whose symmetric functions are accurate).  Roots of a real polynomial
    come in exact conjugate pairs.

    Examples
    --------
    >>> np.round(polyroots([3.0, 2.0]), 12)               # (s + 1)(s + 2)
    array([-1.+0.j, -2.+0.j])
    >>> polyroots([np.array([3.0, 0.0]), np.array([2.0, 1.0])]).shape
    (2, 2)
    """
    arrays = np.broadcast_arrays(*(np.asarray(a, dtype=float) for a in coeffs))
    n = len(arrays)
    shape = arrays[0].shape
    # s = sigma u, sigma a power of 2 near |a_0|^(1/n) (the roots' geometric mean), or
    # near the largest |a_k|^(1/(n-k)) where a_0 = 0: the eigenvalues are then of a
    # polynomial whose coefficients are of one size, and a cluster of roots keeps the
    # symmetric functions of its roots to rounding.
    with np.errstate(all="ignore"):
        size = np.where(arrays[-1] != 0, np.abs(arrays[-1]) ** (1.0 / n),
                        np.maximum.reduce([np.abs(a) ** (1.0 / (n - k)) for k, a in enumerate(arrays)]))
        sigma = np.exp2(np.round(np.log2(np.where((size > 0) & np.isfinite(size), size, 1.0))))
    A = np.zeros(shape + (n, n))
    for j, a in enumerate(arrays):
        A[..., 0, j] = -a / sigma ** (j + 1)
    for i in range(1, n):
        A[..., i, i - 1] = 1.0
    with np.errstate(all="ignore"):
        finite = np.all(np.isfinite(A), axis=(-2, -1))
        roots = np.linalg.eigvals(np.where(finite[..., None, None], A, 0.0)).astype(complex)
        roots = roots * sigma[..., None]
        roots = np.where(finite[..., None], roots, np.nan)
        cs = [a[..., None] for a in arrays]
        # The distance of each root to the nearest other one.
        gap = np.abs(roots[..., :, None] - roots[..., None, :])
        gap = np.min(np.where(np.eye(n, dtype=bool), np.inf, gap), axis=-1)
        for _ in range(4):
            res, f, df = _scaled_residual(roots, cs)
            step = f / np.where(df != 0, df, 1.0)
            cand = roots - step
            res_c = _scaled_residual(cand, cs)[0]
            # Only a simple root, whose step is small beside its distance to the others:
            # moving a root of a cluster alone would lose the cluster's symmetric functions.
            # And only above the rounding level of the residual, where a step is noise.
            keep = ((df != 0) & np.isfinite(cand) & (res_c < res) & (np.abs(step) < 1e-3 * gap)
                    & (res > _POLISH_ABOVE))
            # Keep a real root real and a conjugate pair conjugate.
            cand = np.where(roots.imag == 0, cand.real + 0j, cand)
            roots = np.where(keep, cand, roots)
    order = np.lexsort((roots.imag, np.abs(roots)), axis=-1)
    return np.take_along_axis(roots, order, axis=-1)


_ROOTS_MEMO: list = [None, None]


def _polyroot_num(k, *coeffs):
    """Root ``k`` (from 0, ascending modulus) of the monic polynomial with ``coeffs``."""
    arrays = [np.asarray(a, dtype=float) for a in coeffs]
    key = tuple((a.shape, a.tobytes()) for a in arrays)
    if _ROOTS_MEMO[0] != key:                           # the evaluator asks for k = 0, 1, ...
        _ROOTS_MEMO[:] = [key, polyroots(arrays)]
    return _ROOTS_MEMO[1][..., int(k)]


#: Numeric implementations, by function name, for evaluating printed closed forms.
NUMERIC = {
    "coshsqrt": _coshsqrt_num,
    "sinhcsqrt": _sinhcsqrt_num,
    "expdd3": _expdd3_num,
    "expdd4": _expdd4_num,
    "cubicroot": _cubicroot_num,
    "expdd": _expdd_num,
    "polyroot": _polyroot_num,
}
