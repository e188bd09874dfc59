"""The numeric twin's digital control law: what every generated controller must compute.

Built from a :func:`symdesign.twin.design.numeric_design` result, independently of the code
generator, it is the reference the generated Python and C controllers are compared
with, sample by sample.

Outer loop, once per sample ``T`` (deadbeat; pole placement passes ``r`` through)::

    c_k = sum_i N1_i r_{k-i} - sum_i N2_i y_{k-i} - sum_{i>=1} Dc_i c_{k-i}
    c_k = clamp(c_k, c_max)          (the clamped value is what the history keeps)

Inner loop, once per inner sample ``Ti`` (forward-Euler integral)::

    rv = c                      (velocity loop)     rv = Pp (c - q)   (position loop)
    u* = w - K v                (velocity loop)     u* = w - K1 v - K2 q
    u* = w - sum_i K_i x_i      (a described plant: K over its feedback states x, in order)
    u  = clamp(u*, u_max)
    w += Ti Pv (rv - v)   unless u* is saturated and rv - v would drive it further
                           (conditional integration: the anti-windup)

With ``[compensation]`` on, the inner loop also compensates friction
(docs/compensation.md), written here independently of :mod:`symdesign.codegen.printing`::

    x     = rv (reference feedforward) or v (measured; no feedforward while |v| < deadzone)
            or v_ref((j + lead) Ti) (trajectory: the reference's own velocity, r in the
            velocity loop, dr/dt in the position loop, j the inner samples since reset)
    u*   += Fc_hat shape(x)       shape: sgn, or tanh(lam x); Fc_hat = Fc unless adaptive
    u*   += d_hat                 disturbance observer: d_hat = p - (beta J / Ti) v
    p    <- p + beta (u - Fv v - d_hat),  beta = 1 - exp(-L Ti)    after the clamp
    adaptive, first, while v and the previous v have one sign:
    F    =  sgn(v) (u_prev - Fv (v + v_prev)/2 - J (v - v_prev)/Ti)   friction the model implies
    Fc_hat <- max(0, Fc_hat + Ti gamma (F - Fc_hat))

Examples
--------
>>> law = TwinLaw(N1=[2.0], N2=[1.0, 0.5], Dc=[1.0, 0.25], K=[0.3], Pv=50.0, Pp=None,
...               Ti=0.001)
>>> law.outer_step(1.0, 0.0), law.outer_step(1.0, 0.2)
(2.0, 1.3)
"""

from __future__ import annotations

import math
from collections import deque
from collections.abc import Callable, Sequence
from typing import Any

from symdesign.config import Config

__all__ = ["TwinLaw", "twin_law", "FrictionCompensation", "reference_velocity"]


def _clamp(x: float, limit: float | None) -> float:
    if limit is None:
        return x
    return min(max(x, -limit), limit)


