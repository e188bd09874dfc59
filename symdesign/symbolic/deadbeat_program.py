"""The deadbeat Diophantine equations at any degree, as a straight-line program.

:func:`symdesign.symbolic.deadbeat.deadbeat_polynomials` solves the two Sylvester
systems symbolically and expands the result: exact and compact up to ``deg Np = 3``,
but its cost grows so fast that ``deg Np = 4`` takes minutes and ``deg Np = 5`` does not
finish.  :func:`deadbeat_program` gives the same solution as a chain of named
intermediates (a :class:`~symdesign.symbolic.definitions.Definitions`) that is built
in about a second at ``deg Np = 6`` and evaluated once per parameter set.

The elimination (docs/method.md, section 6, "Beyond order 3"), for ``a X + b Y = 1``
with ``a(0) = 0`` (``Np``) and ``b(0) = 1`` (``Dp`` or ``Dr``):

1. the power series ``g = a/b`` and ``h = 1/b`` by their recurrences (``h_0 = 1``,
   ``h_i = -sum b_l h_{i-l}``): products and sums only, since ``b_0 = 1``.  This is
   the elimination of the Sylvester matrix's ``Y`` block, whose pivots are all
   ``b_0 = 1``;
2. ``Y = (1 - a X)/b`` is a polynomial of degree ``deg a - 1`` exactly when the series
   coefficients ``deg a .. deg a + deg b - 1`` of ``(1 - a X)/b`` vanish: the
   ``deg b x deg b`` system ``G x = (h_{deg a + r})_r`` with
   ``G[r][j] = g_{deg a + r - j}``;
3. ``adj G`` from the minors of ``G`` on its first rows and on its last rows (Laplace
   expansion, each minor named once), ``X = adj(G) h / det G``, ``Y`` from step 2;
4. :data:`REFINEMENT_STEPS` steps of iterative refinement on the Sylvester residual
   ``1 - a X - b Y``, through the same ``adj G`` (in exact arithmetic every
   correction is zero; in floats they recover what the expansion's cancellation
   loses).

``det G`` equals the minimal Sylvester determinant up to the sign
``(-1)^(deg a deg b)`` (the eliminated block has unit pivots), so the one division of
the program is by the resultant, which vanishes exactly when ``a`` and ``b`` share a
root: no pivot can vanish for a coprime pair.  Degrees above the minimal ones follow
:func:`symdesign.symbolic.diophantine.solve`: the minimum-norm solution
``z0 + N t`` over the null space ``N`` (the shifts of ``(b, -a)``), whose Gram matrix
``N^T N`` is positive definite for every real ``a, b`` with ``b != 0``; its
determinant is the only other divisor.

Examples
--------
>>> defs, N1, Q1, N2, Dc, res = deadbeat_program(2, 1)
>>> N1, res["tracking"]
([dbt_x3_0], dbt_R)
>>> sp.expand(defs.expand(res["tracking"]))
-Dr_1*Np_1 + Np_2
>>> defs.expand(N1[0]).xreplace({sp.Symbol("Np_1", real=True): 1, sp.Symbol("Np_2", real=True): 2,
...                              sp.Symbol("Dr_1", real=True): -1})
1/3
"""

from __future__ import annotations

from collections.abc import Sequence

import sympy as sp

from symdesign.errors import DegreeError
from symdesign.symbolic import diophantine
from symdesign.symbolic.deadbeat import coefficient_symbols
from symdesign.symbolic.definitions import Definitions

__all__ = ["deadbeat_program", "PREFIXES", "REFINEMENT_STEPS"]

#: The name prefix of each equation's intermediates: ``dbt_*`` (tracking,
#: ``Np N1 + Dr Q1 = 1``) and ``dbf_*`` (feedback, ``Np N2 + Dp Dc = 1``).
PREFIXES = {"tracking": "dbt", "feedback": "dbf"}
#: Steps of iterative refinement on the Sylvester residual (in exact arithmetic the
#: residual is zero and so is every correction).
REFINEMENT_STEPS = 3


