"""The coprimality checks of the two Diophantine equations, in closed form and vectorized.

A deadbeat design needs ``Np`` coprime with ``Dr`` (tracking, ``Np N1 + Dr Q1 = 1``) and
with ``Dp`` (feedback, ``Np N2 + Dp Dc = 1``).  The rule is that of a single design
(:func:`exact_check`): a pair is refused (:class:`~symdesign.errors.NotCoprimeError`) when
a root of one lies within :data:`ROOT_TOL` (relative to ``max(1, |root|)``) of a root of
the other, or when the condition number of its Sylvester matrix exceeds
:data:`COND_LIMIT`.  :func:`check_rows` applies that rule to many designs at once
without a singular value decomposition or an eigenvalue problem per design:

* the roots of ``Np``, ``Dp`` and ``Dr`` (degree at most 3 but for the ``q = 0`` of
  ``Np``) come from the quadratic and cubic formulas (in real arithmetic), so the
  distance between the closest roots is the single design's, in closed form; where the
  normalized resultant ``rho`` (below) is large enough it alone proves the roots apart
  (``rho <= 2^(deg a deg b - 1)`` times that distance), and no root is computed;
* the condition number is bounded from above in closed form: with the Sylvester matrix's
  determinant (the resultant, whose closed form the derivation holds:
  :meth:`Derivation.evaluate_resultants <symdesign.symbolic.cache.Derivation.evaluate_resultants>`)
  and its Frobenius norm, ``cond(S) <= 2 (||S||_F / sqrt(n))^n / |det S|`` (Guggenheimer,
  Edelman and Johnson, 1995), and the same bound for the column-normalized matrix
  (``2 / rho``, ``rho`` the normalized resultant ``|det S| / (||a||^deg b ||b||^deg a)``)
  times the ratio of the two polynomials' norms; the smaller of the two is the figure.

A design whose closed-form figures certify it (roots at least ``100 ROOT_TOL`` apart and
a bound at most ``COND_LIMIT / 2``) passes: the exact check could not refuse it.  The
few that are not certified (near the limits, or of a lower degree than the structure's)
run :func:`exact_check`, so every design gets exactly the single design's answer.  The
figure reported (``sylvester_condition``) is the closed-form bound, or the exact
condition number for the rows the exact check ran on: an upper bound on the Sylvester
matrix's 2-norm condition number either way (``docs/batch.md``).

Examples
--------
>>> import numpy as np
>>> Np, Dr = np.array([[0.0, 0.3663, 0.10186]]), np.array([[1.0, -1.0]])
>>> det = np.array([Np[0, 1] * Dr[0, 1] ** 2 - Np[0, 2] * Dr[0, 1]])      # Res(Np, Dr)
>>> fig = check_rows(Np, Dr, det, "Np N1 + Dr Q1 = 1", None, str)
>>> bool(exact_check(Np[0], Dr[0], "Np N1 + Dr Q1 = 1", None) <= fig[0] < 100)
True
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from symdesign.errors import NotCoprimeError
from symdesign.symbolic import diophantine

__all__ = ["COND_LIMIT", "ROOT_TOL", "exact_check", "check_rows", "condition_bound", "closest_roots",
           "roots_apart", "poly_roots", "companion_roots"]

#: Above this condition number a Sylvester matrix is treated as singular (not coprime).
COND_LIMIT = 1e13
#: Roots closer than this (relative to ``max(1, |root|)``) are one common root.
ROOT_TOL = 1e-6
#: Closed-form figures certify a pair when its roots are this many ROOT_TOL apart, and its
#: condition bound is within COND_LIMIT / _COND_MARGIN (the exact check decides the rest).
_ROOT_MARGIN = 100.0
_COND_MARGIN = 2.0


# ------------------------------------------------------------------ the exact, per-design rule

def _common_root(a, b) -> complex | None:
    ra, rb = np.roots(np.trim_zeros(list(a)[::-1], "f")), np.roots(np.trim_zeros(list(b)[::-1], "f"))
    best, pair = np.inf, None
    for x in ra:
        for y in rb:
            dist = abs(x - y) / max(1.0, abs(x))
            if dist < best:
                best, pair = dist, x
    return pair if best < ROOT_TOL else None


def exact_check(a, b, equation: str, degrees: tuple[int, int] | None) -> float:
    """Condition number of the numeric Sylvester matrix of ``equation`` (an SVD), after the
    roots of ``a`` and ``b`` (companion eigenvalues) are compared.

    Raises :class:`NotCoprimeError` when the two polynomials share a root (within
    :data:`ROOT_TOL`) or the condition number exceeds :data:`COND_LIMIT`.

    Examples
    --------
    >>> exact_check([0.0, 1.0, -1.0], [1.0, -1.0], "Np N1 + Dr Q1 = 1", None)   # doctest: +ELLIPSIS
    Traceback (most recent call last):
    ...
    symdesign.errors.NotCoprimeError: Np and Dr share the root q=1, so Np N1 + Dr Q1 = 1 has no solution; ...
    """
    a, b = [float(x) for x in a], [float(x) for x in b]
    nx, ny = degrees if degrees is not None else diophantine.minimal_degrees(a, b)
    M = diophantine.sylvester_array(a, b, nx, ny)
    cond = float(np.linalg.cond(M))
    root = _common_root(a, b)
    first, second = equation.split()[0], equation.split()[3]
    if root is not None:
        z = complex(root)
        text = f"{z.real:.6g}" + (f"{z.imag:+.6g}j" if abs(z.imag) > 1e-12 else "")
        raise NotCoprimeError(f"{first} and {second} share the root q={text}, so {equation} has "
                              "no solution; change the sample time, the reference or the gains")
    if not np.isfinite(cond) or cond > COND_LIMIT:
        raise NotCoprimeError(f"{first} and {second} are numerically not coprime (Sylvester "
                              f"condition number {cond:.3g} > {COND_LIMIT:g}), so {equation} "
                              "has no reliable solution; change the sample time or the gains")
    return cond


# ------------------------------------------------------------------ closed forms, vectorized

def companion_roots(desc: np.ndarray) -> np.ndarray:
    """Roots of the polynomials of the rows of ``desc`` (descending coefficients,
    leading one non-zero), as :func:`numpy.roots` finds them: eigenvalues of the
    companion matrix, with the zeros of trailing zero coefficients appended."""
    n, m = desc.shape
    trailing = 0
    while trailing < m - 1 and not np.any(desc[:, m - 1 - trailing]):
        trailing += 1
    core = desc[:, : m - trailing]
    deg = core.shape[1] - 1
    if deg == 0:
        roots = np.zeros((n, 0), dtype=complex)
    else:
        comp = np.zeros((n, deg, deg))
        comp[:, 0, :] = -core[:, 1:] / core[:, :1]
        idx = np.arange(deg - 1)
        comp[:, idx + 1, idx] = 1.0
        roots = np.linalg.eigvals(comp).astype(complex)
    return np.concatenate([roots, np.zeros((n, trailing), dtype=complex)], axis=1)


def _roots_ri(p: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Real and imaginary parts, each ``(n, deg)``, of the roots of the rows of ``p``
    (:func:`poly_roots`), in real arithmetic."""
    n, L = p.shape
    zeros = 0
    while zeros < L - 1 and not np.any(p[:, zeros]):
        zeros += 1
    core = p[:, zeros:]
    deg = core.shape[1] - 1
    z = np.zeros((n, zeros))
    if deg == 0:
        return z, z
    with np.errstate(all="ignore"):
        if deg == 1:
            re, im = (-core[:, 0] / core[:, 1])[:, None], np.zeros((n, 1))
        elif deg == 2:
            c0, c1, c2 = core[:, 0], core[:, 1], core[:, 2]
            disc = c1 * c1 - 4.0 * c2 * c0
            sq = np.sqrt(np.abs(disc))
            t = -0.5 * (c1 + np.copysign(sq, c1))              # no cancellation
            real = disc >= 0
            r1 = np.where(real, t / c2, -0.5 * c1 / c2)
            r2 = np.where(real, np.where(t != 0, c0 / t, 0.0), r1)
            i1 = np.where(real, 0.0, 0.5 * sq / np.abs(c2))
            re, im = np.stack([r1, r2], axis=1), np.stack([i1, -i1], axis=1)
        elif deg == 3:
            B, C, D = core[:, 2] / core[:, 3], core[:, 1] / core[:, 3], core[:, 0] / core[:, 3]
            P = C - B * B / 3.0
            Q = (2.0 * B * B - 9.0 * C) * B / 27.0 + D
            disc = 0.25 * Q * Q + P * P * P / 27.0
            shift = -B / 3.0
            real = disc <= 0
            # Only the forms some row needs are computed (each row's numbers are the same).
            re, im = (_three_real(P, Q, n) if real.all() else _one_real(P, Q, disc, n) if not real.any()
                      else _both_forms(P, Q, disc, n, real))
            re = re + shift[:, None]
        else:
            r = companion_roots(core[:, ::-1])
            re, im = r.real, r.imag
    return np.concatenate([z, re], axis=1), np.concatenate([z, im], axis=1)


