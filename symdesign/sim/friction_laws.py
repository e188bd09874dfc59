"""Numeric friction laws of the true plant beyond Coulomb: Stribeck, Dahl and LuGre.

``J q'' = u + d - F`` with, by the friction law ``[plant] model``
(:attr:`~symdesign.config.schema.Plant.friction_law`):

``stribeck``
    ``F = g(v) sgn(v) + Fv v`` while slipping, ``g(v) = Fc + (Fs - Fc) exp(-(v/vs)^2)``;
    at ``v = 0`` the body sticks while ``|u + d| <= Fs`` (static friction balances
    the applied force) and breaks away when ``|u + d|`` exceeds ``Fs``.
``dahl``
    ``F = Fd + Fv v`` with the internal friction state ``Fd' = sigma0 v (1 - Fd/Fc sgn(v))``
    (``|Fd| <= Fc``; a smooth ODE, no sticking).
``lugre``
    ``F = sigma0 z + sigma1 z' + Fv v`` with the mean bristle deflection
    ``z' = v - sigma0 |v| z / g(v)`` (presliding displacement, Stribeck effect,
    frictional lag; a smooth, stiff ODE for large ``sigma0``).

In steady sliding (``z' = 0``) LuGre's friction is ``g(v) sgn(v) + Fv v``, Stribeck's
curve; with ``Fs = Fc`` that is Coulomb + viscous.

This is the one numeric statement of these laws: :class:`FrictionLaw` holds one plant's
numbers and gives the simulator (:mod:`symdesign.sim.ode`) the forces, the friction
state's rate and their partial derivatives.  The symbolic statement of LuGre is
:mod:`symdesign.symbolic.plants.friction`; the numeric twin keeps its own.

Examples
--------
>>> round(stribeck_curve(0.0, Fc=0.28, Fs=0.35, vs=0.01), 6)
0.35
>>> round(stribeck_curve(0.05, Fc=0.28, Fs=0.35, vs=0.01), 6)    # far above vs: ~Fc
0.28
>>> lugre_bristle_rate(0.0, 1e-6, Fc=0.28, Fs=0.35, vs=0.01, sigma0=1e5)   # at rest: z holds
0.0
>>> law = FrictionLaw(name="lugre", Fc=0.28, Fv=0.0176, Fs=0.28, vs=0.01, sigma0=1e5, sigma1=30.0)
>>> law.force(0.05, 0.28 / 1e5) == 0.28 + 0.0176 * 0.05      # steady sliding: Coulomb + viscous
True
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from symdesign.config import Plant

__all__ = ["stribeck_curve", "stribeck_curve_slope", "lugre_bristle_rate", "FrictionLaw"]


def stribeck_curve(v: float, *, Fc: float, Fs: float, vs: float) -> float:
    """``g(v) = Fc + (Fs - Fc) exp(-(v/vs)^2)``: ``Fs`` at rest, ``Fc`` for ``|v| >> vs``."""
    return Fc + (Fs - Fc) * math.exp(-((v / vs) ** 2))


def stribeck_curve_slope(v: float, *, Fc: float, Fs: float, vs: float) -> float:
    """``g'(v) = -2 v / vs^2 (Fs - Fc) exp(-(v/vs)^2)``."""
    return -2.0 * v / vs**2 * (Fs - Fc) * math.exp(-((v / vs) ** 2))


def lugre_bristle_rate(v: float, z: float, *, Fc: float, Fs: float, vs: float,
                       sigma0: float) -> float:
    """LuGre's ``z' = v - sigma0 |v| z / g(v)``."""
    return v - sigma0 * abs(v) * z / stribeck_curve(v, Fc=Fc, Fs=Fs, vs=vs)