def _series(defs: Definitions, name: str, num: Sequence[sp.Expr], b: Sequence[sp.Expr],
            count: int) -> list[sp.Expr]:
    """The first ``count`` coefficients of the series ``num / b`` (``b[0] = 1``), named
    ``name<i>``."""
    out: list[sp.Expr] = []
    for i in range(count):
        terms = [num[i]] if i < len(num) else []
        terms += [-b[k] * out[i - k] for k in range(1, min(i, len(b) - 1) + 1) if out[i - k] != 0]
        out.append(defs.add(f"{name}{i}", sp.Add(*terms)))
    return out


def _minors(A: list[list[sp.Expr]], defs: Definitions, name: str, *, top: bool):
    """The minors of ``A`` on its first (``top``) or last rows, by Laplace expansion
    along the row next to them, as a function of the column tuple (ascending); every
    minor of more than one row is named ``name_<columns>`` once.  Products and sums only."""
    m = len(A)
    memo: dict[tuple[int, ...], sp.Expr] = {(): sp.S.One}

    def minor(cols: tuple[int, ...]) -> sp.Expr:
        if cols in memo:
            return memo[cols]
        k = len(cols)
        row = A[k - 1] if top else A[m - k]
        terms = []
        for pos, j in enumerate(cols):
            if row[j] == 0:
                continue
            sub = minor(cols[:pos] + cols[pos + 1:])
            if sub != 0:
                terms.append((-1) ** ((k - 1 if top else 0) + pos) * row[j] * sub)
        value = sp.Add(*terms)
        if k > 1:
            value = defs.add(f"{name}_" + "_".join(map(str, cols)), value)
        memo[cols] = value
        return value

    return minor