def _one_real(P, Q, disc, n):
    """One real root and a complex pair (``disc > 0``): Cardano, without cancellation."""
    w = -0.5 * Q - np.copysign(np.sqrt(np.maximum(disc, 0.0)), Q)
    u = np.cbrt(w)
    v = np.where(u != 0, -P / (3.0 * u), 0.0)
    re = np.stack([u + v, -0.5 * (u + v), -0.5 * (u + v)], axis=1)
    h = 0.5 * np.sqrt(3.0) * (u - v)
    return re, np.stack([np.zeros(n), h, -h], axis=1)


def _three_real(P, Q, n):
    """Three real roots (``disc <= 0``): the trigonometric form."""
    m = 2.0 * np.sqrt(np.maximum(-P / 3.0, 0.0))
    arg = np.where(m != 0, 3.0 * Q / (P * np.where(m != 0, m, 1.0)), 0.0)
    theta = np.arccos(np.clip(arg, -1.0, 1.0)) / 3.0
    k = 2.0 * np.pi / 3.0 * np.arange(3)
    return m[:, None] * np.cos(theta[:, None] - k[None, :]), np.zeros((n, 3))


def _both_forms(P, Q, disc, n, real):
    one_re, one_im = _one_real(P, Q, disc, n)
    three_re, _ = _three_real(P, Q, n)
    return np.where(real[:, None], three_re, one_re), np.where(real[:, None], 0.0, one_im)


