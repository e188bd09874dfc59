"""Pole placement by matching characteristic polynomials.

With ``u = -K x`` the closed loop's polynomial ``det(sI - (A - B K))`` is matched,
coefficient by coefficient, to the target; the equations are linear in ``K``.

Examples
--------
>>> import sympy as sp
>>> from symdesign.symbolic.statespace import linearize
>>> from symdesign.symbolic.symbols import s
>>> wn = sp.Symbol("wn", positive=True)
>>> placement_gains(linearize("velocity", "tanh"), s + wn)
[-Fc*lam - Fv + J*wn]
"""

from __future__ import annotations

import sympy as sp

from symdesign.symbolic.statespace import LinearModel
from symdesign.symbolic.symbols import s

__all__ = ["placement_gains", "closed_loop_polynomial"]


def closed_loop_polynomial(lm: LinearModel, K: list[sp.Expr]) -> sp.Expr:
    """``det(sI - (A - B K))`` for the gain row ``K`` (state order of ``lm``)."""
    Kr = sp.Matrix([K])
    return sp.expand((s * sp.eye(lm.order) - (lm.A - lm.B * Kr)).det())


def placement_gains(lm: LinearModel, target: sp.Expr) -> list[sp.Expr]:
    """Gains ``K`` (state order of ``lm``) placing the poles at the roots of ``target``.

    ``target`` must be monic of degree ``lm.order`` in ``s``.
    """
    ks = sp.symbols(f"k0:{lm.order}")
    char = sp.Poly(closed_loop_polynomial(lm, list(ks)), s)
    tgt = sp.Poly(sp.expand(target), s)
    if tgt.degree() != lm.order or tgt.LC() != 1:
        raise ValueError(f"target {target} must be monic of degree {lm.order}")
    eqs = [sp.Eq(char.coeff_monomial(s**i), tgt.coeff_monomial(s**i)) for i in range(lm.order)]
    sol = sp.solve(eqs, ks, dict=True)
    if len(sol) != 1:
        raise ValueError("pole placement has no unique solution: the model is not controllable")
    return [sp.simplify(sol[0][k]) for k in ks]
