"""Zero-order-hold discretization in closed form, ``P(q) = Np(q)/Dp(q)``, ``q = z^-1``.

For ``Tf(s) = b0 / (s^n + a_{n-1} s^{n-1} + ... + a0)``, ``n = 2`` or ``3``, the
companion realization ``(A, B, C)`` is sampled as ``Ad = e^{AT}``,
``Bd = int_0^T e^{As} ds B``; then ``Dp(q) = det(I - q Ad)`` and
``Np(q) = sum_k n_k q^k`` with ``n_k = sum_j d_j h_{k-j}`` from the Markov parameters
``h_k = C Ad^{k-1} Bd``.

``e^{AT}`` is written without dividing by differences of poles (docs/method.md §4):

* ``n = 2``: with ``m = -a1/2`` and ``Delta = a1^2/4 - a0``,
  ``e^{AT} = e^{mT} [(C - m S) I + S A]``, ``C = cosh(T sqrt(Delta))``,
  ``S = sinh(T sqrt(Delta))/sqrt(Delta)`` — entire in ``Delta``.  (In the
  definitions they are named ``Em = e^{mT}``, ``Ch = C`` and ``Sh = S``, since
  ``E`` and ``S`` mean other things to :func:`sympy.sympify`.)
* ``n = 3``: with a real root ``p`` of the cubic and its quadratic cofactor
  ``s^2 + c1 s + c0``, Newton interpolation of ``exp`` at the three poles gives
  ``e^{AT} = e^{mT} [(C - m S) I + S A] + G (A^2 + c1 A + c0 I)``, where
  ``G = T^2 e^{mT} expdd3((p - m) T, Delta T^2)`` is the divided difference of ``exp``
  over the three poles — entire, so it holds when poles coincide.

``Bd`` is written the same way, with divided differences that include the node 0
(``Bd_1 = b0 T^n exp[0, poles]``), since ``A^{-1} (Ad - I) B`` loses digits to
cancellation when the sample time is short against the poles.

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
from symdesign.symbolic.expfuncs import coshsqrt, cubicroot, expdd3, expdd4, sinhcsqrt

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


def _sampled_companion(den: list[sp.Expr], b0: sp.Expr, T: sp.Expr, defs: Definitions
                       ) -> tuple[sp.Matrix, list[sp.Expr]]:
    """``e^{AT}`` and ``Bd = int_0^T e^{As} ds B`` of the companion realization.

    ``Bd`` is written with divided differences of ``exp`` that include the node 0
    (``Bd_1 = b0 T^n exp[0, poles]``), not as ``A^{-1} (e^{AT} - I) B``, whose
    subtraction loses about ``n log10(1/(|p| T))`` digits at short sample times.
    """
    A = companion(den)
    n = len(den)
    eye = sp.eye(n)
    if n == 2:
        a1, a0 = den
        m = defs.add("m", -a1 / 2)
        delta = defs.add("Delta", a1**2 / 4 - a0)
        E = defs.add("Em", sp.exp(m * T))
        C = defs.add("Ch", coshsqrt(delta * T**2))
        S = defs.add("Sh", T * sinhcsqrt(delta * T**2))
        Ad = E * ((C - m * S) * eye + S * A)
        # Bd = b0 [exp[0, mu1, mu2], exp[mu1, mu2]] with T scaling.
        Bd = [b0 * T**2 * E * expdd3(-m * T, delta * T**2), b0 * E * S]
        return Ad, Bd
    if n == 3:
        a2, a1, a0 = den
        p = defs.add("p", cubicroot(a2, a1, a0))
        c1 = defs.add("c1", a2 + p)
        c0 = defs.add("c0", a1 + p * c1)
        m = defs.add("m", -c1 / 2)
        delta = defs.add("Delta", c1**2 / 4 - c0)
        E = defs.add("Em", sp.exp(m * T))
        C = defs.add("Ch", coshsqrt(delta * T**2))
        S = defs.add("Sh", T * sinhcsqrt(delta * T**2))
        G = defs.add("G", T**2 * E * expdd3((p - m) * T, delta * T**2))
        Ad = E * ((C - m * S) * eye + S * A) + G * (A * A + c1 * A + c0 * eye)
        # Bd = b0 [T^3 exp[0, p, mu1, mu2], G, E S + p G] (Newton form of int e^{As} ds).
        Bd = [b0 * T**3 * E * expdd4(-m * T, (p - m) * T, delta * T**2), b0 * G,
              b0 * (E * S + p * G)]
        return Ad, Bd
    raise ValueError(f"closed-form ZOH is derived for orders 2 and 3, not {n}")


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
        The intermediate definitions (``Ad_ij``, ``Bd_i`` and those of ``e^{AT}``) and
        the coefficients of ``Np(q)``, ``Dp(q)`` in ascending powers of ``q``, with
        ``Np[0] = 0`` and ``Dp[0] = 1``.
    """
    n = len(den)
    defs = Definitions()
    Cm = sp.zeros(1, n)
    Cm[0] = 1
    Ad_expr, Bd_expr = _sampled_companion(den, b0, T, defs)
    Ad = sp.zeros(n, n)
    for i in range(n):
        for j in range(n):
            Ad[i, j] = defs.add(f"Ad_{i + 1}{j + 1}", sp.expand(Ad_expr[i, j]))
    Bd = [defs.add(f"Bd_{i + 1}", sp.expand(Bd_expr[i])) for i in range(n)]
    Bd_vec = sp.Matrix(Bd)
    qs = sp.Symbol("q")
    dp_poly = sp.Poly(sp.expand((sp.eye(n) - qs * Ad).det(method="berkowitz")), qs)
    Dp = [sp.expand(dp_poly.coeff_monomial(qs**k)) for k in range(n + 1)]
    h = []
    power = sp.eye(n)
    for _ in range(n):
        h.append(sp.expand((Cm * power * Bd_vec)[0]))
        power = power * Ad
    Np = [sp.S.Zero]
    for k in range(1, n + 1):
        Np.append(sp.expand(sum(Dp[j] * h[k - 1 - j] for j in range(k))))
    return defs, Np, Dp
