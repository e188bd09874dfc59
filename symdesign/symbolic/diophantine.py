"""Polynomial Diophantine equations ``a X + b Y = c`` through the Sylvester matrix.

Polynomials are coefficient lists in ascending powers of ``q``.  For chosen degrees
``deg X = nx``, ``deg Y = ny`` the equation is the linear system ``M z = c`` in the
unknown coefficients ``z = (x_0..x_nx, y_0..y_ny)``, with one row per power of ``q``.
The minimal-degree solution (``nx = deg b - 1``, ``ny = deg a - 1``) makes ``M`` the
square Sylvester matrix, nonsingular exactly when ``a`` and ``b`` are coprime.

:func:`solve` takes one of three paths by its coefficients: symbols give the closed
form (the derivation's deadbeat polynomials), exact numbers an exact rational solution,
floats a least-squares solve of the equilibrated Sylvester matrix with iterative
refinement, whose residual and condition number are checked: when the solution cannot
be trusted to ``rtol`` it raises :class:`~symdesign.errors.NotCoprimeError` naming the
condition number, never a silently wrong answer.  Two polynomials with a common root
raise :class:`~symdesign.errors.NotCoprimeError` naming the root on every path.

SymPy is imported by the symbolic and exact paths only, so the numeric path of a
design (:func:`degree`, :func:`minimal_degrees`, :func:`sylvester_array`) and the
floating-point solve run without it.

Examples
--------
>>> import sympy as sp
>>> X, Y = solve([0, 2, 1], [1, -1], [1])       # (2q + q^2) X + (1 - q) Y = 1
>>> X, Y
([1/3], [1, 1/3])
>>> sp.expand((2*sp.Symbol('q') + sp.Symbol('q')**2) * X[0]
...           + (1 - sp.Symbol('q')) * (Y[0] + Y[1]*sp.Symbol('q')))
1
"""

from __future__ import annotations

import random
from collections.abc import Sequence
from typing import TYPE_CHECKING

from symdesign.errors import DegreeError, NotCoprimeError

if TYPE_CHECKING:
    import sympy as sp

__all__ = ["degree", "minimal_degrees", "sylvester", "sylvester_array", "solve", "generic_rank", "RTOL",
           "ROOT_TOL"]


def degree(p: Sequence) -> int:
    """Degree of an ascending coefficient list (index of its last non-zero entry)."""
    for k in range(len(p) - 1, -1, -1):
        if not (p[k] == 0):
            return k
    return -1


def minimal_degrees(a: Sequence, b: Sequence) -> tuple[int, int]:
    """``(deg X, deg Y) = (deg b - 1, deg a - 1)``, the unique minimal solution's degrees."""
    return max(degree(b) - 1, 0), max(degree(a) - 1, 0)


def sylvester(a: Sequence, b: Sequence, nx: int, ny: int) -> sp.Matrix:
    """The matrix of ``(X, Y) -> a X + b Y`` for ``deg X = nx``, ``deg Y = ny``.

    Rows are powers ``q^0 .. q^N``, ``N = max(deg a + nx, deg b + ny)``; columns are
    ``x_0..x_nx`` then ``y_0..y_ny``.  Entries are whatever ``a`` and ``b`` hold
    (SymPy expressions or numbers).
    """
    import sympy as sp
    da, db = degree(a), degree(b)
    rows = max(da + nx, db + ny) + 1
    M = sp.zeros(rows, nx + ny + 2)
    for j in range(nx + 1):
        for i, ai in enumerate(a[: da + 1]):
            M[i + j, j] = ai
    for j in range(ny + 1):
        for i, bi in enumerate(b[: db + 1]):
            M[i + j, nx + 1 + j] = bi
    return M


def sylvester_array(a: Sequence[float], b: Sequence[float], nx: int, ny: int):
    """:func:`sylvester` for numbers, as a numpy array (no SymPy on the numeric path)."""
    import numpy as np
    da, db = degree(a), degree(b)
    M = np.zeros((max(da + nx, db + ny) + 1, nx + ny + 2))
    for j in range(nx + 1):
        M[j:j + da + 1, j] = a[: da + 1]
    for j in range(ny + 1):
        M[j:j + db + 1, nx + 1 + j] = b[: db + 1]
    return M