def poly_roots(p: np.ndarray) -> np.ndarray:
    """Roots of the ascending polynomials of the rows of ``p`` (leading coefficients
    non-zero), shape ``(n, deg)`` complex: trailing zeros of ``p(0)`` give roots ``0``, the
    rest the linear, quadratic (without cancellation) or cubic (Cardano's, or the
    trigonometric form for three real roots) formula, in real arithmetic (degree <= 3
    after the zeros at ``q = 0``); stacked companion eigenvalues beyond (no structure
    but the LuGre position loop's, of degree 4).

    Examples
    --------
    >>> r = poly_roots(np.array([[0.0, 2.0, -3.0, 1.0], [2.0, 0.0, 0.0, 2.0]]))   # q(q-1)(q-2), 1+q^3
    >>> sorted((np.round(r[0].real, 12) + 0.0).tolist())
    [0.0, 1.0, 2.0]
    >>> bool(np.allclose(np.sort_complex(r[1]), np.sort_complex(np.roots([1, 0, 0, 1]))))
    True
    """
    re, im = _roots_ri(p)
    return re + 1j * im


def roots_apart(a: np.ndarray, b: np.ndarray, far: float) -> np.ndarray:
    """Per row, whether every root ``x`` of ``a`` is at least ``far max(1, |x|)`` from every
    root of ``b`` (the closed-form roots of :func:`poly_roots`)."""
    # Roots as contiguous columns; a column of imaginary parts that is all zero (a real
    # root, or the roots q = 0) is None: its products are zeros and add nothing.
    cols = lambda m: [np.ascontiguousarray(c) for c in m.T]  # noqa: E731
    ar, ai = map(cols, _roots_ri(a))
    br, bi = map(cols, _roots_ri(b))
    ai = [y if y.any() else None for y in ai]
    bi = [y if y.any() else None for y in bi]
    ok = np.ones(a.shape[0], dtype=bool)
    with np.errstate(invalid="ignore"):
        for x, y in zip(ar, ai):
            # far^2 max(1, x^2 + y^2), the same products and sums accumulated in place.
            thr = x * x
            if y is not None:
                thr += y * y
            np.maximum(thr, 1.0, out=thr)
            thr *= far * far
            for u, v in zip(br, bi):
                d = x - u
                d *= d
                if y is not None or v is not None:
                    e = (0.0 if y is None else y) - (0.0 if v is None else v)
                    e *= e
                    d += e
                ok &= d >= thr
    return ok


