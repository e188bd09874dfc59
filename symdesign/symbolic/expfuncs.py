"""Entire functions that keep the ZOH closed forms valid at repeated poles.

The matrix exponential of a loop's companion matrix is written with functions that
are *entire* in the coefficients, so one expression covers real, repeated and complex
poles (docs/method.md §4):

``coshsqrt(w)``
    ``cosh(sqrt(w))`` — for ``w < 0`` this is ``cos(sqrt(-w))``.
``sinhcsqrt(w)``
    ``sinh(sqrt(w))/sqrt(w)`` — ``sin(sqrt(-w))/sqrt(-w)`` for ``w < 0``, 1 at 0.
    Elementary form: ``sinc(I*sqrt(w))``.
``expdd3(x, w)``
    ``(exp(x) - cosh(sqrt(w)) - x sinh(sqrt(w))/sqrt(w)) / (x**2 - w)``: the second
    divided difference of ``exp`` at the nodes ``x, sqrt(w), -sqrt(w)``.  Entire in
    ``(x, w)``: the quotient's 0/0 at ``x**2 = w`` (a pole of the cubic meeting one of
    the quadratic factor's) is removable.
``expdd4(xa, xb, w)``
    ``(expdd3(xa, w) - expdd3(xb, w)) / (xa - xb)``: the third divided difference of
    ``exp`` at ``xa, xb, sqrt(w), -sqrt(w)``, entire; it gives the ZOH input matrix
    without the cancellation of ``A^{-1} (e^{AT} - I)`` at short sample times.
``cubicroot(a2, a1, a0)``
    A real root of ``s**3 + a2 s**2 + a1 s + a0`` (Cardano when one root is real, the
    trigonometric form when all three are).

Each is a SymPy :class:`~sympy.core.function.Function` with a ``rewrite("elementary")``
that gives a form :func:`sympy.sympify` parses without this module, and a numeric
implementation in :data:`NUMERIC` that is accurate where the elementary quotient
loses all digits (by power series near the removable singularities).  The numerics
live in :mod:`~symdesign.symbolic.numeric` (numpy only, so evaluating a cached
derivation needs no SymPy) and are re-exported here.

Examples
--------
>>> import numpy as np
>>> float(NUMERIC["expdd3"](np.array(0.0), np.array(0.0)))   # exp[0, 0, 0] = 1/2
0.5
>>> y = 2.0                                  # x = y: a pole meets the quadratic's
>>> exact = (np.exp(y) - np.sinh(y) / y) / (2 * y)
>>> bool(abs(NUMERIC["expdd3"](np.array(y), np.array(y * y)) - exact) < 1e-14 * exact)
True
"""

from __future__ import annotations

import sympy as sp

from symdesign.symbolic.numeric import NUMERIC

__all__ = ["coshsqrt", "sinhcsqrt", "expdd3", "expdd4", "cubicroot", "NUMERIC", "to_elementary"]


class coshsqrt(sp.Function):
    """``cosh(sqrt(w))``, entire in ``w``."""

    nargs = 1

    @classmethod
    def eval(cls, w):
        if w.is_zero:
            return sp.S.One

    def _eval_rewrite_as_elementary(self, w, **kwargs):
        return sp.cosh(sp.sqrt(w))

    def fdiff(self, argindex=1):
        (w,) = self.args
        return sinhcsqrt(w) / 2

    def _latex(self, printer):
        return r"\cosh\sqrt{%s}" % printer._print(self.args[0])


class sinhcsqrt(sp.Function):
    """``sinh(sqrt(w))/sqrt(w)``, entire in ``w``, 1 at ``w = 0``."""

    nargs = 1

    @classmethod
    def eval(cls, w):
        if w.is_zero:
            return sp.S.One

    def _eval_rewrite_as_elementary(self, w, **kwargs):
        return sp.sinc(sp.I * sp.sqrt(w))

    def _latex(self, printer):
        a = printer._print(self.args[0])
        return r"\frac{\sinh\sqrt{%s}}{\sqrt{%s}}" % (a, a)


class expdd3(sp.Function):
    """Second divided difference of ``exp`` at ``x, sqrt(w), -sqrt(w)``; entire."""

    nargs = 2

    def _eval_rewrite_as_elementary(self, x, w, **kwargs):
        return (sp.exp(x) - sp.cosh(sp.sqrt(w)) - x * sp.sinc(sp.I * sp.sqrt(w))) / (x**2 - w)

    def _latex(self, printer):
        x, w = (printer._print(a) for a in self.args)
        return r"\operatorname{exp}\left[%s, \pm\sqrt{%s}\right]" % (x, w)


class expdd4(sp.Function):
    """Third divided difference of ``exp`` at ``xa, xb, sqrt(w), -sqrt(w)``; entire."""

    nargs = 3

    def _eval_rewrite_as_elementary(self, xa, xb, w, **kwargs):
        return (expdd3(xa, w).rewrite("elementary") - expdd3(xb, w).rewrite("elementary")) / (xa - xb)

    def _latex(self, printer):
        xa, xb, w = (printer._print(a) for a in self.args)
        return r"\operatorname{exp}\left[%s, %s, \pm\sqrt{%s}\right]" % (xa, xb, w)


class cubicroot(sp.Function):
    """A real root of the monic cubic ``s**3 + a2 s**2 + a1 s + a0``."""

    nargs = 3

    def _eval_rewrite_as_elementary(self, a2, a1, a0, **kwargs):
        P = a1 - a2**2 / 3
        Q = 2 * a2**3 / 27 - a2 * a1 / 3 + a0
        D = Q**2 / 4 + P**3 / 27

        def cbrt(x):
            return sp.sign(x) * sp.Abs(x) ** sp.Rational(1, 3)

        one_real = cbrt(-Q / 2 + sp.sqrt(D)) + cbrt(-Q / 2 - sp.sqrt(D))
        three_real = 2 * sp.sqrt(-P / 3) * sp.cos(
            sp.acos(3 * Q / (2 * P) * sp.sqrt(-3 / P)) / 3)
        return sp.Piecewise((one_real, sp.Ge(D, 0)), (three_real, True)) - a2 / 3

    def _latex(self, printer):
        a2, a1, a0 = (printer._print(a) for a in self.args)
        return r"\operatorname{root}_{\mathbb{R}}\left(s^3 + %s s^2 + %s s + %s\right)" % (a2, a1, a0)


def to_elementary(expr: sp.Basic) -> sp.Basic:
    """Rewrite the functions of this module into elementary SymPy functions."""
    return expr.rewrite("elementary")


#: The SymPy classes, by name, for parsing stored closed forms back.
SYMPY_FUNCTIONS = {"coshsqrt": coshsqrt, "sinhcsqrt": sinhcsqrt, "expdd3": expdd3,
                   "expdd4": expdd4, "cubicroot": cubicroot}