def generic_rank(M: sp.Matrix, seed: int = 0) -> int:
    """Rank of ``M`` for generic values of its symbols (exact, at random rationals)."""
    import sympy as sp
    rng = random.Random(seed)
    syms = sorted(M.free_symbols, key=lambda x: x.name)
    values = {x: sp.Rational(rng.randint(1, 997), rng.randint(1, 997)) + rng.randint(-5, 5)
              for x in syms}
    return M.xreplace(values).rank()


def _kind(values: Sequence) -> str:
    """``"float"``, ``"exact"`` or ``"symbolic"``: which path :func:`solve` takes."""
    import numbers
    if any(isinstance(v, bool) for v in values):
        raise DegreeError("coefficients must be numbers or SymPy expressions, not bool")
    if all(isinstance(v, numbers.Rational) for v in values):
        return "exact"                 # int, numpy ints, fractions.Fraction, SymPy Rational
    if all(isinstance(v, numbers.Real) for v in values):
        return "float"                 # Python, numpy and SymPy floats
    import sympy as sp
    exprs = [sp.sympify(v) for v in values]
    if any(e.free_symbols for e in exprs):
        return "symbolic"
    if any(e.is_Float or not e.is_Rational for e in exprs):
        return "float"                 # a SymPy Float, or a number such as sqrt(2)
    return "exact"


def _format_root(z: complex) -> str:
    z = complex(z)
    return f"{z.real:.6g}" + (f"{z.imag:+.6g}j" if abs(z.imag) > 1e-12 * max(1.0, abs(z)) else "")


def _closest_root_pair(a: Sequence[float], b: Sequence[float]) -> tuple[float, complex | None]:
    """The smallest ``|x - y| / max(1, |x|)`` over roots ``x`` of ``a``, ``y`` of ``b``, and
    the midpoint of that pair (``(inf, None)`` when one has no root)."""
    import numpy as np
    ra = np.roots(np.asarray(a, dtype=float)[: degree(a) + 1][::-1])
    rb = np.roots(np.asarray(b, dtype=float)[: degree(b) + 1][::-1])
    if ra.size == 0 or rb.size == 0:
        return np.inf, None
    dist = np.abs(ra[:, None] - rb[None, :]) / np.maximum(1.0, np.abs(ra))[:, None]
    i, j = np.unravel_index(int(np.argmin(dist)), dist.shape)
    return float(dist[i, j]), complex((ra[i] + rb[j]) / 2)


def _nearest(dist: float, root: complex | None) -> str:
    if root is None:
        return ""
    return f"; the closest roots of a and b are {dist:.3g} apart, at q={_format_root(root)}"


def _common_root_error(root: complex, how: str) -> NotCoprimeError:
    return NotCoprimeError(
        f"a and b share the root q={_format_root(root)}{how}, so a X + b Y = c has no solution "
        "(unless c has that root too: divide it out of a, b and c first); for a design, change "
        "the sample time, the reference or the gains")


def _rhs(c: Sequence, rows: int, zero) -> list:
    out = [zero] * rows
    for i, ci in enumerate(c):
        if i >= rows:
            if ci != 0:
                raise DegreeError(f"right-hand side of degree {degree(c)} exceeds the equation's degree "
                                  f"{rows - 1}; raise deg X or deg Y so that max(deg a + deg X, "
                                  f"deg b + deg Y) >= {degree(c)}")
            continue
        out[i] = ci
    return out


def _degree_error(nx: int, ny: int, rows: int, rank: int, cols: int, a: Sequence, b: Sequence
                  ) -> DegreeError:
    mx, my = minimal_degrees(a, b)
    advice = ("raise both degrees" if (nx, ny) == (mx, my) else
              f"use the minimal degrees ({mx}, {my}) or raise both")
    return DegreeError(
        f"degrees (deg X, deg Y) = ({nx}, {ny}) give {rows} equations of rank {rank} in {cols} "
        f"unknowns, which have no solution for these polynomials; {advice}")


#: The floating-point path's default trust limit on the solution's relative error bound.
RTOL = 1e-8
#: Roots of ``a`` and ``b`` closer than this (relative to ``max(1, |root|)``) are one common
#: root (the tolerance of :func:`symdesign.designs.evaluate.design`'s check).
ROOT_TOL = 1e-6


