"""Sampled-data simulation on Stribeck, Dahl and LuGre plants (the friction law ``[plant] model``).

These friction laws (:class:`~symdesign.sim.friction_laws.FrictionLaw`) are nonlinear, so
the exact matrix-exponential path of :mod:`symdesign.sim.exact` does not apply.  Here the
same augmented state ``z = (q, v, w, c, u, sin Wt, cos Wt, 1)``
(:mod:`symdesign.sim.sampling`) — extended by the friction state (Dahl's ``Fd``, LuGre's
bristle deflection ``z``) — is integrated with :func:`scipy.integrate.solve_ivp` over
each interval in which the controller's output is held: one outer sample ``T`` with the
continuous inner loop, one inner sample ``Ti`` with the digital one.  The controller, the
scenario, the gains and the returned :class:`~symdesign.sim.trajectory.Trajectory` are those of
:func:`symdesign.sim.exact.simulate`, which calls :func:`simulate_dynamic` for every
friction law but ``"coulomb"``; so metrics, plots and the command line work unchanged.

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
>>> from symdesign.sim.scenario import Scenario
>>> class Hold:                                  # 0.3 N: above Fc but below Fs
...     loop, T, Ti, inner_ratio = "velocity", 0.01, 0.0005, 20
...     K, Pv, Pp = (), None, None                 # no continuous inner loop
...     def reset(self): pass
...     def outer_step(self, r, y): return 0.0
...     def inner_step(self, c, q, v): return 0.3
>>> tr = simulate_dynamic(cfg, Hold(), Scenario(duration=0.05, inner="digital"))
>>> float(abs(tr.v).max()), set(tr.mode.tolist())    # static friction holds it
(0.0, {0})
"""

from __future__ import annotations

import numpy as np
from scipy.integrate import solve_ivp

from symdesign.config import Config
from symdesign.sim.controller import Controller, Gains, check_controller
from symdesign.sim.friction_laws import FrictionLaw
from symdesign.sim.sampling import (
    N_STATE,
    ONE,
    C,
    Q,
    U,
    V,
    check_bounded,
    check_chatter,
    disturbance,
    divergence_bound,
    finite,
    mode_matrices,
    start,
    timing,
    trajectory,
)
from symdesign.sim.scenario import Scenario, SimulationError, reference_function
from symdesign.sim.trajectory import SLIP_BACKWARD, SLIP_FORWARD, STICK, Trajectory

__all__ = ["simulate_dynamic", "STRIBECK_RTOL", "SMOOTH_RTOL"]

#: Relative tolerance of the slipping phases of the Stribeck plant (DOP853).
STRIBECK_RTOL = 1e-11
#: Relative tolerance of the Dahl and LuGre plants (Radau).
SMOOTH_RTOL = 1e-8
#: Index of the friction state (Dahl's ``Fd``, LuGre's ``z``) in the extended state.
X = N_STATE
_N = N_STATE + 1


class _Plant:
    """Right-hand side, Jacobian and friction force of one friction law in the extended state."""

    def __init__(self, cfg: Config, loop: str, scenario: Scenario, gains: Gains | None):
        p = cfg.plant
        self.law = FrictionLaw.of(p)
        self.friction_law = self.law.name
        self.J, self.Fc, self.Fv = p.J, p.Fc, p.Fv
        self.Fs = self.law.Fs
        mats = mode_matrices(p, loop, scenario, gains)
        self.force = np.zeros(_N)
        self.force[:N_STATE] = mats["force"]
        # Friction-free linear part: the forward-slip matrix without its friction terms.
        free = mats[SLIP_FORWARD].copy()
        free[V, ONE] += self.Fc / self.J
        free[V, V] += self.Fv / self.J
        self.free = np.zeros((_N, _N))
        self.free[:N_STATE, :N_STATE] = free
        self.stick = np.zeros((_N, _N))
        self.stick[:N_STATE, :N_STATE] = mats[STICK]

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
            dz[V] -= self.law.slip_force(z[V], mode) / self.J
            return dz
        return rhs

    # -- Dahl and LuGre
    def smooth_rhs(self, t, z):
        dz = self.free @ z
        v, x = z[V], z[X]
        rate = self.law.state_rate(v, x)
        dz[X] = rate
        dz[V] -= self.law.state_force(v, x, rate) / self.J
        return dz

    def smooth_jac(self, t, z):
        Jm = self.free.copy()
        dr_dv, dr_dx, dF_dv, dF_dx = self.law.partials(z[V], z[X])
        Jm[X, V], Jm[X, X] = dr_dv, dr_dx
        Jm[V, V] -= dF_dv / self.J
        Jm[V, X] -= dF_dx / self.J
        return Jm

    def friction(self, z: np.ndarray, mode: int) -> float:
        """The friction force ``F`` at state ``z`` (in stick: the applied force it balances)."""
        v, x = float(z[V]), float(z[X])
        if self.friction_law == "stribeck":
            if mode == STICK:
                return self.applied(z)
            return self.law.slip_force(v, mode)
        return self.law.force(v, x)


