"""The root locus of a loop gain in closed form (docs/locus.md).

The closed loop's characteristic polynomial is the denominator of ``Tf(s)``
(docs/method.md §3), a monic polynomial in ``s`` whose coefficients are closed forms in
the primary symbols.  Seen as a function of one loop gain ``k`` (``Pv`` or ``Pp``), every
coefficient is affine in ``k``, so

    P(s, k) = D(s) + k N(s)

with ``D`` the loop at ``k = 0`` (the locus's start, the open-loop poles) and ``N`` the
zeros' polynomial.  The velocity loop's ``s^2 + a1 s + Pv/J`` has ``D = s^2 + a1 s``,
``N = 1/J``; the position loop's ``s^3 + a2 s^2 + (K2 + Pv)/J s + Pv Pp/J`` has
``N = Pv/J`` for ``k = Pp`` and ``N = (s + Pp)/J`` for ``k = Pv``.

Everything the locus needs is written in the coefficient symbols ``c_j_i`` (the
coefficient of ``k^i s^j``), each a named closed form:

- the **discriminant** of ``P`` in ``s``, a polynomial in ``k`` whose zeros are the
  gains at which two branches meet (the breakaway and break-in points: the common roots
  of ``P`` and ``dP/ds``); up to degree 2 in ``k`` they are written in closed form;
- the **meeting point** ``s*(k) = -beta(k)/alpha(k)``, the root of the first
  subresultant ``alpha(k) s + beta(k)`` of ``P`` and ``dP/ds``, which at a gain with one
  double root is that double root;
- the **asymptotes**: ``deg D - deg N`` of them, at the angles ``(2 l + 1) pi/(deg D - deg N)``,
  meeting the real axis at the centroid ``(sum of poles - sum of zeros)/(deg D - deg N)``.

:func:`locus_forms` derives them for a :class:`~symdesign.config.Structure` and a gain,
:func:`payload` prints their numeric evaluator for the cache
(:mod:`symdesign.symbolic.locus_cache`), so evaluating a locus never imports SymPy.

Examples
--------
>>> from symdesign.config import Structure
>>> st = Structure("velocity", "tanh", "settling", "deadbeat", "design", "step")
>>> P = characteristic_polynomial(st, "Pv")
>>> P.as_expr()
s**2 + 4*s/Ts + Pv/J
>>> breakaway_gains(st, "Pv")
[4*J/Ts**2]
>>> breakaway_point(st, "Pv")
-2/Ts
>>> asymptotes(st, "Pv")
{'count': 2, 'centroid': -2/Ts, 'angles': [pi/2, 3*pi/2]}
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import sympy as sp
from sympy.printing.numpy import NumPyPrinter

from symdesign.config import Structure
from symdesign.errors import ConfigError
from symdesign.symbolic.expressions import ARGUMENTS
from symdesign.symbolic.symbols import PRIMARY, s

__all__ = ["GAINS", "LocusForms", "gain_symbol", "characteristic_polynomial", "locus_forms",
           "discriminant", "breakaway_gains", "breakaway_point", "asymptotes", "payload"]

#: The loop gains a locus can be drawn in; the position gain only in the position loop.
GAINS = ("Pv", "Pp")
#: Up to this degree of the discriminant in the gain, the breakaway gains are printed in
#: closed form (the quadratic formula); above it they are the numeric roots of the
#: closed-form discriminant.
CLOSED_FORM_DEGREE = 2


def gain_symbol(structure: Structure, gain: str) -> sp.Symbol:
    """The primary symbol of ``gain`` (``"Pv"`` or ``"Pp"``), checked against the loop.

    Raises
    ------
    ConfigError
        ``gain`` is not a loop gain, or is ``Pp`` for the velocity loop.

    Examples
    --------
    >>> gain_symbol(Structure("position", "omit", "settling", "deadbeat", "design", "step"), "Pp")
    Pp
    """
    if gain not in GAINS:
        raise ConfigError(f"gain {gain!r} is not a loop gain; choose Pv or Pp")
    if gain == "Pp" and structure.loop != "position":
        raise ConfigError("gain 'Pp' is the position loop's; the velocity loop has only Pv")
    return PRIMARY[gain]


def characteristic_polynomial(structure: Structure, gain: str) -> sp.Poly:
    """The closed loop's characteristic polynomial, a :class:`sympy.Poly` in ``s``.

    Its coefficients are closed forms in the primary symbols (the gain among them): the
    denominator of the derivation's ``Tf`` (:func:`symdesign.symbolic.cache.derive`).

    Examples
    --------
    >>> st = Structure("position", "omit", "settling", "deadbeat", "design", "step")
    >>> sp.Poly(characteristic_polynomial(st, "Pp").coeff_monomial(1), PRIMARY["Pp"]).degree()
    1
    """
    from symdesign.symbolic.cache import derive
    gain_symbol(structure, gain)
    den = derive(structure).expanded("Tf")["den"]
    n = len(den) - 1
    return sp.Poly(sum(sp.sympify(c) * s ** (n - j) for j, c in enumerate(den)), s)


@dataclass(frozen=True)
class LocusForms:
    """The locus's closed forms in the coefficient symbols, and what those stand for.

    ``coefficients[j][i]`` is the coefficient of ``k^i s^j`` (a closed form in the
    primary symbols, ``0`` where there is none); ``symbols[j][i]`` the symbol
    ``c_j_i`` that stands for it (or ``0``).  ``discriminant`` holds the coefficients of
    the discriminant in ascending powers of ``k``; ``gains`` the closed-form breakaway
    gains in them (``None`` above :data:`CLOSED_FORM_DEGREE`); ``alpha`` and ``beta``
    the ascending coefficients in ``k`` of the first subresultant ``alpha s + beta``;
    ``count`` and ``centroid`` the asymptotes'.
    """

    gain: sp.Symbol
    coefficients: list[list[sp.Expr]]
    symbols: list[list[sp.Expr]]
    discriminant: list[sp.Expr]
    gains: list[sp.Expr] | None
    alpha: list[sp.Expr]
    beta: list[sp.Expr]
    count: int
    centroid: sp.Expr

    def substitutions(self) -> dict[sp.Symbol, sp.Expr]:
        """Each coefficient symbol mapped to its closed form in the primary symbols."""
        return {sym: c for row_s, row_c in zip(self.symbols, self.coefficients)
                for sym, c in zip(row_s, row_c) if isinstance(sym, sp.Symbol)}

    def expand(self, expr: sp.Expr) -> sp.Expr:
        """``expr`` in the primary symbols (the coefficient symbols substituted)."""
        return sp.sympify(expr).xreplace(self.substitutions())


def _poly_in(expr: sp.Expr, k: sp.Symbol) -> list[sp.Expr]:
    """Ascending coefficients of ``expr`` as a polynomial in ``k`` (at least one)."""
    return list(reversed(sp.Poly(sp.expand(expr), k).all_coeffs())) or [sp.Integer(0)]


def locus_forms(structure: Structure, gain: str) -> LocusForms:
    """The closed forms of the locus of ``gain`` in the loop of ``structure``.

    Raises
    ------
    ConfigError
        ``gain`` is not one of the loop's gains.
    ValueError
        The characteristic polynomial is not affine in the gain (no structure of
        symdesign gives one).

    Examples
    --------
    >>> f = locus_forms(Structure("velocity", "omit", "settling", "deadbeat", "design", "step"), "Pv")
    >>> f.symbols, f.discriminant, f.gains
    ([[0, c_0_1], [c_1_0], [1]], [c_1_0**2, -4*c_0_1], [c_1_0**2/(4*c_0_1)])
    """
    k = gain_symbol(structure, gain)
    P = characteristic_polynomial(structure, gain)
    n = P.degree()
    coefficients, symbols = [], []
    for j in range(n + 1):
        row = _poly_in(P.coeff_monomial(s**j), k)
        if len(row) > 2:
            raise ValueError(f"the characteristic polynomial is of degree {len(row) - 1} in {gain}; "
                             "the locus needs it affine")
        coefficients.append(row)
        symbols.append([c if c.is_Number else sp.Symbol(f"c_{j}_{i}", real=True)
                        for i, c in enumerate(row)])
    generic = sum(sum(sym * k**i for i, sym in enumerate(row)) * s**j for j, row in enumerate(symbols))
    Pg = sp.Poly(generic, s)
    disc = _poly_in(sp.discriminant(Pg, s), k)
    disc = [sp.factor(c) for c in disc]
    while len(disc) > 1 and disc[-1] == 0:
        disc.pop()
    gains = None
    deg = len(disc) - 1
    if deg == 1:
        gains = [sp.factor(-disc[0] / disc[1])]
    elif deg == 2:
        d0, d1, d2 = disc
        root = sp.sqrt(d1**2 - 4 * d2 * d0)
        gains = [(-d1 - root) / (2 * d2), (-d1 + root) / (2 * d2)]
    chain = sp.subresultants(Pg, Pg.diff(s))
    s1 = next(sp.Poly(c, s) for c in chain if sp.Poly(c, s).degree() == 1)
    alpha = [sp.factor(c) for c in _poly_in(s1.coeff_monomial(s), k)]
    beta = [sp.factor(c) for c in _poly_in(s1.coeff_monomial(1), k)]
    # P = D + k N; D is monic of degree n, N of degree m.
    zeros = [row[1] if len(row) > 1 else sp.Integer(0) for row in symbols]
    m = max(j for j, c in enumerate(zeros) if c != 0)
    zero_sum = -zeros[m - 1] / zeros[m] if m > 0 else sp.Integer(0)
    pole_sum = -symbols[n - 1][0] if symbols[n - 1] else sp.Integer(0)
    centroid = sp.factor((pole_sum - zero_sum) / (n - m))
    return LocusForms(k, coefficients, symbols, disc, gains, alpha, beta, n - m, centroid)


def discriminant(structure: Structure, gain: str) -> sp.Poly:
    """The discriminant of the characteristic polynomial in ``s``, as a polynomial in the gain.

    Examples
    --------
    >>> discriminant(Structure("velocity", "omit", "settling", "deadbeat", "design", "step"), "Pv")
    Poly(-4/J*Pv + 16/Ts**2, Pv, domain='ZZ(J,Ts)')
    """
    f = locus_forms(structure, gain)
    return sp.Poly(sum(sp.simplify(f.expand(c)) * f.gain**i for i, c in enumerate(f.discriminant)), f.gain)


def breakaway_gains(structure: Structure, gain: str) -> list[sp.Expr] | None:
    """The gains at which two branches meet, in closed form (``None`` above degree 2).

    Examples
    --------
    >>> breakaway_gains(Structure("velocity", "omit", "settling", "deadbeat", "design", "step"), "Pv")
    [4*J/Ts**2]
    """
    f = locus_forms(structure, gain)
    if f.gains is None:
        return None
    return [sp.simplify(f.expand(g)) for g in f.gains]


def breakaway_point(structure: Structure, gain: str) -> sp.Expr:
    """``s*(k) = -beta(k)/alpha(k)``: the double root of the characteristic polynomial at a
    gain ``k`` where it has one (a closed form in the gain and the primary symbols).

    Examples
    --------
    >>> breakaway_point(Structure("velocity", "omit", "settling", "deadbeat", "design", "step"), "Pv")
    -2/Ts
    """
    f = locus_forms(structure, gain)
    k = f.gain
    alpha = sum(c * k**i for i, c in enumerate(f.alpha))
    beta = sum(c * k**i for i, c in enumerate(f.beta))
    return sp.simplify(f.expand(-beta / alpha))


def asymptotes(structure: Structure, gain: str) -> dict[str, Any]:
    """The asymptotes of the locus as the gain grows: how many, their centroid on the
    real axis (a closed form) and their angles.

    Examples
    --------
    >>> a = asymptotes(Structure("position", "omit", "settling", "deadbeat", "design", "step"), "Pp")
    >>> a["count"], a["angles"]
    (3, [pi/3, pi, 5*pi/3])
    """
    f = locus_forms(structure, gain)
    return {"count": f.count, "centroid": sp.simplify(f.expand(f.centroid)),
            "angles": [sp.pi * (2 * ell + 1) / f.count for ell in range(f.count)]}


# ------------------------------------------------------------------------ numeric evaluator

class _Printer(NumPyPrinter):
    def __init__(self):
        super().__init__({"allow_unknown_functions": True, "fully_qualified_modules": True})


def _evaluator_source(f: LocusForms) -> str:
    """Python source of ``locus(...)`` (the coefficients' values) and ``gains(d)``."""
    pr = _Printer()
    code = lambda e: pr.doprint(sp.sympify(e))  # noqa: E731
    lst = lambda v: "[" + ", ".join(code(e) for e in v) + "]"  # noqa: E731
    lines = [f"def locus({', '.join(ARGUMENTS)}):"]
    for row_s, row_c in zip(f.symbols, f.coefficients):
        for sym, c in zip(row_s, row_c):
            if isinstance(sym, sp.Symbol):
                lines.append(f"    {sym.name} = {code(c)}")
    rows = ", ".join(lst(row) for row in f.symbols)
    lines += ["    return {",
              f"        'poly': [{rows}],",
              f"        'discriminant': {lst(f.discriminant)},",
              f"        'alpha': {lst(f.alpha)}, 'beta': {lst(f.beta)},",
              f"        'count': {f.count}, 'centroid': {code(f.centroid)},",
              "    }", "", "def gains(d):"]
    if f.gains is None:
        lines.append("    return None")
    else:
        names = [f"d_{i}" for i in range(len(f.discriminant))]
        lines.append(f"    {', '.join(names)}, = d")
        dsyms = [sp.Symbol(n) for n in names]
        # The closed forms rewritten in the discriminant's coefficients d_i.
        if len(names) == 2:
            forms = [-dsyms[0] / dsyms[1]]
        else:
            root = sp.sqrt(dsyms[1] ** 2 - 4 * dsyms[2] * dsyms[0])
            forms = [(-dsyms[1] - root) / (2 * dsyms[2]), (-dsyms[1] + root) / (2 * dsyms[2])]
        lines.append(f"    return {lst(forms)}")
    return "\n".join(lines) + "\n"


def payload(structure: Structure, gain: str) -> dict[str, Any]:
    """What a locus cache entry stores: the closed forms as :func:`sympy.srepr` text and
    their printed numeric evaluator.

    Examples
    --------
    >>> p = payload(Structure("velocity", "tanh", "settling", "deadbeat", "design", "step"), "Pv")
    >>> sorted(p), p["evaluator"].splitlines()[0][:12]
    (['coefficients', 'discriminant', 'evaluator', 'gain', 'gains'], 'def locus(J,')
    """
    f = locus_forms(structure, gain)
    return {
        "gain": gain,
        "coefficients": [[sp.srepr(c) for c in row] for row in f.coefficients],
        "discriminant": [sp.srepr(c) for c in f.discriminant],
        "gains": None if f.gains is None else [sp.srepr(g) for g in f.gains],
        "evaluator": _evaluator_source(f),
    }
