"""Numeric friction laws of the true plant beyond Coulomb: Stribeck, Dahl and LuGre.

``J q'' = u + d - F`` with, by ``[plant] model``:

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

Examples
--------
>>> round(stribeck_curve(0.0, Fc=0.28, Fs=0.35, vs=0.01), 6)
0.35
>>> round(stribeck_curve(0.05, Fc=0.28, Fs=0.35, vs=0.01), 6)    # far above vs: ~Fc
0.28
>>> lugre_steady_force(0.05, Fc=0.28, Fs=0.28, vs=0.01, Fv=0.0176) == 0.28 + 0.0176 * 0.05
True
>>> lugre_bristle_rate(0.0, 1e-6, Fc=0.28, Fs=0.35, vs=0.01, sigma0=1e5)   # at rest: z holds
0.0
"""

from __future__ import annotations

import math

__all__ = ["stribeck_curve", "stribeck_curve_slope", "lugre_bristle_rate", "lugre_steady_force",
           "dahl_rate"]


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


def lugre_steady_force(v: float, *, Fc: float, Fs: float, vs: float, Fv: float) -> float:
    """LuGre's friction in steady sliding at ``v != 0``: ``g(v) sgn(v) + Fv v``."""
    return math.copysign(stribeck_curve(v, Fc=Fc, Fs=Fs, vs=vs), v) + Fv * v


def dahl_rate(v: float, Fd: float, *, Fc: float, sigma0: float) -> float:
    """Dahl's ``Fd' = sigma0 v (1 - Fd/Fc sgn(v)) = sigma0 (v - |v| Fd / Fc)``."""
    return sigma0 * (v - abs(v) * Fd / Fc)