def _solve_float(a, b, c, nx: int, ny: int, rtol: float) -> tuple[list[float], list[float]]:
    """The floating-point path of :func:`solve` (module docstring)."""
    import numpy as np
    a = [float(v) for v in a]
    b = [float(v) for v in b]
    if not all(np.isfinite(a + b)) or not all(np.isfinite([float(v) for v in c])):
        raise DegreeError("a, b and c must have finite coefficients")
    M = sylvester_array(a, b, nx, ny)
    rows, cols = M.shape
    rhs = np.array(_rhs([float(v) for v in c], rows, 0.0))
    dist, root = _closest_root_pair(a, b)
    if root is not None and dist < ROOT_TOL:
        raise _common_root_error(root, f" (roots {dist:.1g} apart, within {ROOT_TOL:g})")
    # Equilibrate: rows always (the same solutions), columns only when the solution is
    # unique (a column scaling would change which solution has the minimum norm).
    r = 1.0 / np.max(np.abs(M), axis=1)
    s = 1.0 / np.max(np.abs(M), axis=0) if rows == cols else np.ones(cols)
    A = (M * r[:, None]) * s[None, :]
    y, _, rank, _ = np.linalg.lstsq(A, rhs * r, rcond=None)
    if rank < rows:
        if cols < rows:
            raise _degree_error(nx, ny, rows, rank, cols, a, b)
        raise NotCoprimeError(
            f"a and b are numerically not coprime (their Sylvester matrix is singular to working "
            f"precision, rank {rank} of {rows}{_nearest(dist, root)}), so a X + b Y = c has no "
            "reliable solution")
    # Two steps of iterative refinement, the residual in extended precision.
    z = y * s
    for _ in range(2):
        res = (rhs.astype(np.longdouble) - M.astype(np.longdouble) @ z.astype(np.longdouble)).astype(float)
        z = z + np.linalg.lstsq(A, res * r, rcond=None)[0] * s
    # The trust test, in the original unknowns: relative error <= cond(M) * backward error.
    sv = np.linalg.svd(M, compute_uv=False)
    cond = float(sv[0] / sv[-1]) if sv[-1] > 0 else np.inf
    res = (rhs.astype(np.longdouble) - M.astype(np.longdouble) @ z.astype(np.longdouble)).astype(float)
    scale = sv[0] * np.linalg.norm(z) + np.linalg.norm(rhs)
    backward = float(np.linalg.norm(res) / scale) if scale else 0.0
    bound = cond * max(backward, float(np.finfo(float).eps))
    if not np.all(np.isfinite(z)) or not bound <= rtol:
        raise NotCoprimeError(
            f"a X + b Y = c cannot be solved reliably in floating point: its Sylvester matrix "
            f"({rows}x{cols}) has condition number {cond:.3g}, so the solution's relative error "
            f"could reach {bound:.2g} > rtol = {rtol:g}{_nearest(dist, root)}; pass exact rationals "
            "(fractions.Fraction or SymPy Rational) for the exact solution, or a larger rtol")
    z = [float(v) for v in z]
    return z[: nx + 1], z[nx + 1:]


def _solve_exact(a, b, c, nx: int, ny: int):
    """The exact (rational) path of :func:`solve`: SymPy rationals in, rationals out."""
    import sympy as sp
    a = [sp.Rational(v) for v in a]
    b = [sp.Rational(v) for v in b]
    q = sp.Dummy("q")
    g = sp.gcd(sp.Poly(list(reversed(a[: degree(a) + 1])) or [0], q),
               sp.Poly(list(reversed(b[: degree(b) + 1])) or [0], q))
    if g.degree() > 0:
        roots = sorted(sp.Poly(g, q).nroots(), key=lambda r: (abs(complex(r)), complex(r).imag))
        raise _common_root_error(complex(roots[0]), f" (exactly: their greatest common divisor is "
                                 f"{sp.sstr(g.as_expr().subs(q, sp.Symbol('q')))})")
    M = sylvester(a, b, nx, ny)
    rows, cols = M.shape
    rhs = sp.Matrix(_rhs([sp.Rational(v) for v in c], rows, sp.S.Zero))
    rank = M.rank()
    if rank < rows:
        raise _degree_error(nx, ny, rows, rank, cols, a, b)
    z = M.LUsolve(rhs) if rows == cols else M.T * (M * M.T).LUsolve(rhs)
    return list(z[: nx + 1]), list(z[nx + 1:])


