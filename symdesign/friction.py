"""Friction models and the equation of motion ``J q'' + F(q') = u + d``.

========  ==========================  ==========================
model     ``F(v)``                    linear part at ``v = 0``
========  ==========================  ==========================
``omit``  ``Fv v``                    ``Fv``
``tanh``  ``Fc tanh(lam v) + Fv v``   ``Fc lam + Fv``
``sgn``   ``Fc sgn(v) + Fv v``        none (set-valued at 0)
========  ==========================  ==========================

``sgn`` is the simulated truth; ``omit`` and ``tanh`` are design models.

Examples
--------
>>> import sympy as sp
>>> v = sp.Symbol("v")
>>> friction_force("tanh", v)
Fc*tanh(lam*v) + Fv*v
>>> design_damping("tanh")
Fc*lam + Fv
"""

from __future__ import annotations

import sympy as sp

from .symbols import Fc, Fv, J, lam

__all__ = ["MODELS", "DESIGN_MODELS", "friction_force", "equation_of_motion", "design_damping"]

MODELS = ("omit", "tanh", "sgn")
DESIGN_MODELS = ("omit", "tanh")


def friction_force(model: str, v: sp.Expr) -> sp.Expr:
    """The friction force ``F(v)`` of ``model``."""
    if model == "omit":
        return Fv * v
    if model == "tanh":
        return Fc * sp.tanh(lam * v) + Fv * v
    if model == "sgn":
        return Fc * sp.sign(v) + Fv * v
    raise ValueError(f"friction model {model!r} is not one of {', '.join(MODELS)}")


def equation_of_motion(model: str, v: sp.Expr, u: sp.Expr, d: sp.Expr = sp.S.Zero) -> sp.Expr:
    """The acceleration ``q'' = (u + d - F(v)) / J``."""
    return (u + d - friction_force(model, v)) / J


def design_damping(model: str) -> sp.Expr:
    """``dF/dv`` at ``v = 0``: the damping a linear design sees.

    ``sgn`` has no derivative at 0; as in the thesis (Remark 2.1) its Coulomb part is
    left out, which makes it equal to ``omit``.
    """
    v = sp.Symbol("v", real=True)
    if model == "sgn":
        return Fv
    return sp.diff(friction_force(model, v), v).subs(v, 0)
