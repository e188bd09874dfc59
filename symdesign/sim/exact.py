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

The controller is any :class:`~symdesign.sim.controller.Controller` (a generated
module's ``Controller``, a PID baseline, the twin's law), driven every ``T`` with
zero-order hold; the inner loop is either continuous, as in the thesis
(:class:`~symdesign.designs.inner_loop.InnerLoop`: ``w' = Pv (rv - v)``,
``u = w - K v [- K2 q]``, with the controller's gains), or the controller's own digital
``inner_step`` at ``Ti``.  The augmented state and its linear modes are shared with the
dynamic-friction simulator (:mod:`symdesign.sim.sampling`); :func:`simulate` sends every
friction law but Coulomb's there (:func:`symdesign.sim.ode.simulate_dynamic`).

Examples
--------
>>> from symdesign.config import config_from_dict
>>> cfg = config_from_dict({"plant": {"J": 0.0023, "Fc": 0.28, "Fv": 0.0176},
...                         "design": {"loop": "velocity", "Pv": 50.975}})
>>> class Hold:                                    # a constant force of 0.2 N < Fc
...     loop, T, Ti, inner_ratio = "velocity", 0.01, 0.0005, 20
...     K, Pv, Pp = (), None, None                   # no continuous inner loop
...     def reset(self): pass
...     def outer_step(self, r, y): return 0.0
...     def inner_step(self, c, q, v): return 0.2
>>> tr = simulate(cfg, Hold(), Scenario(duration=0.05, inner="digital"))
>>> float(abs(tr.v).max()), set(tr.mode.tolist())      # it never moves
(0.0, {0})
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
import scipy.linalg
from scipy.optimize import brentq

from symdesign.config import Config
from symdesign.sim.controller import Controller, Gains, check_controller
from symdesign.sim.ode import simulate_dynamic
from symdesign.sim.sampling import (
    C,
    Q,
    U,
    V,
    check_bounded,
    check_chatter,
    check_work,
    disturbance,
    divergence_bound,
    finite,
    mode_matrices,
    start,
    timing,
    trajectory,
)
from symdesign.sim.scenario import (
    DISTURBANCES,
    SINE_DISTURBANCE,
    STEP_DISTURBANCE,
    Scenario,
    SimulationError,
    reference_function,
)
from symdesign.sim.trajectory import SLIP_BACKWARD, SLIP_FORWARD, STICK, Trajectory

# Scenario, SimulationError, reference_function, the disturbances and Gains are defined in
# symdesign.sim.scenario and symdesign.sim.controller; they are importable from here too.
__all__ = ["Scenario", "SimulationError", "simulate", "simulate_coulomb", "reference_function",
           "DISTURBANCES", "STEP_DISTURBANCE", "SINE_DISTURBANCE", "Gains"]

#: Points per dense step at which the friction mode's condition is checked.
_SCAN = 8


def simulate(cfg: Config, controller: Controller, scenario: Scenario | None = None, *,
             gains: Gains | None = None) -> Trajectory:
    """Simulate ``controller`` on the true plant of ``cfg`` for ``scenario``.

    The simulated plant is ``cfg.simulated_plant``: ``[plant]`` overridden by
    ``[true_plant]`` when the configuration has one (the controller is designed on
    ``[plant]``).  Its friction law (``model``) ``"coulomb"`` is simulated here, exactly
    (:func:`simulate_coulomb`); Stribeck, Dahl and LuGre by
    :func:`symdesign.sim.ode.simulate_dynamic`, with the same result type.

    Parameters
    ----------
    cfg
        The true plant and the reference; its ``[design]`` loop and rates must be the
        controller's (:func:`~symdesign.sim.controller.check_controller`).
    controller
        A :class:`~symdesign.sim.controller.Controller` (a generated ``Controller``).
        ``inner_step`` is only called with ``scenario.inner == "digital"``.
    scenario
        Disturbance, duration, inner loop kind (default: :class:`Scenario`'s defaults).
    gains
        The continuous inner loop's gains; default: the controller's own
        (:meth:`Gains.of`).

    Raises
    ------
    SimulationError
        When the controller returns a non-finite value (the sample is named), the closed
        loop diverges (:func:`~symdesign.sim.sampling.check_bounded`), the run is shorter
        than one outer sample or longer than
        :func:`~symdesign.sim.sampling.check_work` allows, or the controller is not
        a controller made for ``cfg``.
    """
    scenario = Scenario() if scenario is None else scenario
    cfg = cfg.simulated()                      # [plant] overridden by [true_plant]
    check_work(cfg.design.sample_time, cfg.design.inner_ratio, scenario.duration)
    if cfg.plant.friction_law != "coulomb":    # Stribeck, Dahl, LuGre: nonlinear ODE path
        return simulate_dynamic(cfg, controller, scenario, gains=gains)
    return simulate_coulomb(cfg, controller, scenario, gains=gains)


def simulate_coulomb(cfg: Config, controller: Controller, scenario: Scenario | None = None, *,
                     gains: Gains | None = None) -> Trajectory:
    """Simulate ``controller`` on the Coulomb plant of ``cfg`` (exact stick-slip).

    Same arguments and result as :func:`simulate`.

    Examples
    --------
    >>> from symdesign.config import load_config
    >>> from symdesign.sim.loader import generated_controller
    >>> cfg = load_config("examples/velocity_settling.toml")
    >>> tr = simulate_coulomb(cfg, generated_controller(cfg), Scenario(duration=0.1))
    >>> len(tr.tk), round(float(tr.yk[-1]), 3)         # the Coulomb friction holds it back
    (11, 0.983)

    Raises
    ------
    SimulationError
        A controller output is not finite, the loop chatters or diverges, the duration
        is out of bounds, or the controller is not one made for ``cfg``.
    """
    scenario = Scenario() if scenario is None else scenario
    cfg = cfg.simulated()
    if cfg.plant.friction_law != "coulomb":
        raise SimulationError(f"plant.model = {cfg.plant.friction_law!r} is not simulated here; "
                              "use symdesign.sim.exact.simulate")
    check_controller(controller, cfg)
    if scenario.inner == "continuous" and gains is None:
        gains = Gains.of(controller)
    loop = controller.loop
    T, ratio, per_inner, h, n_samples = timing(float(controller.T), int(controller.inner_ratio),
                                               scenario)
    mats = mode_matrices(cfg.plant, loop, scenario, gains)
    force = mats.pop("force")
    Fc = cfg.plant.Fc
    linear = Fc == 0.0
    step_maps = {m: scipy.linalg.expm(M * h) for m, M in mats.items()}
    r_of = reference_function(cfg)
    y_index = Q if loop == "position" else V
    z, rec, smp, events = start(controller)

    def applied(zz):
        return float(force @ zz)

    def motor(zz):
        return float(force @ zz - disturbance(scenario, zz))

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
        rec["d"].append(disturbance(scenario, zz))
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
            check_chatter(events, t0 + dt + T, t)
            mode = new
        return zz, mode, t

    bound = divergence_bound(cfg.reference.amplitude, Fc, scenario.duration)
    mode = STICK if not linear else SLIP_FORWARD
    # A diverging loop is stopped by check_bounded below; numpy's overflow and invalid-value
    # warnings on its last step would only print lines before that one-line error.
    with np.errstate(over="ignore", invalid="ignore"):
        for k in range(n_samples + 1):
            t = k * T
            r = r_of(t)
            y = float(z[y_index])
            c = finite(float(controller.outer_step(r, y)), "outer_step", k, T)
            z[C] = c
            for i in range(ratio):
                if scenario.inner == "digital":
                    z[U] = finite(float(controller.inner_step(c, float(z[Q]), float(z[V]))),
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
                check_bounded(z, bound, k, t_end)

    return trajectory(loop, T, scenario, rec, smp, events, r_of, h, n_samples)
