"""Sampled-data simulation on Stribeck, Dahl and LuGre plants (``[plant] model``).

These friction laws (:mod:`symdesign.sim.friction_laws`) are nonlinear, so the exact
matrix-exponential path of :mod:`symdesign.sim.exact` does not apply.  Here the same
augmented state ``z = (q, v, w, c, u, sin Wt, cos Wt, 1)`` — extended by the friction
state (Dahl's ``Fd``, LuGre's bristle deflection ``z``) — is integrated with
:func:`scipy.integrate.solve_ivp` over each interval in which the controller's output
is held: one outer sample ``T`` with the continuous inner loop, one inner sample
``Ti`` with the digital one.  The controller, the scenario, the gains and the
returned :class:`~symdesign.sim.trajectory.Trajectory` are those of
:func:`symdesign.sim.exact.simulate`, which calls :func:`simulate_dynamic` for every
model but ``"coulomb"``; so metrics, plots and the command line work unchanged.

- **Stribeck** is hybrid, like the Coulomb simulator: slip forward, slip backward,
  stick.  While slipping, ``DOP853`` (``rtol = 1e-11``) integrates the nonlinear ODE and
  stops at ``v = 0`` (an event, located by root finding on the dense output); at rest
  the body sticks while ``|u + d| <= Fs`` and breaks away when ``|u + d|`` reaches
  ``Fs`` (an event while sticking).  With ``Fs = Fc`` the ODE is Coulomb's linear one
  and the result matches the exact simulator: 2.1e-8 at worst, 1.1e-10 or better in 23
  of 24 scenarios (``examples/friction_accuracy.py``).
- **Dahl** and **LuGre** are smooth ODEs (stiff for large ``sigma0``): integrated by
  ``Radau`` with the analytic Jacobian, ``rtol = 1e-8`` and an absolute tolerance
  scaled to the friction state (``1e-8 Fs / sigma0`` for the bristles).  They have no
  sticking mode: the recorded mode is the sign of ``v`` and each velocity reversal
  (a located ``v = 0`` crossing) is an event.  The friction state starts at 0
  (unloaded bristles), like the plant, which starts at rest.

Examples
--------
>>> from symdesign.config import config_from_dict
>>> cfg = config_from_dict({"plant": {"J": 0.0023, "Fc": 0.28, "Fv": 0.0176,
...                                   "model": "stribeck", "Fs": 0.35, "vs": 0.01},
...                         "design": {"loop": "velocity", "Pv": 50.975}})
>>> from symdesign.sim.exact import Scenario
>>> class Hold:                                  # 0.3 N: above Fc but below Fs
...     def reset(self): pass
...     def outer_step(self, r, y): return 0.0
...     def inner_step(self, c, q, v): return 0.3
>>> tr = simulate_dynamic(cfg, Hold(), Scenario(duration=0.05, inner="digital"))
>>> float(abs(tr.v).max()), set(tr.mode.tolist())    # static friction holds it
(0.0, {0})
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
from scipy.integrate import solve_ivp

from symdesign.config import Config
from symdesign.sim.exact import (
    _MAX_EVENTS_PER_SECOND,
    ONE,
    S1,
    SINE_DISTURBANCE,
    STEP_DISTURBANCE,
    C,
    Gains,
    Q,
    Scenario,
    SimulationError,
    U,
    V,
    _finite,
    _mode_matrices,
    _start,
    _timing,
    _trajectory,
    reference_function,
)
from symdesign.sim.friction_laws import stribeck_curve, stribeck_curve_slope
from symdesign.sim.trajectory import SLIP_BACKWARD, SLIP_FORWARD, STICK, Trajectory

__all__ = ["simulate_dynamic", "STRIBECK_RTOL", "SMOOTH_RTOL"]

#: Relative tolerance of the slipping phases of the Stribeck plant (DOP853).
STRIBECK_RTOL = 1e-11
#: Relative tolerance of the Dahl and LuGre plants (Radau).
SMOOTH_RTOL = 1e-8
#: Index of the friction state (Dahl's ``Fd``, LuGre's ``z``) in the extended state.
X = 8
_N = 9


class _Plant:
    """Right-hand side, Jacobian and friction force of one model in the extended state."""

    def __init__(self, cfg: Config, scenario: Scenario, gains: Gains | None):
        p = cfg.plant
        self.model = p.model
        self.J, self.Fc, self.Fv = p.J, p.Fc, p.Fv
        self.Fs = p.Fs if p.Fs is not None else p.Fc
        self.vs = p.vs if p.vs is not None else 1.0
        self.sigma0 = p.sigma0 or 0.0
        self.sigma1 = p.sigma1 or 0.0
        mats = _mode_matrices(cfg, scenario, gains)
        self.force = np.zeros(_N)
        self.force[:8] = mats["force"]
        # Friction-free linear part: the forward-slip matrix without its friction terms.
        free = mats[SLIP_FORWARD].copy()
        free[V, ONE] += self.Fc / self.J
        free[V, V] += self.Fv / self.J
        self.free = np.zeros((_N, _N))
        self.free[:8, :8] = free
        self.stick = np.zeros((_N, _N))
        self.stick[:8, :8] = mats[STICK]

    def g(self, v: float) -> float:
        return stribeck_curve(v, Fc=self.Fc, Fs=self.Fs, vs=self.vs)

    def applied(self, z: np.ndarray) -> float:
        return float(self.force @ z)

    # -- Stribeck, one mode at a time
    def stribeck_rhs(self, mode: int):
        if mode == STICK:
            M = self.stick
            return lambda t, z: M @ z
        M = self.free

        def rhs(t, z):
            dz = M @ z
            dz[V] -= (mode * self.g(z[V]) + self.Fv * z[V]) / self.J
            return dz
        return rhs

    # -- Dahl and LuGre
    def smooth_rhs(self, t, z):
        dz = self.free @ z
        v, x = z[V], z[X]
        if self.model == "dahl":
            rate = self.sigma0 * (v - abs(v) * x / self.Fc)
            fr = x + self.Fv * v
        else:
            rate = v - self.sigma0 * abs(v) * x / self.g(v)
            fr = self.sigma0 * x + self.sigma1 * rate + self.Fv * v
        dz[X] = rate
        dz[V] -= fr / self.J
        return dz

    def smooth_jac(self, t, z):
        Jm = self.free.copy()
        v, x = z[V], z[X]
        sg = math.copysign(1.0, v) if v != 0.0 else 0.0
        if self.model == "dahl":
            dr_dv = self.sigma0 * (1.0 - sg * x / self.Fc)
            dr_dx = -self.sigma0 * abs(v) / self.Fc
            Jm[X, V], Jm[X, X] = dr_dv, dr_dx
            Jm[V, X] -= 1.0 / self.J
            Jm[V, V] -= self.Fv / self.J
            return Jm
        g = self.g(v)
        dg = stribeck_curve_slope(v, Fc=self.Fc, Fs=self.Fs, vs=self.vs)
        dr_dv = 1.0 - self.sigma0 * x * (sg / g - abs(v) * dg / g**2)
        dr_dx = -self.sigma0 * abs(v) / g
        Jm[X, V], Jm[X, X] = dr_dv, dr_dx
        Jm[V, V] -= (self.sigma1 * dr_dv + self.Fv) / self.J
        Jm[V, X] -= (self.sigma0 + self.sigma1 * dr_dx) / self.J
        return Jm

    def friction(self, z: np.ndarray, mode: int) -> float:
        """The friction force ``F`` at state ``z`` (in stick: the applied force it balances)."""
        v, x = float(z[V]), float(z[X])
        if self.model == "stribeck":
            if mode == STICK:
                return self.applied(z)
            return mode * self.g(v) + self.Fv * v
        if self.model == "dahl":
            return x + self.Fv * v
        rate = v - self.sigma0 * abs(v) * x / self.g(v)
        return self.sigma0 * x + self.sigma1 * rate + self.Fv * v


def simulate_dynamic(cfg: Config, controller: Any, scenario: Scenario | None = None, *,
                     gains: Gains | None = None) -> Trajectory:
    """Simulate ``controller`` on the Stribeck, Dahl or LuGre plant of ``cfg``.

    Same arguments and result as :func:`symdesign.sim.exact.simulate`.

    Raises
    ------
    SimulationError
        A controller output is not finite, the integrator fails, or the loop chatters.
    """
    scenario = Scenario() if scenario is None else scenario
    if cfg.plant.model not in ("stribeck", "dahl", "lugre"):
        raise SimulationError(f"plant.model = {cfg.plant.model!r} is not simulated here; "
                              "use symdesign.sim.exact.simulate")
    if scenario.inner == "continuous" and gains is None:
        gains = Gains.of(controller)
    plant = _Plant(cfg, scenario, gains)
    hybrid = plant.model == "stribeck"
    T, ratio, per_inner, h, n_samples = _timing(cfg, scenario)
    # The controller's output is held over T (continuous inner loop) or Ti (digital).
    holds = ratio if scenario.inner == "digital" else 1
    per_hold = ratio * per_inner // holds
    r_of = reference_function(cfg)
    position = cfg.design.loop == "position"
    y_index = Q if position else V
    z, rec, smp, events = _start(controller, _N)

    def disturbance(zz) -> float:
        if scenario.disturbance == "step":
            return STEP_DISTURBANCE * float(zz[ONE])
        if scenario.disturbance == "sine":
            return SINE_DISTURBANCE[0] * float(zz[S1])
        return 0.0

    def smooth_mode(zz) -> int:
        return int(np.sign(zz[V]))

    def record(t, zz, mode):
        rec["t"].append(t)
        rec["q"].append(float(zz[Q]))
        rec["v"].append(float(zz[V]))
        rec["c"].append(float(zz[C]))
        rec["u"].append(plant.applied(zz) - disturbance(zz))
        rec["d"].append(disturbance(zz))
        rec["fr"].append(plant.friction(zz, mode))
        rec["mode"].append(mode)

    def mode_at_rest(zz) -> int:
        F = plant.applied(zz)
        if abs(F) <= plant.Fs:
            return STICK
        return SLIP_FORWARD if F > 0 else SLIP_BACKWARD

    def too_many(t):
        if len(events) > _MAX_EVENTS_PER_SECOND * (t + T):
            raise SimulationError(f"more than {_MAX_EVENTS_PER_SECOND} friction-mode switches "
                                  f"per second by t={t:.6g} s: the loop chatters at zero velocity")

    def solve(rhs, t0, t1, zz, points, ev, **kw):
        sol = solve_ivp(rhs, (t0, t1), zz, t_eval=points, events=ev, **kw)
        if sol.status == -1:
            raise SimulationError(f"the integrator failed at t={t0:.6g} s ({plant.model} plant): "
                                  f"{sol.message}")
        return sol

    def hold_stribeck(zz, mode, t0, points):
        """Integrate one hold interval of the hybrid Stribeck plant; record ``points``."""
        t_end = points[-1]
        while t_end - t0 > 1e-12 * T:
            if mode == STICK:
                def ev(t, y):
                    return plant.applied(y) ** 2 - plant.Fs**2
                ev.direction = 1.0
            else:
                def ev(t, y, m=mode):
                    return m * y[V]
                ev.direction = -1.0
            ev.terminal = True
            todo = [p for p in points if p > t0]
            sol = solve(plant.stribeck_rhs(mode), t0, t_end, zz, todo, [ev], method="DOP853",
                        rtol=STRIBECK_RTOL, atol=1e-13)
            for tp, yp in zip(sol.t, np.asarray(sol.y).reshape(_N, -1).T):
                yield tp, yp, mode
            if sol.status == 0:
                return
            te, ze = float(sol.t_events[0][0]), sol.y_events[0][0].copy()
            ze[V] = 0.0
            if mode == STICK:
                F = plant.applied(ze)
                new = SLIP_FORWARD if F > 0 else SLIP_BACKWARD
            else:
                new = mode_at_rest(ze)
            events.append((te, mode, new))
            too_many(te)
            yield te, ze, new
            zz, mode, t0 = ze, new, te

    def hold_smooth(zz, t0, points):
        t_end = points[-1]

        def ev(t, y):
            return y[V]
        ev.terminal = False
        atol = np.full(_N, 1e-10)
        atol[X] = 1e-8 * (plant.Fc if plant.model == "dahl" else max(plant.Fs, 1e-300) / plant.sigma0)
        sol = solve(plant.smooth_rhs, t0, t_end, zz, points, [ev], method="Radau",
                    jac=plant.smooth_jac, rtol=SMOOTH_RTOL, atol=atol)
        for te, ze in zip(sol.t_events[0], sol.y_events[0]):
            if te > t0:                            # a velocity reversal: from -sgn(v') to sgn(v')
                new = int(np.sign(plant.smooth_rhs(te, ze)[V]))
                events.append((float(te), -new, new))
        too_many(t_end)
        for tp, yp in zip(sol.t, np.asarray(sol.y).reshape(_N, -1).T):
            yield tp, yp, smooth_mode(yp)

    mode = STICK if hybrid else 0
    for k in range(n_samples + 1):
        t = k * T
        r = r_of(t)
        y = float(z[y_index])
        c = _finite(float(controller.outer_step(r, y)), "outer_step", k, T)
        z[C] = c
        for i in range(holds):
            t_hold = t + i * per_hold * h
            if scenario.inner == "digital":
                z[U] = _finite(float(controller.inner_step(c, float(z[Q]), float(z[V]))),
                               "inner_step", k, T)
            if hybrid and mode == STICK:          # a jump of the applied force may break it loose
                new = mode_at_rest(z)
                if new != mode:
                    events.append((t_hold, mode, new))
                    mode = new
            if i == 0:
                for key, val in (("t", t), ("r", r), ("y", y), ("c", c),
                                 ("u", plant.applied(z) - disturbance(z)),
                                 ("q", float(z[Q])), ("v", float(z[V]))):
                    smp[key].append(val)
                record(t, z, mode if hybrid else smooth_mode(z))
                if k == n_samples:
                    break
            points = [t_hold + (j + 1) * h for j in range(per_hold)]
            last_of_sample = i == holds - 1
            steps = (hold_stribeck(z, mode, t_hold, points) if hybrid
                     else hold_smooth(z, t_hold, points))
            try:
                with np.errstate(over="raise"):
                    out = list(steps)
                    for n, (tp, yp, mp) in enumerate(out):
                        if (last_of_sample and n == len(out) - 1
                                and abs(tp - points[-1]) < 1e-12 * T):
                            continue               # recorded as the next sample
                        record(float(tp), yp, mp)
            except (OverflowError, FloatingPointError):
                # An unstable loop: the state grew past what floats hold (|v/vs|^2 overflows).
                raise SimulationError(f"the closed loop diverged by t={t_hold + per_hold * h:.6g} s "
                                      f"({plant.model} plant, |q| = {abs(float(z[Q])):.3g}, "
                                      f"|v| = {abs(float(z[V])):.3g} at the start of that hold); "
                                      "the simulation stopped there") from None
            z = np.array(out[-1][1], dtype=float)
            mode = out[-1][2]
            if hybrid and mode == STICK:
                z[V] = 0.0

    return _trajectory(cfg, scenario, rec, smp, events, r_of, h, n_samples, plant=cfg.plant.model)