def simulate_dynamic(cfg: Config, controller: Controller, scenario: Scenario | None = None, *,
                     gains: Gains | None = None) -> Trajectory:
    """Simulate ``controller`` on the Stribeck, Dahl or LuGre plant of ``cfg``.

    Same arguments and result as :func:`symdesign.sim.exact.simulate`.

    Raises
    ------
    SimulationError
        A controller output is not finite, the integrator fails, the loop chatters or
        diverges (its state past :func:`~symdesign.sim.sampling.divergence_bound`, or a
        float overflow), or the duration is out of bounds.
    """
    scenario = Scenario() if scenario is None else scenario
    cfg = cfg.simulated()                      # [plant] overridden by [true_plant]
    if cfg.plant.friction_law not in ("stribeck", "dahl", "lugre"):
        raise SimulationError(f"plant.model = {cfg.plant.friction_law!r} is not simulated here; "
                              "use symdesign.sim.exact.simulate")
    check_controller(controller, cfg)
    if scenario.inner == "continuous" and gains is None:
        gains = Gains.of(controller)
    loop = controller.loop
    plant = _Plant(cfg, loop, scenario, gains)
    friction_law = plant.friction_law
    hybrid = friction_law == "stribeck"
    T, ratio, per_inner, h, n_samples = timing(float(controller.T), int(controller.inner_ratio),
                                               scenario)
    # The controller's output is held over T (continuous inner loop) or Ti (digital).
    holds = ratio if scenario.inner == "digital" else 1
    per_hold = ratio * per_inner // holds
    r_of = reference_function(cfg)
    y_index = Q if loop == "position" else V
    z, rec, smp, events = start(controller, _N)

    def smooth_mode(zz) -> int:
        return int(np.sign(zz[V]))

    def record(t, zz, mode):
        rec["t"].append(t)
        rec["q"].append(float(zz[Q]))
        rec["v"].append(float(zz[V]))
        rec["c"].append(float(zz[C]))
        rec["u"].append(plant.applied(zz) - disturbance(scenario, zz))
        rec["d"].append(disturbance(scenario, zz))
        rec["fr"].append(plant.friction(zz, mode))
        rec["mode"].append(mode)

    def mode_at_rest(zz) -> int:
        F = plant.applied(zz)
        if abs(F) <= plant.Fs:
            return STICK
        return SLIP_FORWARD if F > 0 else SLIP_BACKWARD

    def too_many(t):
        check_chatter(events, t + T, t)

    def solve(rhs, t0, t1, zz, points, ev, **kw):
        sol = solve_ivp(rhs, (t0, t1), zz, t_eval=points, events=ev, **kw)
        if sol.status == -1:
            raise SimulationError(f"the integrator failed at t={t0:.6g} s ({friction_law} plant): "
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
        atol[X] = 1e-8 * plant.law.state_scale()
        sol = solve(plant.smooth_rhs, t0, t_end, zz, points, [ev], method="Radau",
                    jac=plant.smooth_jac, rtol=SMOOTH_RTOL, atol=atol)
        for te, ze in zip(sol.t_events[0], sol.y_events[0]):
            if te > t0:                            # a velocity reversal: from -sgn(v') to sgn(v')
                new = int(np.sign(plant.smooth_rhs(te, ze)[V]))
                events.append((float(te), -new, new))
        too_many(t_end)
        for tp, yp in zip(sol.t, np.asarray(sol.y).reshape(_N, -1).T):
            yield tp, yp, smooth_mode(yp)

    bound = divergence_bound(cfg.reference.amplitude, cfg.plant.Fc, scenario.duration)
    mode = STICK if hybrid else 0
    for k in range(n_samples + 1):
        t = k * T
        r = r_of(t)
        y = float(z[y_index])
        c = finite(float(controller.outer_step(r, y)), "outer_step", k, T)
        z[C] = c
        for i in range(holds):
            t_hold = t + i * per_hold * h
            if scenario.inner == "digital":
                z[U] = finite(float(controller.inner_step(c, float(z[Q]), float(z[V]))),
                              "inner_step", k, T)
            if hybrid and mode == STICK:          # a jump of the applied force may break it loose
                new = mode_at_rest(z)
                if new != mode:
                    events.append((t_hold, mode, new))
                    mode = new
            if i == 0:
                for key, val in (("t", t), ("r", r), ("y", y), ("c", c),
                                 ("u", plant.applied(z) - disturbance(scenario, z)),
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
                                      f"({friction_law} plant, |q| = {abs(float(z[Q])):.3g}, "
                                      f"|v| = {abs(float(z[V])):.3g} at the start of that hold); "
                                      "the simulation stopped there") from None
            z = np.array(out[-1][1], dtype=float)
            check_bounded(z, bound, k, float(out[-1][0]))
            mode = out[-1][2]
            if hybrid and mode == STICK:
                z[V] = 0.0

    return trajectory(loop, T, scenario, rec, smp, events, r_of, h, n_samples, plant=friction_law)
