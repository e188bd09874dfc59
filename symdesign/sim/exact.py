"""Sampled-data simulation with exact Coulomb stick–slip (docs/method.md §1).

The plant is the true one, ``J q'' = u + d - Fc sgn(v) - Fv v``, with real sticking:
at ``v = 0`` the body stays at rest while ``|u + d| <= Fc`` and starts to slip, in the
direction of ``u + d``, when that force exceeds ``Fc``.  In each friction mode (slip
forward, slip backward, stick) the plant with its linear controllers and signal
generators is a linear system ``z' = M z`` in the augmented state

``z = (q, v, w, c, u, sin Wt, cos Wt, 1)``

(``w`` the continuous inner integrator, ``c`` the held outer command, ``u`` the held
motor force of a digital inner loop, the sinusoidal disturbance's oscillator, and a
constant for the affine terms), so between events the motion is ``z(t) = e^{Mt} z0``
— exact, with no step-size error.  Mode switches are located as roots of those exact
solutions: ``v(t) = 0`` while slipping, ``|u + d| = Fc`` while sticking.  There is no
smoothing band and no chattering at zero velocity.

The outer controller is a generated module's ``Controller`` (or any object with
``outer_step``/``inner_step``/``reset``) driven every ``T`` with zero-order hold; the
inner loop is either continuous, as in the thesis (``w' = Pv (rv - v)``,
``u = w - K v [- K2 q]``), or the controller's own digital ``inner_step`` at ``Ti``.

Examples
--------
>>> from symdesign.config import config_from_dict
>>> cfg = config_from_dict({"plant": {"J": 0.0023, "Fc": 0.28, "Fv": 0.0176},
...                         "design": {"loop": "velocity", "Pv": 50.975}})
>>> class Hold:                                    # a constant force of 0.2 N < Fc
...     def reset(self): pass
...     def outer_step(self, r, y): return 0.0
...     def inner_step(self, c, q, v): return 0.2
>>> tr = simulate(cfg, Hold(), Scenario(duration=0.05, inner="digital"))
>>> float(abs(tr.v).max()), set(tr.mode.tolist())      # it never moves
(0.0, {0})
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any, Protocol

import numpy as np
import scipy.linalg
from scipy.optimize import brentq

from symdesign.config import Config
from symdesign.errors import SymdesignError
from symdesign.sim.trajectory import SLIP_BACKWARD, SLIP_FORWARD, STICK, Trajectory

__all__ = ["Scenario", "SimulationError", "simulate", "reference_function", "DISTURBANCES",
           "STEP_DISTURBANCE", "SINE_DISTURBANCE", "Gains"]

DISTURBANCES = ("none", "step", "sine")
#: The step disturbance opposes positive motion (docs/method.md §1): ``d = -1``.
STEP_DISTURBANCE = -1.0
#: The sinusoidal disturbance ``0.5 sin(2 pi 0.5 t)``: (amplitude, frequency in Hz).
SINE_DISTURBANCE = (0.5, 0.5)

Q, V, W, C, U, S1, S2, ONE = range(8)
_N = 8
#: Points per dense step at which the friction mode's condition is checked.
_SCAN = 8
_MAX_EVENTS_PER_SECOND = 100_000


class SimulationError(SymdesignError):
    """The simulation cannot go on (a controller returned NaN, bad scenario values)."""


class Controller(Protocol):
    def reset(self) -> None: ...
    def outer_step(self, r: float, y: float) -> float: ...
    def inner_step(self, c: float, q: float, v: float) -> float: ...


@dataclass(frozen=True)
class Gains:
    """The inner-loop gains a continuous inner loop uses: ``K`` (``[K]`` or ``[K1, K2]``),
    ``Pv`` and ``Pp`` (position loop)."""

    K: tuple[float, ...]
    Pv: float
    Pp: float | None = None

    @classmethod
    def of(cls, controller: Any) -> Gains:
        """The gains of a generated ``Controller`` (its ``K_0``, ``K_1``, ``Pv``, ``Pp``)."""
        K = [float(controller.K_0)]
        if hasattr(controller, "K_1"):
            K.append(float(controller.K_1))
        return cls(K=tuple(K), Pv=float(controller.Pv), Pp=getattr(controller, "Pp", None))


@dataclass(frozen=True)
class Scenario:
    """What to simulate: disturbance, duration, inner loop kind and output resolution."""

    disturbance: str = "none"
    duration: float = 1.0
    inner: str = "continuous"
    #: Dense points per outer sample (at least; a multiple of the inner ratio).
    resolution: int = 40

    def __post_init__(self):
        if self.disturbance not in DISTURBANCES:
            raise SimulationError(f"disturbance {self.disturbance!r} is not one of "
                                  + ", ".join(DISTURBANCES))
        if not (self.duration > 0 and math.isfinite(self.duration)):
            raise SimulationError(f"duration {self.duration!r} must be a positive number of seconds")
        if self.inner not in ("continuous", "digital"):
            raise SimulationError(f"inner loop {self.inner!r} is not 'continuous' or 'digital'")


def reference_function(cfg: Config) -> Callable[[float], float]:
    """``r(t)`` of the configuration's reference (step ``A``, ramp ``A t``, sine ``A sin(w t)``)."""
    ref = cfg.reference
    A, w = ref.amplitude, ref.omega
    if ref.kind == "step":
        return lambda t: A
    if ref.kind == "ramp":
        return lambda t: A * t
    return lambda t: A * math.sin(w * t)


