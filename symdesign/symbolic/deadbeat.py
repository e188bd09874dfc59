"""The two-degree-of-freedom deadbeat controller (docs/method.md §6).

Tracking ``Np N1 + Dr Q1 = 1`` and feedback ``Np N2 + Dp Dc = 1``; the control law at
sample ``k`` is ``Dc(q) c_k = N1(q) r_k - N2(q) y_k``.  Then ``y = Np N1 r`` and the
error ``r - y = Q1 Nr`` is a finite sequence.

The polynomials are solved once, in closed form, in the coefficient symbols
``Np_k, Dp_k, Dr_k`` (which are themselves definitions in the primary symbols), so a
new parameter set costs one evaluation, not a new solve.

Examples
--------
>>> N1, Q1, N2, Dc = deadbeat_polynomials(2, 1)
>>> N1
[-Dr_1**2/(Dr_1*Np_1 - Np_2)]
"""

from __future__ import annotations

import sympy as sp

from symdesign.symbolic import diophantine

__all__ = ["coefficient_symbols", "deadbeat_polynomials", "resultants"]


def coefficient_symbols(name: str, degree: int, *, monic: bool = False) -> list[sp.Expr]:
    """``[c_0, name_1, ..., name_degree]`` with ``c_0 = 1`` (``monic``) or ``0`` (``Np``)."""
    head = sp.S.One if monic else sp.S.Zero
    return [head] + [sp.Symbol(f"{name}_{k}", real=True) for k in range(1, degree + 1)]


def deadbeat_polynomials(n: int, dr_degree: int, *,
                         tracking_degrees: tuple[int, int] | None = None,
                         feedback_degrees: tuple[int, int] | None = None
                         ) -> tuple[list[sp.Expr], list[sp.Expr], list[sp.Expr], list[sp.Expr]]:
    """Closed-form ``N1, Q1, N2, Dc`` for a loop of order ``n`` and an internal model of
    degree ``dr_degree``, in the symbols ``Np_k``, ``Dp_k``, ``Dr_k``.

    ``Np(0) = 0`` (the hold delays by one sample) and ``Dp(0) = Dr(0) = 1``.
    """
    Np = coefficient_symbols("Np", n)
    Dp = coefficient_symbols("Dp", n, monic=True)
    Dr = coefficient_symbols("Dr", dr_degree, monic=True)
    N1, Q1 = diophantine.solve(Np, Dr, [1], degrees=tracking_degrees)
    N2, Dc = diophantine.solve(Np, Dp, [1], degrees=feedback_degrees)
    return N1, Q1, N2, Dc


def resultants(n: int, dr_degree: int) -> dict[str, sp.Expr]:
    """The determinants of the two minimal Sylvester matrices, ``Res(Np, Dr)`` (key
    ``"tracking"``) and ``Res(Np, Dp)`` (``"feedback"``), expanded polynomials in the
    symbols ``Np_k``, ``Dp_k``, ``Dr_k`` (``Np(0) = 0``, ``Dp(0) = Dr(0) = 1``).

    They vanish exactly when the pair shares a root; a batch of designs evaluates them
    instead of a determinant or a root finder per design
    (:mod:`symdesign.designs.coprime`).

    Examples
    --------
    >>> resultants(2, 1)["tracking"]
    -Dr_1*Np_1 + Np_2
    """
    Np = coefficient_symbols("Np", n)
    Dp = coefficient_symbols("Dp", n, monic=True)
    Dr = coefficient_symbols("Dr", dr_degree, monic=True)
    out = {}
    for key, (a, b) in (("tracking", (Np, Dr)), ("feedback", (Np, Dp))):
        M = diophantine.sylvester(a, b, *diophantine.minimal_degrees(a, b))
        out[key] = sp.expand(M.det(method="berkowitz"))
    return out