class TwinLaw:
    """The two-rate controller of one design, in plain Python floats.

    It satisfies the :class:`~symdesign.sim.controller.Controller` protocol, so the
    simulator runs it as it runs a generated controller: ``loop`` is ``"position"`` when
    ``Pp`` is given, ``T = inner_ratio Ti`` unless given.

    ``states`` (a described plant's feedback states, ``K`` in their order) makes
    :meth:`inner_step` take them after ``c``, as the generated code does
    (``inner_step(c, q, v, q_l, v_l)``), and is then the protocol's ``states`` fact;
    without it the law is the rigid axis's ``inner_step(c, q, v)``.

    Examples
    --------
    >>> law = TwinLaw(N1=[1.0], N2=[0.0], Dc=[1.0], K=[1.0, 0.5, 2.0, 0.25], Pv=10.0, Pp=4.0,
    ...               Ti=0.001, states=("q", "v", "q_l", "v_l"))
    >>> law.states, law.inner_step(0.0, 1.0, 0.0, 0.0, 0.0)
    (('q', 'v', 'q_l', 'v_l'), -1.0)
    """

    def __init__(self, *, N1: Sequence[float], N2: Sequence[float], Dc: Sequence[float],
                 K: Sequence[float], Pv: float, Pp: float | None, Ti: float,
                 u_max: float | None = None, c_max: float | None = None,
                 compensation: FrictionCompensation | None = None,
                 T: float | None = None, inner_ratio: int = 1, states: Sequence[str] = ()):
        if abs(Dc[0] - 1.0) > 1e-12:
            raise ValueError(f"Dc(0) must be 1, got {Dc[0]}")
        self.N1, self.N2, self.Dc = list(N1), list(N2), list(Dc)
        self.K, self.Pv, self.Pp, self.Ti = list(K), Pv, Pp, Ti
        self.loop = "velocity" if Pp is None else "position"
        # What inner_step takes after c, and which of them each gain multiplies.
        measured = tuple(states) or ("q", "v")
        on = tuple(states) or (("v",) if Pp is None else ("v", "q"))
        if len(on) != len(self.K) or "v" not in measured or (Pp is not None and "q" not in measured):
            raise ValueError(f"{len(self.K)} gains K for the states {', '.join(on)}: give one gain per "
                             "state, and the states v (and q in the position loop)")
        if states:
            self.states = tuple(states)
        self._arity = len(measured)
        self._q = measured.index("q") if "q" in measured else None
        self._v = measured.index("v")
        self._gains = [(k, measured.index(x)) for k, x in zip(self.K, on)]
        self.inner_ratio = inner_ratio
        self.T = Ti * inner_ratio if T is None else T
        self.u_max, self.c_max = u_max, c_max
        self.compensation = compensation
        self.reset()

    def reset(self) -> None:
        """Zero every state: past references, outputs, commands and the integrator."""
        self.r = deque([0.0] * len(self.N1), maxlen=len(self.N1))
        self.y = deque([0.0] * len(self.N2), maxlen=len(self.N2))
        self.c = deque([0.0] * max(len(self.Dc) - 1, 1), maxlen=max(len(self.Dc) - 1, 1))
        self.w = 0.0
        if self.compensation is not None:
            self.compensation.reset()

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

    def inner_step(self, c: float, *measured: float) -> float:
        """One inner sample: command and the measured states in (``q, v`` for the rigid
        axis, else ``states``), motor force out."""
        if len(measured) != self._arity:
            raise TypeError(f"inner_step takes c and {self._arity} states, got {len(measured)}")
        v = measured[self._v]
        rv = c if self.Pp is None else self.Pp * (c - measured[self._q])
        u_star = self.w
        for k, i in self._gains:
            u_star -= k * measured[i]
        comp = self.compensation
        if comp is not None:
            u_star += comp.force(rv, v)
        u = _clamp(u_star, self.u_max)
        e = rv - v
        winding = self.u_max is not None and ((u_star > self.u_max and e > 0)
                                              or (u_star < -self.u_max and e < 0))
        if not winding:
            self.w += self.Ti * self.Pv * e
        if comp is not None:
            comp.observe(u, v)
        return u


class FrictionCompensation:
    """The inner loop's friction compensation (feedforward, observer, adaptive estimate).

    Call :meth:`force` before the clamp and :meth:`observe` with the applied force, once
    per inner sample.
    """

    def __init__(self, *, feedforward: str, shape: str, estimator: str, Fc: float, Fv: float,
                 J: float, lam: float, Ti: float, deadzone: float | None = None,
                 observer_bandwidth: float | None = None, adaptation_gain: float | None = None,
                 reference_velocity: Callable[[float], float] | None = None, lead: int = 0):
        self.feedforward, self.shape, self.estimator = feedforward, shape, estimator
        # The trajectory feedforward: v_ref(t), read at t = (samples since reset + lead) Ti.
        self.reference_velocity, self.lead = reference_velocity, lead
        self.Fc0, self.Fv, self.J, self.lam, self.Ti = Fc, Fv, J, lam, Ti
        self.deadzone, self.gamma = deadzone, adaptation_gain
        if estimator == "observer":
            self.beta = 1.0 - math.exp(-observer_bandwidth * Ti)
        self.reset()

    def reset(self) -> None:
        """The adaptive estimate back to the design's ``Fc``; the observer to zero."""
        self.Fc_hat = self.Fc0
        self.p = 0.0
        self.v_prev = 0.0
        self.u_prev = 0.0
        self._s = 0.0
        self._d = 0.0
        self.samples = 0

    def _shape(self, x: float) -> float:
        if self.shape == "tanh":
            return math.tanh(self.lam * x)
        return 0.0 if x == 0 else math.copysign(1.0, x)

    def force(self, rv: float, v: float) -> float:
        """The force added to ``u*`` at this sample (after the adaptive estimate's step)."""
        if self.estimator == "adaptive" and self.v_prev * v > 0.0:
            implied = math.copysign(1.0, v) * (self.u_prev - self.Fv * (v + self.v_prev) / 2.0
                                               - self.J * (v - self.v_prev) / self.Ti)
            self.Fc_hat = max(0.0, self.Fc_hat + self.Ti * self.gamma * (implied - self.Fc_hat))
        extra = 0.0
        self._s = 0.0
        if self.feedforward == "reference":
            self._s = self._shape(rv)
        elif self.feedforward == "measured" and abs(v) >= self.deadzone:
            self._s = self._shape(v)
        elif self.feedforward == "trajectory":
            self._s = self._shape(self.reference_velocity((self.samples + self.lead) * self.Ti))
        if self.feedforward != "none":
            extra += self.Fc_hat * self._s
        if self.estimator == "observer":
            self._d = self.p - self.beta * self.J / self.Ti * v
            extra += self._d
        return extra

    def observe(self, u: float, v: float) -> None:
        """The observer's step, and the adaptive estimate's memory, from the applied force ``u``."""
        if self.estimator == "observer":
            self.p += self.beta * (u - self.Fv * v - self._d)
        self.v_prev, self.u_prev = v, u
        self.samples += 1