def _mode_matrices(cfg: Config, scenario: Scenario, gains: Gains | None) -> dict[int, np.ndarray]:
    """``M`` of each friction mode, with the applied-force row ``f`` (``u + d = f z``)."""
    J, Fc, Fv = cfg.plant.J, cfg.plant.Fc, cfg.plant.Fv
    position = cfg.design.loop == "position"
    omega_d = 2 * math.pi * SINE_DISTURBANCE[1]
    force = np.zeros(_N)                      # u + d as a row over z
    if scenario.inner == "continuous":
        K1 = gains.K[0]
        K2 = gains.K[1] if position else 0.0
        force[W], force[V], force[Q] = 1.0, -K1, -K2
    else:
        force[U] = 1.0
    if scenario.disturbance == "step":
        force[ONE] += STEP_DISTURBANCE
    elif scenario.disturbance == "sine":
        force[S1] += SINE_DISTURBANCE[0]
    out = {}
    for mode in (SLIP_FORWARD, SLIP_BACKWARD, STICK):
        M = np.zeros((_N, _N))
        if mode != STICK:
            M[Q, V] = 1.0
            M[V] = force / J
            M[V, V] -= Fv / J
            M[V, ONE] -= mode * Fc / J
        if scenario.inner == "continuous":
            # w' = Pv (rv - v), rv = c or Pp (c - q); in stick v = 0 (M[W, V] is harmless).
            M[W, V] = -gains.Pv
            if position:
                M[W, C] = gains.Pv * gains.Pp
                M[W, Q] = -gains.Pv * gains.Pp
            else:
                M[W, C] = gains.Pv
        M[S1, S2] = omega_d
        M[S2, S1] = -omega_d
        out[mode] = M
    out["force"] = force
    return out


def _timing(cfg: Config, scenario: Scenario) -> tuple[float, int, int, float, int]:
    """``T``, the inner ratio, dense points per inner step, the dense step ``h`` and the
    number of samples of a run (shared with :mod:`symdesign.sim.ode`)."""
    T = cfg.design.sample_time
    ratio = cfg.design.inner_ratio
    per_inner = max(1, math.ceil(scenario.resolution / ratio))
    return T, ratio, per_inner, T / (ratio * per_inner), int(math.floor(scenario.duration / T + 1e-9))


def _finite(value: float, what: str, k: int, T: float) -> float:
    """``value``, or :class:`SimulationError` naming the controller call and sample when it
    is not finite."""
    if not math.isfinite(value):
        raise SimulationError(f"the controller's {what} returned {value!r} at sample k={k} "
                              f"(t={k * T:.6g} s); the simulation stopped there")
    return value


def _start(controller: Controller, size: int = _N):
    """The augmented state (``size`` entries) at ``t = 0``, after resetting ``controller``,
    and empty dense, sample and event records (shared with :mod:`symdesign.sim.ode`)."""
    z = np.zeros(size)
    z[S2], z[ONE] = 1.0, 1.0                   # sin(0) = 0, cos(0) = 1
    controller.reset()
    rec: dict[str, list[float]] = {k: [] for k in ("t", "q", "v", "c", "u", "d", "fr", "mode")}
    smp: dict[str, list[float]] = {k: [] for k in ("t", "r", "y", "c", "u", "q", "v")}
    events: list[tuple[float, int, int]] = []
    return z, rec, smp, events


