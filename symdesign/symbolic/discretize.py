"""Zero-order-hold discretization in closed form, ``P(q) = Np(q)/Dp(q)``, ``q = z^-1``.

For ``Tf(s) = b0 / (s^n + a_{n-1} s^{n-1} + ... + a0)``, ``n = 2`` or ``3``, with poles
``p_i``, the ZOH model is

    Dp(q) = prod_i (1 - q e^{p_i T}),      Np(q) = [(1 - q) Dp(q) sum_k y_k q^k]_{deg <= n},

``y_k = y(kT)`` the step response, ``y(t) = b0 t^n exp[0, p_1 t, ..., p_n t]`` (the
divided difference of ``exp``).  Both are written without dividing by differences of
poles (docs/method.md §4, docs/numerics.md):

* ``n = 2``: with ``m = -a1/2`` and ``Delta = a1^2/4 - a0``,
  ``Dp = 1 - 2 Ch q + e^{2mT} q^2`` with ``Ch = e^{mT} cosh(T sqrt(Delta))``, and
  ``y_k = b0 (kT)^2 e^{mkT} expdd3(-m kT, Delta (kT)^2)`` — entire in ``Delta``.
* ``n = 3``: with a real root ``p`` of the cubic and its quadratic cofactor
  ``s^2 + c1 s + c0`` (forward deflation, or backward when ``p`` is the largest root),
  ``Dp = (1 - q e^{pT}) (1 - 2 Ch q + e^{2mT} q^2)`` and
  ``y_k = b0 (kT)^3 e^{mkT} expdd4(-m kT, (p - m) kT, Delta (kT)^2)`` — entire, so
  it holds when poles coincide.

Every factor ``e^{mT}`` is passed to the function it multiplies as its scale argument
(:mod:`~symdesign.symbolic.expfuncs`), so no intermediate overflows or underflows where
the coefficient itself is representable; and no coefficient is a difference of
products of matrix entries, so a wide spread of poles costs no digits.  At short
sample times ``y_k`` keeps its digits too (no ``A^{-1} (e^{AT} - I) B``).

Examples
--------
>>> import sympy as sp
>>> a1, a0, b0, T = sp.symbols("a1 a0 b0 T", positive=True)
>>> defs, Np, Dp = zoh(b0, [a1, a0], T)
>>> Dp[0], len(Np), Np[0]
(1, 3, 0)
"""

from __future__ import annotations

import sympy as sp

from symdesign.symbolic.definitions import Definitions
from symdesign.symbolic.expfuncs import coshsqrt, cubicroot, expdd3, expdd4

__all__ = ["zoh", "companion"]


def companion(den: list[sp.Expr]) -> sp.Matrix:
    """Companion matrix of ``s^n + den[0] s^{n-1} + ... + den[-1]`` (controllable form)."""
    n = len(den)
    A = sp.zeros(n, n)
    for i in range(n - 1):
        A[i, i + 1] = 1
    for j, a in enumerate(reversed(den)):
        A[n - 1, j] = -a
    return A


def zoh(b0: sp.Expr, den: list[sp.Expr], T: sp.Expr
        ) -> tuple[Definitions, list[sp.Expr], list[sp.Expr]]:
    """ZOH discretization of ``b0 / (s^n + den[0] s^{n-1} + ... + den[-1])``.

    Parameters
    ----------
    b0
        The numerator constant.
    den
        The denominator's coefficients below the leading 1, descending powers of s.
    T
        The sample time.

    Returns
    -------
    defs, Np, Dp
        The intermediate definitions (the poles' exponentials ``Ch``, ``E2``, ``Ep``
        and the step samples ``y_k``) and the coefficients of ``Np(q)``, ``Dp(q)`` in
        ascending powers of ``q``, with ``Np[0] = 0`` and ``Dp[0] = 1``.
    """
    n = len(den)
    defs = Definitions()
    if n == 2:
        a1, a0 = den
        m = defs.add("m", -a1 / 2)
        delta = defs.add("Delta", a1**2 / 4 - a0)
        C = defs.add("Ch", coshsqrt(delta * T**2, m * T))
        E2 = defs.add("E2", sp.exp(2 * m * T))
        Dp = [sp.S.One, -2 * C, E2]
        y = [sp.S.Zero] + [defs.add(f"y_{k}", b0 * (k * T)**2 * expdd3(-m * k * T, delta * (k * T)**2, m * k * T))
                           for k in (1, 2)]
    elif n == 3:
        a2, a1, a0 = den
        p = defs.add("p", cubicroot(a2, a1, a0))
        # The quadratic cofactor by deflation: forward (c1 = a2 + p, c0 = a1 + p c1) is
        # stable when p is the smallest root, backward (c0 = -a0/p, c1 = (c0 - a1)/p) when
        # it is the largest (|p|^3 > |a0|): a fast real pole beside a slow pair.
        backward = sp.Gt(sp.Abs(p) ** 3, sp.Abs(a0))
        c0 = defs.add("c0", sp.Piecewise((-a0 / p, backward), (a1 + p * (a2 + p), True)))
        c1 = defs.add("c1", sp.Piecewise(((c0 - a1) / p, backward), (a2 + p, True)))
        m = defs.add("m", -c1 / 2)
        delta = defs.add("Delta", c1**2 / 4 - c0)
        C = defs.add("Ch", coshsqrt(delta * T**2, m * T))
        E2 = defs.add("E2", sp.exp(2 * m * T))
        Ep = defs.add("Ep", sp.exp(p * T))
        Dp = [sp.S.One, -(Ep + 2 * C), 2 * C * Ep + E2, -Ep * E2]
        y = [sp.S.Zero] + [defs.add(f"y_{k}", b0 * (k * T)**3 * expdd4(
            -m * k * T, (p - m) * k * T, delta * (k * T)**2, m * k * T)) for k in (1, 2, 3)]
    else:
        raise ValueError(f"closed-form ZOH is derived for orders 2 and 3, not {n}")
    # (1 - q) Dp(q), then Np_k = sum_j c_j y_{k-j}.
    c = [Dp[0]] + [Dp[j] - Dp[j - 1] for j in range(1, n + 1)]
    Np = [sp.S.Zero] + [sum(c[j] * y[k - j] for j in range(k)) for k in range(1, n + 1)]
    return defs, Np, Dp