def solve(a: Sequence, b: Sequence, c: Sequence, *, degrees: tuple[int, int] | None = None,
          rtol: float = RTOL) -> tuple[list, list]:
    """Solve ``a X + b Y = c`` for ``X``, ``Y`` of the given (default minimal) degrees.

    A square system has one solution; with more unknowns than independent equations
    the minimum-norm solution ``z = M^T (M M^T)^{-1} c`` is returned.  The path depends
    on the coefficients:

    * symbols (SymPy expressions): the closed form, by the adjugate;
    * exact numbers (``int``, :class:`fractions.Fraction`, SymPy ``Rational``): exact
      rational elimination, SymPy rationals out;
    * floats (any coefficient a float): a least-squares solve of the equilibrated
      Sylvester matrix with iterative refinement, Python floats out.  The solution is
      returned only when its relative error bound (the equilibrated matrix's condition
      number times the larger of the relative residual and the unit roundoff) is at most
      ``rtol``.

    Parameters
    ----------
    a, b, c
        Coefficients in ascending powers of ``q``.
    degrees
        ``(deg X, deg Y)``; default :func:`minimal_degrees`.
    rtol
        The floating-point path's trust limit (default :data:`RTOL`).

    Returns
    -------
    X, Y : list
        Coefficients, ascending, of lengths ``deg X + 1`` and ``deg Y + 1``.

    Raises
    ------
    NotCoprimeError
        ``a`` and ``b`` share a root (named; with floats, roots within :data:`ROOT_TOL`),
        or, with floats, the system is too ill-conditioned for a solution within ``rtol``
        (the condition number and the error bound are named).
    DegreeError
        When the degrees admit no solution for coprime coefficients (fewer unknowns than
        equations, or a right-hand side of higher degree than the equation).

    Examples
    --------
    >>> solve([0.0, 2.0, 1.0], [1.0, -1.0], [1.0])                  # floats in, floats out
    ([0.3333333333333333], [1.0, 0.3333333333333333])
    >>> solve([0.513, -1.513, 1.0], [-0.519048, -0.128952, 0.648], [1.0])   # doctest: +ELLIPSIS
    Traceback (most recent call last):
    ...
    symdesign.errors.NotCoprimeError: a and b share the root q=1 ...
    """
    nx, ny = degrees if degrees is not None else minimal_degrees(a, b)
    if nx < 0 or ny < 0:
        raise DegreeError(f"degrees ({nx}, {ny}) must be non-negative")
    if degree(a) < 0 or degree(b) < 0:
        raise DegreeError("a and b must be non-zero polynomials (a coefficient list with a non-zero entry)")
    kind = _kind(list(a) + list(b) + list(c))
    if kind == "float":
        return _solve_float(a, b, c, nx, ny, rtol)
    if kind == "exact":
        return _solve_exact(a, b, c, nx, ny)
    import sympy as sp
    M = sylvester(a, b, nx, ny)
    rows, cols = M.shape
    rhs = sp.Matrix(_rhs(list(c), rows, sp.S.Zero))
    rank = generic_rank(M)
    if rank < rows:
        # A common factor for every value of the symbols (the square Sylvester matrix of
        # two generically coprime polynomials is generically nonsingular).
        q = sp.Dummy("q")
        g = sp.gcd(sum(ai * q**k for k, ai in enumerate(a)), sum(bi * q**k for k, bi in enumerate(b)))
        if sp.Poly(g, q).degree() > 0:
            raise NotCoprimeError(f"a and b share the factor {sp.sstr(g.subs(q, sp.Symbol('q')))} for "
                                  "every value of their symbols, so a X + b Y = c has no solution")
        raise _degree_error(nx, ny, rows, rank, cols, a, b)
    if rows == cols:
        det = M.det(method="berkowitz")
        z = (M.adjugate() * rhs) / det
    else:
        MMt = M * M.T
        z = M.T * (MMt.adjugate() * rhs) / MMt.det(method="berkowitz")
    z = [sp.factor(sp.cancel(zi)) for zi in z]
    return z[: nx + 1], z[nx + 1:]