def _adjugate(defs: Definitions, name: str, A: list[list[sp.Expr]]
              ) -> tuple[sp.Expr, list[list[sp.Expr]]]:
    """``det A`` and ``adj A``: the cofactors by the generalized Laplace expansion over
    the rows above and below the deleted one, from the minors on the first rows
    (``name_T_*``) and on the last rows (``name_B_*``).  Products and sums only."""
    from itertools import combinations
    m = len(A)
    top = _minors(A, defs, f"{name}_T", top=True)
    bottom = _minors(A, defs, f"{name}_B", top=False)
    det = top(tuple(range(m)))
    adj = [[sp.S.Zero] * m for _ in range(m)]
    for r in range(m):                       # the deleted row
        for j in range(m):                   # the deleted column
            cols = tuple(c for c in range(m) if c != j)
            terms = []
            for picked in combinations(range(m - 1), r):
                S = tuple(cols[p] for p in picked)
                rest = tuple(c for c in cols if c not in S)
                t, b = top(S), bottom(rest)
                if t != 0 and b != 0:
                    terms.append((-1) ** (r * (r - 1) // 2 + sum(picked)) * t * b)
            value = (-1) ** (r + j) * sp.Add(*terms)
            adj[j][r] = defs.add(f"{name}_A{j}_{r}", value) if m > 1 else sp.S.One
    return det, adj


def _cramer(defs: Definitions, name: str, A: list[list[sp.Expr]], rhs: list[sp.Expr]
            ) -> tuple[sp.Expr, list[sp.Expr]]:
    """``det A`` and the numerators ``adj(A) rhs`` (Cramer's rule), from the maximal
    minors of ``[A | rhs]`` on its first rows.  Products and sums only."""
    m = len(A)
    minor = _minors([list(A[r]) + [rhs[r]] for r in range(m)], defs, name, top=True)
    det = minor(tuple(range(m)))
    # Column j replaced by rhs: the columns {0..m} minus j, rhs moved from last to j.
    nums = [(-1) ** (m - 1 - j) * minor(tuple(c for c in range(m + 1) if c != j)) for j in range(m)]
    return det, nums


def _minimal(defs: Definitions, prefix: str, a: list[sp.Expr], b: list[sp.Expr]
             ) -> tuple[list[sp.Expr], list[sp.Expr], sp.Expr]:
    """The minimal solution of ``a X + b Y = 1`` and ``det G`` (module docstring)."""
    da, db = len(a) - 1, len(b) - 1
    g = _series(defs, f"{prefix}_g", a, b, da + db)
    G = [[g[da + r - j] if da + r - j >= 0 else sp.S.Zero for j in range(db)] for r in range(db)]
    R, adj = _adjugate(defs, f"{prefix}_G", G)
    R = defs.add(f"{prefix}_R", R, force=True)

    def solve(c: list[sp.Expr], name: str) -> tuple[list[sp.Expr], list[sp.Expr]]:
        # a X + b Y = c for X, Y of the minimal degrees: X from G, Y = (c - a X) / b.
        h = _series(defs, f"{prefix}_{name}h", c, b, da + db)
        x = [defs.add(f"{prefix}_{name}x{j}", sp.Add(*[adj[j][r] * h[da + r] for r in range(db)]) / R)
             for j in range(db)]
        y = [defs.add(f"{prefix}_{name}y{k}", sp.Add(h[k], *[-x[j] * g[k - j] for j in range(min(k, db - 1) + 1)]))
             for k in range(da)]
        return x, y

    X, Y = solve([sp.S.One], "")
    for step in range(1, REFINEMENT_STEPS + 1):
        res = [sp.Add(sp.S.One if i == 0 else sp.S.Zero,
                      *[-a[i - j] * X[j] for j in range(db) if 0 <= i - j <= da],
                      *[-b[i - j] * Y[j] for j in range(da) if 0 <= i - j <= db])
               for i in range(da + db)]
        res = [defs.add(f"{prefix}_e{step}_{i}", e) for i, e in enumerate(res)]
        dX, dY = solve(res, f"d{step}")
        X = [defs.add(f"{prefix}_x{step}_{j}", X[j] + dX[j]) for j in range(db)]
        Y = [defs.add(f"{prefix}_y{step}_{k}", Y[k] + dY[k]) for k in range(da)]
    return X, Y, R


def _solve(defs: Definitions, prefix: str, a: list[sp.Expr], b: list[sp.Expr],
           degrees: tuple[int, int] | None) -> tuple[list[sp.Expr], list[sp.Expr], sp.Expr]:
    """``X, Y`` solving ``a X + b Y = 1`` (``a[0] = 0``, ``b[0] = 1``) as expressions in
    the intermediates added to ``defs``, and the minimal Sylvester determinant."""
    da, db = len(a) - 1, len(b) - 1
    mx, my = diophantine.minimal_degrees(a, b)
    nx, ny = degrees if degrees is not None else (mx, my)
    if nx < 0 or ny < 0:
        raise DegreeError(f"degrees ({nx}, {ny}) must be non-negative")
    rows, cols = max(da + nx, db + ny) + 1, nx + ny + 2
    if nx < mx or ny < my:
        # Then a X + b Y = 0 has no non-zero solution (X would be a multiple of b):
        # the rank is the number of unknowns, below the number of equations.
        raise diophantine._degree_error(nx, ny, rows, cols, cols, a, b)
    x, y, R = _minimal(defs, prefix, a, b)
    z = x + [sp.S.Zero] * (nx + 1 - db) + y + [sp.S.Zero] * (ny + 1 - da)
    k = min(nx - db, ny - da) + 1          # the null space's dimension
    if k > 0:
        # Minimum norm: z = z0 + N t, N^T N t = -N^T z0, N's columns the shifts q^i (b, -a).
        N = [[sp.S.Zero] * cols for _ in range(k)]
        for i in range(k):
            for j, bj in enumerate(b):
                N[i][i + j] = bj
            for j, aj in enumerate(a):
                N[i][nx + 1 + i + j] = -aj
        c = [defs.add(f"{prefix}_c{d}", sp.Add(*[b[j] * b[j + d] for j in range(db + 1 - d)],
                                                 *[a[j] * a[j + d] for j in range(da + 1 - d)]))
             for d in range(k)]
        W = [[c[abs(i - j)] for j in range(k)] for i in range(k)]
        p = [defs.add(f"{prefix}_p{i}", -sp.Add(*[N[i][r] * z[r] for r in range(cols) if N[i][r] != 0]))
             for i in range(k)]
        detW, t = _cramer(defs, f"{prefix}_W", W, p)
        detW = defs.add(f"{prefix}_detW", detW, force=True)
        t = [defs.add(f"{prefix}_t{i}", ti / detW) for i, ti in enumerate(t)]
        z = [sp.Add(z[r], *[N[i][r] * t[i] for i in range(k) if N[i][r] != 0]) for r in range(cols)]
    return z[: nx + 1], z[nx + 1:], (-1) ** (da * db) * R


def deadbeat_program(n: int, dr_degree: int, *, tracking_degrees: tuple[int, int] | None = None,
                     feedback_degrees: tuple[int, int] | None = None
                     ) -> tuple[Definitions, list[sp.Expr], list[sp.Expr], list[sp.Expr],
                                list[sp.Expr], dict[str, sp.Expr]]:
    """The deadbeat polynomials ``N1, Q1, N2, Dc`` as a straight-line program.

    ``Np N1 + Dr Q1 = 1`` (tracking) and ``Np N2 + Dp Dc = 1`` (feedback) for
    ``deg Np = deg Dp = n`` and ``deg Dr = dr_degree``, with the conventions of
    :func:`symdesign.symbolic.deadbeat.deadbeat_polynomials`: ``Np(0) = 0``,
    ``Dp(0) = Dr(0) = 1``, the other coefficients the real symbols ``Np_k``,
    ``Dp_k``, ``Dr_k``.  The elimination is in the module docstring: its only
    divisions are by the resultants (and, for degrees above the minimal ones, by the
    determinant of a positive definite Gram matrix).

    Parameters
    ----------
    n
        ``deg Np = deg Dp`` (the order of the discretized loop), at least 1.
    dr_degree
        ``deg Dr`` (1 for a step, 2 for a ramp or a sine), at least 1.
    tracking_degrees, feedback_degrees
        ``(deg N1, deg Q1)`` and ``(deg N2, deg Dc)``; default the minimal
        ``(dr_degree - 1, n - 1)`` and ``(n - 1, n - 1)``.  Above the minimal degrees
        the minimum-norm solution, as :func:`symdesign.symbolic.diophantine.solve`.

    Returns
    -------
    defs : Definitions
        The intermediates, named ``dbt_*`` (tracking) and ``dbf_*`` (feedback), in
        evaluation order, in the symbols ``Np_k, Dp_k, Dr_k``.
    N1, Q1, N2, Dc : list of sympy.Expr
        Coefficients, ascending powers of ``q``, in the symbols of ``defs``.
    resultants : dict
        ``"tracking"``: ``Res(Np, Dr)``, ``"feedback"``: ``Res(Np, Dp)``, the
        determinants of the minimal Sylvester matrices (as
        :func:`symdesign.symbolic.deadbeat.resultants`), in the same symbols.

    Raises
    ------
    DegreeError
        ``n`` or ``dr_degree`` below 1, or degrees for which the equation has no
        solution (below the minimal ones), as :func:`diophantine.solve`.

    Examples
    --------
    >>> defs, N1, Q1, N2, Dc, res = deadbeat_program(6, 2)
    >>> len(N1), len(Q1), len(N2), len(Dc)
    (2, 6, 6, 6)
    >>> defs, N1, Q1, N2, Dc, res = deadbeat_program(2, 1)
    >>> values = {sp.Symbol("Np_1", real=True): 1, sp.Symbol("Np_2", real=True): 2,
    ...           sp.Symbol("Dr_1", real=True): -1}           # (q + 2 q^2) N1 + (1 - q) Q1 = 1
    >>> [defs.expand(c).xreplace(values) for c in N1 + Q1]
    [1/3, 1, 2/3]
    """
    for name, value in (("n", n), ("dr_degree", dr_degree)):
        if isinstance(value, bool) or not isinstance(value, int) or value < 1:
            raise DegreeError(f"{name} = {value!r} must be an integer of at least 1 (a polynomial degree)")
    Np = coefficient_symbols("Np", n)
    Dp = coefficient_symbols("Dp", n, monic=True)
    Dr = coefficient_symbols("Dr", dr_degree, monic=True)
    defs = Definitions()
    N1, Q1, res_t = _solve(defs, PREFIXES["tracking"], Np, Dr, tracking_degrees)
    N2, Dc, res_f = _solve(defs, PREFIXES["feedback"], Np, Dp, feedback_degrees)
    return defs, N1, Q1, N2, Dc, {"tracking": res_t, "feedback": res_f}