def simulate(cfg: Config, controller: Controller, scenario: Scenario = Scenario(), *,
             gains: Gains | None = None) -> Trajectory:
    """Simulate ``controller`` on the true plant of ``cfg`` for ``scenario``.

    Parameters
    ----------
    cfg
        Plant, loop, sample times and reference.
    controller
        An object with ``reset()``, ``outer_step(r, y)`` and ``inner_step(c, q, v)``
        (a generated ``Controller``).  ``inner_step`` is only called with
        ``scenario.inner == "digital"``.
    scenario
        Disturbance, duration, inner loop kind.
    gains
        The continuous inner loop's gains; default: the controller's own constants
        (:meth:`Gains.of`).

    ``cfg.plant.model`` other than ``"coulomb"`` (Stribeck, Dahl, LuGre) is simulated
    by :func:`symdesign.sim.ode.simulate_dynamic`, with the same result type.

    Raises
    ------
    SimulationError
        When the controller returns a non-finite value (the sample is named).
    """
    if scenario.inner == "continuous" and gains is None:
        gains = Gains.of(controller)
    if cfg.plant.model != "coulomb":           # Stribeck, Dahl, LuGre: nonlinear ODE path
        from symdesign.sim.ode import simulate_dynamic
        return simulate_dynamic(cfg, controller, scenario, gains=gains)
    T, ratio, per_inner, h, n_samples = _timing(cfg, scenario)
    mats = _mode_matrices(cfg, scenario, gains)
    force = mats.pop("force")
    Fc = cfg.plant.Fc
    linear = Fc == 0.0
    step_maps = {m: scipy.linalg.expm(M * h) for m, M in mats.items()}
    r_of = reference_function(cfg)
    position = cfg.design.loop == "position"
    y_index = Q if position else V
    z, rec, smp, events = _start(controller)

    def applied(zz):
        return float(force @ zz)

    def motor(zz):
        return float(force @ zz - _disturbance(zz))

    def _disturbance(zz):
        d = 0.0
        if scenario.disturbance == "step":
            d = STEP_DISTURBANCE * zz[ONE]
        elif scenario.disturbance == "sine":
            d = SINE_DISTURBANCE[0] * zz[S1]
        return float(d)

    def mode_at_rest(zz) -> int:
        F = applied(zz)
        if linear:
            return SLIP_FORWARD
        if abs(F) <= Fc:
            return STICK
        return SLIP_FORWARD if F > 0 else SLIP_BACKWARD

    def record(t, zz, mode):
        F = applied(zz)
        rec["t"].append(t)
        rec["q"].append(float(zz[Q]))
        rec["v"].append(float(zz[V]))
        rec["c"].append(float(zz[C]))
        rec["u"].append(motor(zz))
        rec["d"].append(_disturbance(zz))
        # While sticking, static friction balances the applied force.
        rec["fr"].append(F if mode == STICK else mode * Fc + cfg.plant.Fv * float(zz[V]))
        rec["mode"].append(mode)

    scan_maps = {m: scipy.linalg.expm(M * h / _SCAN) for m, M in mats.items()}

    def violated(zz, mode) -> bool:
        if mode == STICK:
            return abs(applied(zz)) > Fc
        return mode * zz[V] < 0.0

    def crossing(zz, mode) -> Callable[[float], float]:
        M = mats[mode]
        if mode == STICK:
            return lambda s: applied(scipy.linalg.expm(M * s) @ zz) ** 2 - Fc**2
        return lambda s: float((scipy.linalg.expm(M * s) @ zz)[V])

    def locate(f, span: float) -> float:
        """First root of ``f`` in ``(0, span]``; ``f(0) = 0`` (a mode just entered at its
        boundary) is divided out, ``f(s)/s``, so the root at the start is not found again."""
        g = f
        if f(0.0) == 0.0:
            g = lambda s: f(s) / s  # noqa: E731
            lo = 1e-9 * span
        else:
            lo = 0.0
        if g(lo) * g(span) > 0:
            return span
        return brentq(g, lo, span, xtol=1e-15 * T, rtol=4 * np.finfo(float).eps)

    def advance(zz, mode, dt, t0):
        """Propagate over ``dt`` (one dense step or less), locating mode switches.

        The step is scanned at ``_SCAN`` points so that a switch and its reversal within
        one step are both seen; the first one is located by root finding on the exact
        solution.
        """
        remaining, t = dt, t0
        while remaining > 1e-12 * T:
            if linear:
                Phi = step_maps[mode] if remaining == h else scipy.linalg.expm(mats[mode] * remaining)
                return Phi @ zz, mode, t + remaining
            sub = remaining / _SCAN
            Phi = scan_maps[mode] if remaining == h else scipy.linalg.expm(mats[mode] * sub)
            prev, hit = zz, None
            for j in range(_SCAN):
                nxt = Phi @ prev
                if violated(nxt, mode):
                    hit = j
                    break
                prev = nxt
            if hit is None:
                if mode == STICK:
                    prev[V] = 0.0
                return prev, mode, t + remaining
            tau = locate(crossing(prev, mode), sub)
            zz = scipy.linalg.expm(mats[mode] * tau) @ prev
            zz[V] = 0.0
            elapsed = hit * sub + tau
            if mode == STICK:
                F = applied(zz)
                new = SLIP_FORWARD if F > 0 else SLIP_BACKWARD
            else:
                new = mode_at_rest(zz)
            t += elapsed
            remaining -= elapsed
            events.append((t, mode, new))
            record(t, zz, new)
            if len(events) > _MAX_EVENTS_PER_SECOND * (t0 + dt + T):
                raise SimulationError(f"more than {_MAX_EVENTS_PER_SECOND} friction-mode switches "
                                      f"per second by t={t:.6g} s: the loop chatters at zero velocity")
            mode = new
        return zz, mode, t

    mode = STICK if not linear else SLIP_FORWARD
    for k in range(n_samples + 1):
        t = k * T
        r = r_of(t)
        y = float(z[y_index])
        c = _finite(float(controller.outer_step(r, y)), "outer_step", k, T)
        z[C] = c
        for i in range(ratio):
            if scenario.inner == "digital":
                z[U] = _finite(float(controller.inner_step(c, float(z[Q]), float(z[V]))),
                               "inner_step", k, T)
            if mode == STICK:                  # a jump of the applied force may break it loose
                new = mode_at_rest(z)
                if new != mode:
                    events.append((t + i * per_inner * h, mode, new))
                    mode = new
            if i == 0:
                for key, val in (("t", t), ("r", r), ("y", y), ("c", c), ("u", motor(z)),
                                 ("q", float(z[Q])), ("v", float(z[V]))):
                    smp[key].append(val)
                record(t, z, mode)
                if k == n_samples:
                    break
            for j in range(per_inner):
                z, mode, t_end = advance(z, mode, h, t + (i * per_inner + j) * h)
                if not (i == ratio - 1 and j == per_inner - 1):
                    record(t_end, z, mode)

    return _trajectory(cfg, scenario, rec, smp, events, r_of, h, n_samples)


def _trajectory(cfg: Config, scenario: Scenario, rec, smp, events, r_of, h: float, n_samples: int,
                **info: Any) -> Trajectory:
    """The :class:`Trajectory` of the records a run filled (shared with
    :mod:`symdesign.sim.ode`, which adds its ``info``)."""
    T = cfg.design.sample_time
    tt = np.array(rec["t"])
    rr = np.array([r_of(x) for x in tt])
    qq, vv = np.array(rec["q"]), np.array(rec["v"])
    return Trajectory(
        loop=cfg.design.loop, T=T, t=tt, r=rr, y=qq if cfg.design.loop == "position" else vv,
        c=np.array(rec["c"]), u=np.array(rec["u"]), q=qq, v=vv, d=np.array(rec["d"]),
        friction=np.array(rec["fr"]), mode=np.array(rec["mode"], dtype=int),
        tk=np.array(smp["t"]), rk=np.array(smp["r"]), yk=np.array(smp["y"]),
        ck=np.array(smp["c"]), uk=np.array(smp["u"]), qk=np.array(smp["q"]),
        vk=np.array(smp["v"]), events=events,
        info={"inner": scenario.inner, "disturbance": scenario.disturbance,
              "dense_step": h, "duration": n_samples * T, **info},
    )
