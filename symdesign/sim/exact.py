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
— exact, with no step-size error.  The simulator steps by samples: over each step (an
inner sample of the digital inner loop, a whole outer sample of the continuous one,
the held inputs constant over it) the mode's transition map, made once per run, mode
and step length (:class:`~symdesign.sim.propagation.ModeMaps`), carries the state in
one matrix–vector product, and the same product proves that no mode switch falls in
the step; where one may, it is located exactly as a zero of the exact solution
(``v(t) = 0`` while slipping, ``|u + d| = Fc`` while sticking).  The dense output is
evaluated afterwards from the same exact pieces (:mod:`symdesign.sim.dense`), so the
output resolution changes neither the events nor the samples.  There is no smoothing
band and no chattering at zero velocity.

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

import math

import numpy as np

from symdesign.config import Config
from symdesign.sim.controller import RIGID_STATES, Controller, Gains, check_controller, measured_states
from symdesign.sim.dense import ModeSet, Run, dense_trajectory, disturbance_row
from symdesign.sim.sampling import (
    C,
    Q,
    U,
    V,
    check_bounded,
    check_chatter,
    check_work,
    divergence_bound,
    finite,
    mode_matrices,
    start,
    timing,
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

def simulate(cfg: Config, controller: Controller, scenario: Scenario | None = None, *,
             gains: Gains | None = None) -> Trajectory:
    """Simulate ``controller`` on the true plant of ``cfg`` for ``scenario``.

    The simulated plant is ``cfg.simulated_plant``: ``[plant]`` overridden by
    ``[true_plant]`` when the configuration has one (the controller is designed on
    ``[plant]``).  Its friction law (``model``) ``"coulomb"`` is simulated here, exactly
    (:func:`simulate_coulomb`); Stribeck, Dahl and LuGre by
    :func:`symdesign.sim.ode.simulate_dynamic`, with the same result type.  A plant
    described as data (``[true_plant] structure = "two_mass"``, say), or a controller whose
    ``states`` are not ``("q", "v")``, is simulated by
    :func:`symdesign.sim.described.simulate_described` (Coulomb friction at every site).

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
    if not cfg.plant.is_rigid or measured_states(controller) != RIGID_STATES:
        # A plant described as data, or a controller measuring other states: stick-slip at
        # every friction site (symdesign.sim.described).
        from symdesign.sim.described import simulate_described
        return simulate_described(cfg, controller, scenario, gains=gains)
    if cfg.plant.friction_law != "coulomb":    # Stribeck, Dahl, LuGre: nonlinear ODE path
        from symdesign.sim.ode import simulate_dynamic  # scipy.integrate only when needed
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
    if not cfg.plant.is_rigid or measured_states(controller) != RIGID_STATES:
        raise SimulationError(f"the {cfg.plant.structure or 'rigid'} plant with a controller measuring "
                              f"{', '.join(measured_states(controller))} is not the rigid axis this "
                              "simulates; use symdesign.sim.exact.simulate")
    check_controller(controller, cfg)
    if scenario.inner == "continuous" and gains is None:
        gains = Gains.of(controller)
    loop = controller.loop
    T, ratio, per_inner, hd, n_samples = timing(float(controller.T), int(controller.inner_ratio),
                                                scenario)
    mats = mode_matrices(cfg.plant, loop, scenario, gains)
    force = mats.pop("force")
    Fc = cfg.plant.Fc
    linear = Fc == 0.0
    digital = scenario.inner == "digital"
    # The step: an inner sample of the digital inner loop (its force is held over it), or
    # a whole outer sample of the continuous one (its command is held over it).
    steps = ratio if digital else 1
    h = T / steps
    maps = ModeSet(mats, force, Fc, h)
    r_of = reference_function(cfg)
    y_index = Q if loop == "position" else V
    z, _, smp, events = start(controller)
    run = Run()

    def mode_at_rest(zz) -> int:
        if linear:
            return SLIP_FORWARD
        F = float(force @ zz)
        if abs(F) <= Fc:
            return STICK
        return SLIP_FORWARD if F > 0 else SLIP_BACKWARD

    bound = divergence_bound(cfg.reference.amplitude, Fc, scenario.duration)
    mode = STICK if not linear else SLIP_FORWARD
    orders = None                    # the order of the zero a mode starts at, per event function
    # The loop's hot path binds what it calls to locals; the common step (no event in it)
    # costs the controller's call, one matrix-vector product and its certificate.
    isfinite = math.isfinite
    outer_step = controller.outer_step
    inner_step = controller.inner_step if digital else None
    sample_t, sample_r = smp["t"], smp["r"]
    samples_append, sample_modes_append = run.samples.append, run.sample_modes.append
    starts_append, modes_append = run.starts.append, run.modes.append
    mm = maps[mode]
    mm_mode = mode
    live = slice(0, U + 1)
    # A diverging loop is stopped by check_bounded below; numpy's overflow and invalid-value
    # warnings on its last step would only print lines before that one-line error.
    with np.errstate(over="ignore", invalid="ignore"):
        for k in range(n_samples + 1):
            t = k * T
            r = r_of(t)
            c = float(outer_step(r, float(z[y_index])))
            if not isfinite(c):
                finite(c, "outer_step", k, T)
            z[C] = c
            for i in range(steps):
                t0 = t + i * h
                if digital:
                    u = float(inner_step(c, float(z[Q]), float(z[V])))
                    if not isfinite(u):
                        finite(u, "inner_step", k, T)
                    z[U] = u
                if mode == STICK and not linear:   # a jump of the applied force may break it loose
                    F = float(force @ z)
                    if not abs(F) <= Fc:
                        new = SLIP_FORWARD if F > 0 else SLIP_BACKWARD
                        events.append((t0, mode, new))
                        mode, orders = new, (1,)
                if i == 0:
                    sample_t.append(t)
                    sample_r.append(r)
                    samples_append(z.copy())
                    sample_modes_append(mode)
                    if k == n_samples:
                        break
                starts_append(z)
                modes_append(mode)
                if mode != mm_mode:
                    mm, mm_mode = maps[mode], mode
                if orders is None:
                    ok, end = mm.certify(z)
                    if ok:                           # the common step: no event in it
                        if mode == STICK:
                            end[V] = 0.0
                        z = end
                        continue
                done, segments = 0.0, None
                while True:
                    s, zz, _ = mm.first_event(z, h - done, orders)
                    orders = None
                    if s is None:
                        if mode == STICK:
                            zz[V] = 0.0
                        z = zz
                        break
                    done += s
                    te = t0 + done
                    zz = zz.copy()
                    zz[V] = 0.0
                    if mode == STICK:
                        new = SLIP_FORWARD if float(force @ zz) > 0 else SLIP_BACKWARD
                        new_orders = (2,)          # v = 0 and v' = 0 at a breakaway
                    else:
                        new = mode_at_rest(zz)
                        new_orders = None if new == STICK else (1,)
                    events.append((te, mode, new))
                    if segments is None:
                        segments = run.segments.setdefault(len(run.modes) - 1, [])
                    segments.append((done, zz, new))
                    check_chatter(events, te + T, te)
                    mode, orders, z = new, new_orders, zz
                    mm, mm_mode = maps[mode], mode
                    if done >= h:
                        break
            # sum |z_i| over q, v, w, c, u bounds each (nan and inf carry through the sum).
            if k < n_samples and not sum(map(abs, z[live].tolist())) <= bound:
                if not float(np.abs(z[live]).max()) <= bound:
                    check_bounded(z, bound, k, t + T)

    # The samples' other columns, from the states the controller saw (after its update).
    Zs = np.array(run.samples).reshape(-1, z.size)
    d_row = disturbance_row(scenario, z.size)
    smp["y"] = Zs[:, y_index].tolist()
    smp["c"] = Zs[:, C].tolist()
    smp["u"] = (Zs @ (force - d_row)).tolist()
    smp["q"] = Zs[:, Q].tolist()
    smp["v"] = Zs[:, V].tolist()
    info = {"inner": scenario.inner, "disturbance": scenario.disturbance, "dense_step": hd,
            "duration": n_samples * T}
    return dense_trajectory(cfg, loop, T, scenario, maps, run, smp, events, info,
                            steps=steps, per_step=(per_inner if digital else ratio * per_inner))
