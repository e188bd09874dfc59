"""Friction models and the equation of motion ``J q'' + F = u + d``.

=========  ========================================  ==============================
model      ``F``                                     linear part at rest
=========  ========================================  ==============================
``omit``   ``Fv v``                                  damping ``Fv``
``tanh``   ``Fc tanh(lam v) + Fv v``                 damping ``Fc lam + Fv``
``sgn``    ``Fc sgn(v) + Fv v``                      none (set-valued at 0)
``lugre``  ``sigma0 z + sigma1 z' + Fv v``           spring ``sigma0`` on ``z``,
                                                     damping ``Fv + sigma1``
=========  ========================================  ==============================

``sgn`` is the simulated truth; ``omit``, ``tanh`` and ``lugre`` are design models.
LuGre has the internal state ``z`` (the mean bristle deflection) with
``z' = v - sigma0 |v| z / g(v)``, ``g(v) = Fc + (Fs - Fc) exp(-(v/vs)^2)``
(:func:`bristle_rate`); its linearization at rest is derived in
:func:`symdesign.symbolic.statespace.linearize`.

Examples
--------
>>> import sympy as sp
>>> v, z = sp.symbols("v z")
>>> friction_force("tanh", v)
Fc*tanh(lam*v) + Fv*v
>>> design_damping("tanh"), design_damping("lugre")
(Fc*lam + Fv, Fv + sigma1)
>>> bristle_rate(v, z)
-sigma0*z*Abs(v)/(Fc + (-Fc + Fs)*exp(-v**2/vs**2)) + v
"""

from __future__ import annotations

import sympy as sp

from symdesign.symbolic.symbols import Fc, Fs, Fv, J, lam, sigma0, sigma1, vs

__all__ = ["MODELS", "DESIGN_MODELS", "friction_force", "equation_of_motion", "design_damping",
           "stribeck_curve", "bristle_rate"]

MODELS = ("omit", "tanh", "sgn", "lugre")
DESIGN_MODELS = ("omit", "tanh", "lugre")


def stribeck_curve(v: sp.Expr) -> sp.Expr:
    """LuGre's ``g(v) = Fc + (Fs - Fc) exp(-(v/vs)^2)``: ``Fs`` at rest, ``Fc`` sliding fast."""
    return Fc + (Fs - Fc) * sp.exp(-((v / vs) ** 2))


def bristle_rate(v: sp.Expr, z: sp.Expr) -> sp.Expr:
    """LuGre's bristle dynamics ``z' = v - sigma0 |v| z / g(v)``."""
    return v - sigma0 * sp.Abs(v) * z / stribeck_curve(v)


def friction_force(model: str, v: sp.Expr, z: sp.Expr | None = None) -> sp.Expr:
    """The friction force ``F`` of ``model``; ``lugre``'s is written in the bristle
    deflection ``z`` (the symbol ``z`` when it is not given)."""
    if model == "omit":
        return Fv * v
    if model == "tanh":
        return Fc * sp.tanh(lam * v) + Fv * v
    if model == "sgn":
        return Fc * sp.sign(v) + Fv * v
    if model == "lugre":
        if z is None:
            z = sp.Symbol("z", real=True)
        return sigma0 * z + sigma1 * bristle_rate(v, z) + Fv * v
    raise ValueError(f"friction model {model!r} is not one of {', '.join(MODELS)}")


def equation_of_motion(model: str, v: sp.Expr, u: sp.Expr, d: sp.Expr = sp.S.Zero,
                       z: sp.Expr | None = None) -> sp.Expr:
    """The acceleration ``q'' = (u + d - F) / J``."""
    return (u + d - friction_force(model, v, z)) / J


def design_damping(model: str) -> sp.Expr:
    """``dF/dv`` at rest (``v = 0``, and ``z = 0`` for ``lugre``): the damping a linear
    design sees.

    ``sgn`` has no derivative at 0; as in the thesis (Remark 2.1) its Coulomb part is
    left out, which makes it equal to ``omit``.  For ``lugre`` the kink of ``|v|`` is
    multiplied by ``z = 0`` and drops out (:func:`symdesign.symbolic.statespace.linearize`
    checks this without assuming a value of ``d|v|/dv`` at 0).
    """
    v, z = sp.symbols("v z", real=True)
    if model == "sgn":
        return Fv
    if model == "lugre":
        return sp.diff(friction_force(model, v, z), v).subs({v: 0, z: 0})
    return sp.diff(friction_force(model, v), v).subs(v, 0)

