"""Polynomial Diophantine equations ``a X + b Y = c`` through the Sylvester matrix.

Polynomials are coefficient lists in ascending powers of ``q``.  For chosen degrees
``deg X = nx``, ``deg Y = ny`` the equation is the linear system ``M z = c`` in the
unknown coefficients ``z = (x_0..x_nx, y_0..y_ny)``, with one row per power of ``q``.
The minimal-degree solution (``nx = deg b - 1``, ``ny = deg a - 1``) makes ``M`` the
square Sylvester matrix, nonsingular exactly when ``a`` and ``b`` are coprime.

SymPy is imported by the functions that build symbolic matrices only, so the numeric
path of a design (:func:`degree`, :func:`minimal_degrees`, :func:`sylvester_array`)
runs without it.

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

from symdesign.errors import DegreeError

if TYPE_CHECKING:
    import sympy as sp

__all__ = ["degree", "minimal_degrees", "sylvester", "sylvester_array", "solve", "generic_rank"]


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


def solve(a: Sequence, b: Sequence, c: Sequence, *, degrees: tuple[int, int] | None = None
          ) -> tuple[list[sp.Expr], list[sp.Expr]]:
    """Solve ``a X + b Y = c`` for ``X``, ``Y`` of the given (default minimal) degrees.

    A square system is solved exactly (in closed form when the coefficients are
    symbols).  With more unknowns than independent equations the minimum-norm
    solution ``z = M^T (M M^T)^{-1} c`` is returned.

    Raises
    ------
    DegreeError
        When the degrees admit no solution for generic coefficients (fewer unknowns
        than equations, or a Sylvester matrix of deficient rank).
    """
    import sympy as sp
    nx, ny = degrees if degrees is not None else minimal_degrees(a, b)
    if nx < 0 or ny < 0:
        raise DegreeError(f"degrees ({nx}, {ny}) must be non-negative")
    M = sylvester(a, b, nx, ny)
    rows, cols = M.shape
    rhs = sp.zeros(rows, 1)
    for i, ci in enumerate(c):
        if i >= rows:
            if ci != 0:
                raise DegreeError(f"right-hand side of degree {i} exceeds the equation's degree {rows - 1}")
            continue
        rhs[i] = ci
    mx, my = minimal_degrees(a, b)
    rank = generic_rank(M)
    if rank < rows:
        raise DegreeError(
            f"degrees (deg X, deg Y) = ({nx}, {ny}) give {rows} equations of rank {rank} in {cols} "
            f"unknowns, which have no solution for these polynomials; use the minimal degrees "
            f"({mx}, {my}) or raise both")
    if rows == cols:
        det = M.det(method="berkowitz")
        z = (M.adjugate() * rhs) / det
    else:
        MMt = M * M.T
        z = M.T * (MMt.adjugate() * rhs) / MMt.det(method="berkowitz")
    z = [sp.factor(sp.cancel(zi)) for zi in z]
    return z[: nx + 1], z[nx + 1:]