@dataclass(frozen=True)
class FrictionLaw:
    """One true plant's friction law (``name``, a ``[plant] model``) with its numbers.

    ``Fs`` defaults to ``Fc``, ``vs`` to 1 and ``sigma0``, ``sigma1`` to 0 where the law
    does not use them (:meth:`of`).  The friction state ``x`` is Dahl's ``Fd`` or
    LuGre's ``z``; Stribeck and Coulomb have none.
    """

    name: str
    Fc: float
    Fv: float
    Fs: float
    vs: float = 1.0
    sigma0: float = 0.0
    sigma1: float = 0.0

    @classmethod
    def of(cls, plant: Plant) -> FrictionLaw:
        """The friction law of a configuration's ``[plant]``.

        Examples
        --------
        >>> from symdesign.config import config_from_dict
        >>> cfg = config_from_dict({"plant": {"J": 0.0023, "Fc": 0.28, "Fv": 0.0176, "model": "dahl",
        ...                                   "sigma0": 1e3}, "design": {"loop": "velocity"}})
        >>> law = FrictionLaw.of(cfg.plant)
        >>> law.name, law.Fs, law.state_rate(0.0, 0.1)           # at rest the state holds
        ('dahl', 0.28, 0.0)
        """
        return cls(name=plant.friction_law, Fc=plant.Fc, Fv=plant.Fv,
                   Fs=plant.Fs if plant.Fs is not None else plant.Fc,
                   vs=plant.vs if plant.vs is not None else 1.0,
                   sigma0=plant.sigma0 or 0.0, sigma1=plant.sigma1 or 0.0)

    def g(self, v: float) -> float:
        """The Stribeck curve :func:`stribeck_curve` of this plant."""
        return stribeck_curve(v, Fc=self.Fc, Fs=self.Fs, vs=self.vs)

    def slip_force(self, v: float, direction: int) -> float:
        """Stribeck's friction while slipping in ``direction`` (+1, -1): ``direction g(v) + Fv v``."""
        return direction * self.g(v) + self.Fv * v

    def state_rate(self, v: float, x: float) -> float:
        """The friction state's rate: Dahl's ``sigma0 (v - |v| Fd / Fc)``, LuGre's ``z'``."""
        if self.name == "dahl":
            return self.sigma0 * (v - abs(v) * x / self.Fc)
        return v - self.sigma0 * abs(v) * x / self.g(v)

    def state_force(self, v: float, x: float, rate: float) -> float:
        """The friction force from the state and its rate: ``Fd + Fv v`` (Dahl),
        ``sigma0 z + sigma1 z' + Fv v`` (LuGre)."""
        if self.name == "dahl":
            return x + self.Fv * v
        return self.sigma0 * x + self.sigma1 * rate + self.Fv * v

    def force(self, v: float, x: float) -> float:
        """The friction force of a smooth law (Dahl, LuGre) at velocity ``v`` and state ``x``."""
        return self.state_force(v, x, self.state_rate(v, x))

    def partials(self, v: float, x: float) -> tuple[float, float, float, float]:
        """``(d rate/dv, d rate/dx, dF/dv, dF/dx)`` of a smooth law (``d|v|/dv = sgn v``,
        0 at ``v = 0``): the Jacobian of the dynamic-friction ODE."""
        sg = math.copysign(1.0, v) if v != 0.0 else 0.0
        if self.name == "dahl":
            dr_dv = self.sigma0 * (1.0 - sg * x / self.Fc)
            dr_dx = -self.sigma0 * abs(v) / self.Fc
            return dr_dv, dr_dx, self.Fv, 1.0
        g = self.g(v)
        dg = stribeck_curve_slope(v, Fc=self.Fc, Fs=self.Fs, vs=self.vs)
        dr_dv = 1.0 - self.sigma0 * x * (sg / g - abs(v) * dg / g**2)
        dr_dx = -self.sigma0 * abs(v) / g
        return dr_dv, dr_dx, self.sigma1 * dr_dv + self.Fv, self.sigma0 + self.sigma1 * dr_dx

    def state_scale(self) -> float:
        """The friction state's natural size: ``Fc`` (Dahl's ``Fd``), ``Fs / sigma0`` (LuGre's ``z``)."""
        if self.name == "dahl":
            return self.Fc
        return max(self.Fs, 1e-300) / self.sigma0