def twin_law(cfg: Config, numeric: dict[str, Any]) -> TwinLaw:
    """The :class:`TwinLaw` of ``cfg`` from the twin's design ``numeric`` (its ``"states"``, a
    described plant's feedback states, when it has them)."""
    deadbeat = numeric["N1"] is not None
    return TwinLaw(
        N1=numeric["N1"] if deadbeat else [1.0],
        N2=numeric["N2"] if deadbeat else [0.0],
        Dc=numeric["Dc"] if deadbeat else [1.0],
        K=numeric["K"], Pv=numeric["Pv"], Pp=numeric["Pp"], Ti=cfg.design.inner_period,
        u_max=cfg.limits.u_max, c_max=cfg.limits.c_max, compensation=_compensation(cfg),
        T=cfg.design.sample_time, inner_ratio=cfg.design.inner_ratio,
        states=tuple(numeric.get("states", ())))


def _compensation(cfg: Config) -> FrictionCompensation | None:
    comp = cfg.compensation
    if not comp.enabled:
        return None
    return FrictionCompensation(
        feedforward=comp.feedforward, shape=comp.shape, estimator=comp.estimator,
        Fc=cfg.plant.Fc, Fv=cfg.plant.Fv, J=cfg.plant.J, lam=cfg.design.lam,
        Ti=cfg.design.inner_period, deadzone=comp.deadzone,
        observer_bandwidth=comp.observer_bandwidth, adaptation_gain=comp.adaptation_gain,
        reference_velocity=reference_velocity(cfg) if comp.feedforward == "trajectory" else None,
        lead=comp.lead or 0)


def reference_velocity(cfg: Config) -> Callable[[float], float]:
    """The reference motion's velocity ``v_ref(t)``: ``r(t)`` in the velocity loop, ``dr/dt``
    in the position loop (step ``A``: ``A``, or 0 after ``t = 0``; ramp ``A t``: ``A t`` or
    ``A``; sine ``A sin(omega t)``: itself or ``A omega cos(omega t)``).

    Examples
    --------
    >>> from symdesign.config import config_from_dict
    >>> cfg = config_from_dict({"plant": {"J": 0.0023, "Fc": 0.28, "Fv": 0.0176},
    ...     "design": {"loop": "position"}, "reference": {"kind": "sine", "amplitude": 3.0}})
    >>> reference_velocity(cfg)(0.0)
    6.0
    """
    ref, velocity = cfg.reference, cfg.design.loop == "velocity"
    A, w = ref.amplitude, ref.omega
    if ref.kind == "step":
        return (lambda t: A) if velocity else (lambda t: 0.0)
    if ref.kind == "ramp":
        return (lambda t: A * t) if velocity else (lambda t: A)
    if velocity:
        return lambda t: A * math.sin(w * t)
    return lambda t: A * w * math.cos(w * t)