def closest_roots(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Per row, the smallest ``|x - y| / max(1, |x|)`` over roots ``x`` of ``a``, ``y`` of
    ``b`` (closed-form roots: :func:`poly_roots`); ``inf`` where one has no root."""
    ra, rb = poly_roots(a), poly_roots(b)
    if ra.shape[1] == 0 or rb.shape[1] == 0:
        return np.full(a.shape[0], np.inf)
    dist = np.abs(ra[:, :, None] - rb[:, None, :]) / np.maximum(1.0, np.abs(ra))[:, :, None]
    return dist.reshape(a.shape[0], -1).min(axis=1)


def _bounds(a: np.ndarray, b: np.ndarray, det: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """:func:`condition_bound` and the normalized resultant ``rho``.

    Products of square roots where every factor is far from overflow and underflow
    (what the designs have), logarithms for the other rows."""
    da, db = a.shape[1] - 1, b.shape[1] - 1
    n = da + db
    na2, nb2 = _squares(a), _squares(b)
    with np.errstate(all="ignore"):
        fro2 = (db * na2 + da * nb2) / n
        ad = np.abs(det)
        lo, hi = np.minimum(na2, nb2), np.maximum(na2, nb2)
        den = _half_power(na2, db)
        den *= _half_power(nb2, da)
        rho = ad / den
        out = 2.0 * np.minimum(_half_power(fro2, n) / ad, np.sqrt(hi / lo) / rho)
        # The determinant's bounds stay floats (1e30 ** 12 overflows: a described plant's
        # deg Np = 6): beyond 10 the log path takes more rows, which is only slower.
        m = min(n, 10)
        plain = (lo >= _SAFE_LO) & (hi <= _SAFE_HI) & (ad >= _SAFE_LO ** m) & (ad <= _SAFE_HI ** m)
        if not plain.all():
            logdet = np.log(ad)
            log_fro = 0.5 * n * np.log(fro2)
            log_rho = logdet - 0.5 * (db * np.log(na2) + da * np.log(nb2))
            log_scaled = -log_rho + 0.5 * np.abs(np.log(na2 / nb2))
            out = np.where(plain, out, 2.0 * np.exp(np.minimum(log_fro - logdet, log_scaled)))
            rho = np.where(plain, rho, np.exp(log_rho))
    ok = np.isfinite(out) & (det != 0)
    return np.where(ok, out, np.inf), np.where(ok, rho, 0.0)


#: Squared norms within these limits take :func:`_bounds`' products (no power of one
#: of them, up to the eighth, over- or underflows).
_SAFE_LO, _SAFE_HI = 1e-30, 1e30


def _squares(a: np.ndarray) -> np.ndarray:
    """The squared norms of the rows of ``a``, column by column."""
    out = a[:, 0] * a[:, 0]
    for j in range(1, a.shape[1]):
        out += a[:, j] * a[:, j]                 # in place: the same sums
    return out


def _half_power(x: np.ndarray, k: int) -> np.ndarray:
    """``x^(k/2)`` for a small integer ``k >= 0``, by products (and a square root if ``k`` is odd)."""
    if k % 2:
        out = np.sqrt(x)
    elif k == 0:
        return np.ones_like(x)
    else:
        out, k = np.array(x, dtype=float), k - 2     # 1 * x is x exactly
    for _ in range(k // 2):
        out *= x                                 # in place: the same products
    return out


def condition_bound(a: np.ndarray, b: np.ndarray, det: np.ndarray) -> np.ndarray:
    """The closed-form upper bound on the 2-norm condition number of the minimal (square)
    Sylvester matrices of the rows of ``a``, ``b``, from their determinants ``det``.

    The smaller of two bounds of Guggenheimer, Edelman and Johnson's
    ``cond(S) <= 2 (||S||_F / sqrt(n))^n / |det S|``: on ``S`` itself, and on ``S`` with
    unit columns (``2 / rho``) times the ratio of the column norms ``||a||``, ``||b||``.
    Infinite where ``det`` is zero or not finite.

    Examples
    --------
    >>> a, b = np.array([[0.0, 1.0, 2.0]]), np.array([[1.0, -1.0]])
    >>> M = diophantine.sylvester_array(a[0], b[0], 0, 1)
    >>> bound = condition_bound(a, b, np.array([np.linalg.det(M)]))
    >>> bool(np.linalg.cond(M) <= bound[0] <= 2.5 * np.linalg.cond(M))
    True
    """
    return _bounds(a, b, det)[0]


def _stacked_sylvester(a: np.ndarray, b: np.ndarray, nx: int, ny: int) -> np.ndarray:
    n, la = a.shape
    lb = b.shape[1]
    M = np.zeros((n, max(la - 1 + nx, lb - 1 + ny) + 1, nx + ny + 2))
    for j in range(nx + 1):
        M[:, j:j + la, j] = a
    for j in range(ny + 1):
        M[:, j:j + lb, nx + 1 + j] = b
    return M


def _raised_bound(a: np.ndarray, b: np.ndarray, nx: int, ny: int) -> np.ndarray:
    """The same bound for raised degrees (more unknowns than equations): ``cond(S)`` is
    ``sqrt(cond(S S^T))``, bounded through ``det(S S^T)`` (an LU determinant per design)."""
    M = _stacked_sylvester(a, b, nx, ny)
    G = M @ np.swapaxes(M, 1, 2)
    m = G.shape[1]
    sign, logdet = np.linalg.slogdet(G)
    with np.errstate(all="ignore"):
        fro2 = np.einsum("ijk,ijk->i", G, G)
        out = np.sqrt(2.0 * np.exp(0.5 * m * np.log(fro2 / m) - logdet))
    return np.where((sign > 0) & np.isfinite(out), out, np.inf)


def check_rows(a: np.ndarray, b: np.ndarray, det: np.ndarray | None, equation: str,
               degrees: tuple[int, int] | None, describe: Callable[[int], str] | None) -> np.ndarray:
    """The coprimality check of every row of ``a``, ``b`` (ascending coefficients), with
    :func:`exact_check`'s answers; returns the conditioning figures (module docstring).

    ``det`` are the minimal Sylvester matrices' determinants (the resultants' closed
    forms; ``None``: computed here by LU).  Rows are checked in order: the first row
    the exact rule refuses raises its :class:`NotCoprimeError`, prefixed by
    ``describe(row)`` (unless ``describe`` is None).
    """
    n = a.shape[0]
    full = (a[:, -1] != 0) & (b[:, -1] != 0)
    fig = np.full(n, np.inf)
    rows = np.flatnonzero(full)
    if rows.size:
        sa, sb = (a, b) if rows.size == n else (a[rows], b[rows])
        if det is None:
            mx, my = sb.shape[1] - 2, sa.shape[1] - 2
            d = np.linalg.det(_stacked_sylvester(sa, sb, mx, my))
        else:
            d = np.broadcast_to(np.asarray(det, dtype=float), (n,))[rows]
        bound, rho = _bounds(sa, sb, d)
        minimal = (sb.shape[1] - 2, sa.shape[1] - 2)
        if degrees is not None and tuple(degrees) != minimal:
            bound = _raised_bound(sa, sb, *degrees)
        # Roots at least _ROOT_MARGIN ROOT_TOL apart: certified by rho alone where it is
        # large enough (rho <= 2^(deg a deg b - 1) times the closest roots' distance), by
        # the closed-form roots elsewhere.
        far = _ROOT_MARGIN * ROOT_TOL
        apart = rho >= 2.0 ** ((sa.shape[1] - 1) * (sb.shape[1] - 1) - 1) * far
        todo = np.flatnonzero(~apart)
        if todo.size == apart.size:
            apart = roots_apart(sa, sb, far)
        elif todo.size:
            apart[todo] = roots_apart(sa[todo], sb[todo], far)
        certified = apart & (bound <= COND_LIMIT / _COND_MARGIN)
        fig[rows] = bound
        full[rows[~certified]] = False           # to the exact rule
    for i in np.flatnonzero(~full):
        try:
            fig[i] = exact_check(a[i], b[i], equation, degrees)
        except NotCoprimeError as exc:
            if describe is None:
                raise
            raise NotCoprimeError(f"{describe(int(i))}: {exc}") from None
    return fig
