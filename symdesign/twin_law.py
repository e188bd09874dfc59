"""The numeric twin's digital control law: what every generated controller must compute.

Built from a :func:`symdesign.twin.numeric_design` result, independently of the code
generator, it is the reference the generated Python and C controllers are compared
with, sample by sample.

Outer loop, once per sample ``T`` (deadbeat; pole placement passes ``r`` through)::

    c_k = sum_i N1_i r_{k-i} - sum_i N2_i y_{k-i} - sum_{i>=1} Dc_i c_{k-i}
    c_k = clamp(c_k, c_max)          (the clamped value is what the history keeps)

Inner loop, once per inner sample ``Ti`` (forward-Euler integral)::

    rv = c                      (velocity loop)     rv = Pp (c - q)   (position loop)
    u* = w - K v                (velocity loop)     u* = w - K1 v - K2 q
    u  = clamp(u*, u_max)
    w += Ti Pv (rv - v)   unless u* is saturated and rv - v would drive it further
                           (conditional integration: the anti-windup)

Examples
--------
>>> law = TwinLaw(N1=[2.0], N2=[1.0, 0.5], Dc=[1.0, 0.25], K=[0.3], Pv=50.0, Pp=None,
...               Ti=0.001)
>>> law.outer_step(1.0, 0.0), law.outer_step(1.0, 0.2)
(2.0, 1.3)
"""

from __future__ import annotations

from collections import deque
from collections.abc import Sequence
from typing import Any

from .config import Config

__all__ = ["TwinLaw", "twin_law"]


def _clamp(x: float, limit: float | None) -> float:
    if limit is None:
        return x
    return min(max(x, -limit), limit)


class TwinLaw:
    """The two-rate controller of one design, in plain Python floats."""

    def __init__(self, *, N1: Sequence[float], N2: Sequence[float], Dc: Sequence[float],
                 K: Sequence[float], Pv: float, Pp: float | None, Ti: float,
                 u_max: float | None = None, c_max: float | None = None):
        if abs(Dc[0] - 1.0) > 1e-12:
            raise ValueError(f"Dc(0) must be 1, got {Dc[0]}")
        self.N1, self.N2, self.Dc = list(N1), list(N2), list(Dc)
        self.K, self.Pv, self.Pp, self.Ti = list(K), Pv, Pp, Ti
        self.u_max, self.c_max = u_max, c_max
        self.reset()

    def reset(self) -> None:
        """Zero every state: past references, outputs, commands and the integrator."""
        self.r = deque([0.0] * len(self.N1), maxlen=len(self.N1))
        self.y = deque([0.0] * len(self.N2), maxlen=len(self.N2))
        self.c = deque([0.0] * max(len(self.Dc) - 1, 1), maxlen=max(len(self.Dc) - 1, 1))
        self.w = 0.0

    def outer_step(self, r: float, y: float) -> float:
        """One outer sample: reference and sampled output in, command out."""
        self.r.appendleft(r)
        self.y.appendleft(y)
        acc = sum(n * x for n, x in zip(self.N1, self.r))
        acc -= sum(n * x for n, x in zip(self.N2, self.y))
        acc -= sum(d * x for d, x in zip(self.Dc[1:], self.c))
        c = _clamp(acc, self.c_max)
        if len(self.Dc) > 1:
            self.c.appendleft(c)
        return c

    def inner_step(self, c: float, q: float, v: float) -> float:
        """One inner sample: command, position and velocity in, motor force out."""
        if self.Pp is None:
            rv = c
            u_star = self.w - self.K[0] * v
        else:
            rv = self.Pp * (c - q)
            u_star = self.w - self.K[0] * v - self.K[1] * q
        u = _clamp(u_star, self.u_max)
        e = rv - v
        winding = self.u_max is not None and ((u_star > self.u_max and e > 0)
                                              or (u_star < -self.u_max and e < 0))
        if not winding:
            self.w += self.Ti * self.Pv * e
        return u


def twin_law(cfg: Config, numeric: dict[str, Any]) -> TwinLaw:
    """The :class:`TwinLaw` of ``cfg`` from the twin's design ``numeric``."""
    deadbeat = numeric["N1"] is not None
    return TwinLaw(
        N1=numeric["N1"] if deadbeat else [1.0],
        N2=numeric["N2"] if deadbeat else [0.0],
        Dc=numeric["Dc"] if deadbeat else [1.0],
        K=numeric["K"], Pv=numeric["Pv"], Pp=numeric["Pp"], Ti=cfg.design.inner_period,
        u_max=cfg.limits.u_max, c_max=cfg.limits.c_max)
