"""What both simulators share: the augmented state, its linear modes, the sampling.

The plant with its linear controllers and signal generators lives in the augmented
state

``z = (q, v, w, c, u, sin Wt, cos Wt, 1)``

(``w`` the continuous inner integrator, ``c`` the held outer command, ``u`` the held
motor force of a digital inner loop, the sinusoidal disturbance's oscillator, and a
constant for the affine terms); :mod:`symdesign.sim.ode` extends it by a friction
state.  :func:`mode_matrices` gives ``z' = M z`` in each Coulomb friction mode, with the
continuous inner loop's rows from :class:`~symdesign.designs.inner_loop.InnerLoop`.  The
rest is the bookkeeping of a run: :func:`timing`, :func:`start`, :func:`finite`,
:func:`disturbance`, :func:`check_chatter` and :func:`trajectory`, and the bounds of a
run: :func:`check_work` (how many samples a request implies, before anything runs) and
:func:`divergence_bound` with :func:`check_bounded` (a closed loop that grows without
bound stops with :class:`~symdesign.sim.scenario.SimulationError` instead of running on to
``1e300``).

Examples
--------
>>> from symdesign.config import config_from_dict
>>> from symdesign.sim.scenario import Scenario
>>> cfg = config_from_dict({"plant": {"J": 0.0023, "Fc": 0.28, "Fv": 0.0176},
...                         "design": {"loop": "velocity", "Pv": 50.975}})
>>> T, ratio, per_inner, h, n = timing(0.01, 20, Scenario(duration=0.5))
>>> ratio, per_inner, n
(20, 2, 50)
>>> M = mode_matrices(cfg.plant, "velocity", Scenario(inner="digital"), None)
>>> float(M["force"][U]), float(M[STICK][V, U])      # stuck: the force does not move it
(1.0, 0.0)
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from symdesign.config import Plant
from symdesign.designs.inner_loop import InnerLoop
from symdesign.sim.controller import Controller, Gains
from symdesign.sim.scenario import SINE_DISTURBANCE, STEP_DISTURBANCE, Scenario, SimulationError
from symdesign.sim.trajectory import SLIP_BACKWARD, SLIP_FORWARD, STICK, Trajectory

__all__ = ["Q", "V", "W", "C", "U", "S1", "S2", "ONE", "N_STATE", "MAX_EVENTS_PER_SECOND",
           "MAX_OUTER_SAMPLES", "MAX_INNER_STEPS", "DIVERGENCE_BOUND",
           "mode_matrices", "timing", "start", "finite", "disturbance", "check_chatter",
           "check_work", "divergence_bound", "check_bounded", "trajectory"]

#: Indices of the augmented state.
Q, V, W, C, U, S1, S2, ONE = range(8)
N_STATE = 8
#: More friction-mode switches than this per simulated second: the loop chatters.
MAX_EVENTS_PER_SECOND = 100_000
#: At most this many outer samples (``duration / T``) per simulation.  The dense output
#: of the exact Coulomb simulator keeps 40 points of about 90 bytes each per outer sample
#: at the default resolution, 14 kB; 50000 samples (500 s at ``T = 0.01``) are about
#: 700 MB.  The thesis's runs and the report's take at most a few hundred samples.
MAX_OUTER_SAMPLES = 50_000
#: At most this many inner steps (outer samples times the inner ratio) per simulation:
#: an inner step keeps at least 2 dense points, about 350 bytes, so 10**6 of them are
#: 350 MB (at the default inner ratio 20 it is the outer limit again).
MAX_INNER_STEPS = 1_000_000
#: The closed loop has diverged when a state entry (``q``, ``v``, ``w``, ``c``, ``u``)
#: exceeds this many times the run's natural scale (:func:`divergence_bound`).  A stable
#: loop stays within a few orders of magnitude of the scale; an unstable one grows
#: geometrically and passes ``1e12`` times it within a few samples of passing the
#: stable loops' range, long before floats overflow (``1e308``), so the run stops there
#: with the sample named instead of reporting an overshoot of ``1e134``.
DIVERGENCE_BOUND = 1e12


def mode_matrices(plant: Plant, loop: str, scenario: Scenario, gains: Gains | None
                  ) -> dict[Any, np.ndarray]:
    """``M`` of each Coulomb friction mode, with the applied-force row ``"force"``
    (``u + d = force z``).

    With ``scenario.inner == "continuous"`` the inner loop's law (``u`` and ``w'``) is
    :class:`~symdesign.designs.inner_loop.InnerLoop`'s with ``gains``; with the digital
    one the motor force is the held ``u``.
    """
    J, Fc, Fv = plant.J, plant.Fc, plant.Fv
    omega_d = 2 * math.pi * SINE_DISTURBANCE[1]
    force = np.zeros(N_STATE)                 # u + d as a row over z
    law = None
    if scenario.inner == "continuous":
        law = InnerLoop(loop=loop, K=gains.K[:1 if loop == "velocity" else 2], Pv=gains.Pv,
                        Pp=gains.Pp)
        row = law.force_row()
        force[W], force[V], force[Q] = row["w"], row["v"], row["q"]
    else:
        force[U] = 1.0
    if scenario.disturbance == "step":
        force[ONE] += STEP_DISTURBANCE
    elif scenario.disturbance == "sine":
        force[S1] += SINE_DISTURBANCE[0]
    out: dict[Any, np.ndarray] = {}
    for mode in (SLIP_FORWARD, SLIP_BACKWARD, STICK):
        M = np.zeros((N_STATE, N_STATE))
        if mode != STICK:
            M[Q, V] = 1.0
            M[V] = force / J
            M[V, V] -= Fv / J
            M[V, ONE] -= mode * Fc / J
        if law is not None:
            # w' = Pv (rv - v); in stick v = 0 (M[W, V] is harmless).
            row = law.integrator_row()
            M[W, V], M[W, C], M[W, Q] = row["v"], row["c"], row["q"]
        M[S1, S2] = omega_d
        M[S2, S1] = -omega_d
        out[mode] = M
    out["force"] = force
    return out


def timing(T: float, ratio: int, scenario: Scenario) -> tuple[float, int, int, float, int]:
    """``T``, the inner ratio, dense points per inner step, the dense step ``h`` and the
    number of samples of a run (within :func:`check_work`'s bounds, else
    :class:`SimulationError`)."""
    n_samples = check_work(T, ratio, scenario.duration)
    per_inner = max(1, math.ceil(scenario.resolution / ratio))
    return T, ratio, per_inner, T / (ratio * per_inner), n_samples


def check_work(T: float, inner_ratio: int, duration: float, *, min_samples: int = 1,
               what: str = "duration") -> int:
    """The number of outer samples of a run of ``duration`` seconds at ``T``, or
    :class:`SimulationError` when it is below ``min_samples`` or its work is above
    :data:`MAX_OUTER_SAMPLES` outer samples or :data:`MAX_INNER_STEPS` inner steps.

    ``what`` names the duration in the message (a command-line flag, say).

    Examples
    --------
    >>> check_work(0.01, 20, 0.5)
    50
    >>> check_work(0.01, 20, 0.001)                        # doctest: +ELLIPSIS
    Traceback (most recent call last):
    ...
    symdesign.sim.scenario.SimulationError: duration 0.001 s is shorter than one outer sample (T = 0.01 s): ...
    >>> check_work(0.01, 20, 1e9)                          # doctest: +ELLIPSIS
    Traceback (most recent call last):
    ...
    symdesign.sim.scenario.SimulationError: duration 1e+09 s is 1e+11 outer samples of T = 0.01 s; ...
    """
    if not (duration > 0 and math.isfinite(duration)):
        raise SimulationError(f"{what} {duration!r} must be a positive number of seconds")
    samples = duration / T
    if samples + 1e-9 < min_samples:
        need = "one outer sample" if min_samples == 1 else f"{min_samples} outer samples"
        raise SimulationError(f"{what} {duration:g} s is shorter than {need} "
                              f"(T = {T:g} s): give at least {min_samples * T:g} s")
    if samples > MAX_OUTER_SAMPLES:
        raise SimulationError(f"{what} {duration:g} s is {samples:.3g} outer samples of T = {T:g} s; "
                              f"a simulation is limited to {MAX_OUTER_SAMPLES} "
                              f"({MAX_OUTER_SAMPLES * T:g} s, a few minutes and under 1 GB)")
    if samples * inner_ratio > MAX_INNER_STEPS:
        raise SimulationError(f"{what} {duration:g} s is {samples * inner_ratio:.3g} inner steps "
                              f"({samples:.3g} outer samples times the inner ratio {inner_ratio}); "
                              f"a simulation is limited to {MAX_INNER_STEPS} "
                              f"({MAX_INNER_STEPS / inner_ratio * T:g} s at this ratio)")
    return int(math.floor(samples + 1e-9))


def divergence_bound(amplitude: float, Fc: float, duration: float) -> float:
    """The largest ``|q|``, ``|v|``, ``|w|``, ``|c|``, ``|u|`` a run may reach:
    :data:`DIVERGENCE_BOUND` times the run's scale ``max(1, |A|, Fc, |d|) (1 + duration)**2``.

    ``A`` is the reference amplitude, ``Fc`` the Coulomb friction and ``|d| = 1`` the
    largest disturbance (the unit force of docs/method.md §1); the factor
    ``(1 + duration)**2`` lets a ramp reference grow (``q = A t``, and ``A t**2 / 2`` under
    a velocity loop) without ever reaching the bound.

    Examples
    --------
    >>> divergence_bound(1.0, 0.28, 1.0)
    4000000000000.0
    """
    scale = max(1.0, abs(amplitude), abs(Fc), abs(STEP_DISTURBANCE), SINE_DISTURBANCE[0])
    return DIVERGENCE_BOUND * scale * (1.0 + duration) ** 2


def check_bounded(z: np.ndarray, bound: float, k: int, t: float) -> None:
    """Raise :class:`SimulationError` naming sample ``k``, time ``t`` and ``bound`` when an
    entry of ``q``, ``v``, ``w``, ``c``, ``u`` in ``z`` is not finite or exceeds ``bound``
    (:func:`divergence_bound`).

    Examples
    --------
    >>> z = np.zeros(N_STATE)
    >>> check_bounded(z, 1e12, 3, 0.03)
    >>> z[V] = 5e12
    >>> check_bounded(z, 1e12, 3, 0.03)                    # doctest: +ELLIPSIS
    Traceback (most recent call last):
    ...
    symdesign.sim.scenario.SimulationError: the closed loop diverged: |v| = 5e+12 exceeds the bound 1e+12 ...
    """
    live = np.abs(z[:U + 1])
    worst = float(np.max(live))
    if worst <= bound:
        return
    names = ("q", "v", "w", "c", "u")
    i = int(np.argmax(np.where(np.isfinite(live), live, np.inf)))
    raise SimulationError(f"the closed loop diverged: |{names[i]}| = {float(live[i]):.3g} exceeds the bound "
                          f"{bound:.3g} ({DIVERGENCE_BOUND:g} times max(1, |A|, Fc, |d|) (1 + duration)^2) "
                          f"at sample k={k} (t={t:.6g} s); the simulation stopped there")


def finite(value: float, what: str, k: int, T: float) -> float:
    """``value``, or :class:`SimulationError` naming the controller call and sample when it
    is not finite.

    Examples
    --------
    >>> finite(0.5, "outer_step", 3, 0.01)
    0.5
    >>> finite(float("nan"), "outer_step", 3, 0.01)     # doctest: +ELLIPSIS
    Traceback (most recent call last):
    ...
    symdesign.sim.scenario.SimulationError: the controller's outer_step returned nan at sample k=3 ...
    """
    if not math.isfinite(value):
        raise SimulationError(f"the controller's {what} returned {value!r} at sample k={k} "
                              f"(t={k * T:.6g} s); the simulation stopped there")
    return value


def start(controller: Controller, size: int = N_STATE):
    """The augmented state (``size`` entries) at ``t = 0``, after resetting ``controller``,
    and empty dense, sample and event records.

    Examples
    --------
    >>> class Quiet:
    ...     def reset(self): pass
    >>> z, rec, smp, events = start(Quiet())
    >>> z.tolist(), sorted(smp), events
    ([0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 1.0, 1.0], ['c', 'q', 'r', 't', 'u', 'v', 'y'], [])
    """
    z = np.zeros(size)
    z[S2], z[ONE] = 1.0, 1.0                   # sin(0) = 0, cos(0) = 1
    controller.reset()
    rec: dict[str, list[float]] = {k: [] for k in ("t", "q", "v", "c", "u", "d", "fr", "mode")}
    smp: dict[str, list[float]] = {k: [] for k in ("t", "r", "y", "c", "u", "q", "v")}
    events: list[tuple[float, int, int]] = []
    return z, rec, smp, events


def disturbance(scenario: Scenario, z: np.ndarray) -> float:
    """The disturbance force ``d`` at the augmented state ``z``.

    Examples
    --------
    >>> z = np.zeros(N_STATE)
    >>> z[S1], z[ONE] = 0.5, 1.0
    >>> disturbance(Scenario(disturbance="step"), z), disturbance(Scenario(disturbance="sine"), z)
    (-1.0, 0.25)
    """
    if scenario.disturbance == "step":
        return float(STEP_DISTURBANCE * z[ONE])
    if scenario.disturbance == "sine":
        return float(SINE_DISTURBANCE[0] * z[S1])
    return 0.0


def check_chatter(events: list, horizon: float, t: float) -> None:
    """Raise :class:`SimulationError` when ``events`` holds more mode switches than
    :data:`MAX_EVENTS_PER_SECOND` allows over ``horizon`` seconds (``t``: now).

    Examples
    --------
    >>> check_chatter([(0.0, 0, 1)] * 3, 1e-5, 0.0)        # doctest: +ELLIPSIS
    Traceback (most recent call last):
    ...
    symdesign.sim.scenario.SimulationError: more than 100000 friction-mode switches per second ...
    """
    if len(events) > MAX_EVENTS_PER_SECOND * horizon:
        raise SimulationError(f"more than {MAX_EVENTS_PER_SECOND} friction-mode switches "
                              f"per second by t={t:.6g} s: the loop chatters at zero velocity")


def trajectory(loop: str, T: float, scenario: Scenario, rec, smp, events, r_of, h: float,
               n_samples: int, **info: Any) -> Trajectory:
    """The :class:`Trajectory` of the records a run filled (``info`` adds to its ``info``).

    Examples
    --------
    >>> class Quiet:
    ...     def reset(self): pass
    >>> _, rec, smp, events = start(Quiet())
    >>> trajectory("velocity", 0.01, Scenario(), rec, smp, events, lambda t: 1.0, 5e-4, 0).info["inner"]
    'continuous'
    """
    tt = np.array(rec["t"])
    rr = np.array([r_of(x) for x in tt])
    qq, vv = np.array(rec["q"]), np.array(rec["v"])
    return Trajectory(
        loop=loop, T=T, t=tt, r=rr, y=qq if loop == "position" else vv,
        c=np.array(rec["c"]), u=np.array(rec["u"]), q=qq, v=vv, d=np.array(rec["d"]),
        friction=np.array(rec["fr"]), mode=np.array(rec["mode"], dtype=int),
        tk=np.array(smp["t"]), rk=np.array(smp["r"]), yk=np.array(smp["y"]),
        ck=np.array(smp["c"]), uk=np.array(smp["u"]), qk=np.array(smp["q"]),
        vk=np.array(smp["v"]), events=events,
        info={"inner": scenario.inner, "disturbance": scenario.disturbance,
              "dense_step": h, "duration": n_samples * T, **info},
    )
