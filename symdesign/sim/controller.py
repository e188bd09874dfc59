"""The ``Controller`` protocol: what the simulator drives, and all it reads of a controller.

A controller is three methods and seven facts (and an optional eighth, ``states``).  Every
generated Python controller
(:mod:`symdesign.codegen`, ``generated/NAME.py``) has them as class attributes, and its C
header ``generated/NAME.h`` states the same facts as macros (``NAME_LOOP``, ``NAME_T``,
``NAME_TI``, ``NAME_INNER_RATIO``, ``NAME_K_0`` ..., ``NAME_PV``, ``NAME_PP``); the PID
baselines (:class:`symdesign.designs.pid.PIDController`) and the numeric twin's law
(:class:`symdesign.twin.law.TwinLaw`) satisfy it too.

The simulator (:func:`symdesign.sim.exact.simulate`) calls ``reset()`` once, then
``outer_step(r, y)`` every ``T`` and, with the digital inner loop, ``inner_step(c, q, v)``
``inner_ratio`` times per outer sample.  A controller that states ``states`` (a tuple of
state names) is called ``inner_step(c, *x)`` with the true plant's states of those names
instead (:func:`measured_states`), and its ``K`` is a row over them (:meth:`Gains.of`);
a controller without it is the rigid axis's, ``inner_step(c, q, v)``.  With the continuous inner loop of the thesis
it integrates ``w' = Pv (rv - v)``, ``u = w - K v [- K2 q]``
(:class:`~symdesign.designs.inner_loop.InnerLoop`) with the controller's ``K``, ``Pv``
and ``Pp`` instead (:meth:`Gains.of`).  It takes the loop kind and the rates from the
controller and checks them against the configuration (:func:`check_controller`).

Examples
--------
A constant force of 0.2 N as a digital inner loop, with no continuous one:

>>> class Hold:
...     loop, T, Ti, inner_ratio = "velocity", 0.01, 0.0005, 20
...     K, Pv, Pp = (), None, None
...     def reset(self): pass
...     def outer_step(self, r, y): return 0.0
...     def inner_step(self, c, q, v): return 0.2
>>> isinstance(Hold(), Controller)
True
>>> Gains.of(Hold())                                # doctest: +ELLIPSIS
Traceback (most recent call last):
...
symdesign.sim.scenario.SimulationError: the controller has no continuous inner loop ...
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any, Protocol, runtime_checkable

from symdesign.config import Config
from symdesign.sim.scenario import SimulationError

__all__ = ["Controller", "Gains", "check_controller", "measured_states", "feedback_states",
           "PROTOCOL_ATTRIBUTES", "RIGID_STATES"]

#: The facts a controller states, besides its three methods.
PROTOCOL_ATTRIBUTES = ("loop", "T", "Ti", "inner_ratio", "K", "Pv", "Pp")
#: What ``inner_step`` measures after ``c`` when a controller states no ``states``.
RIGID_STATES = ("q", "v")


@runtime_checkable
class Controller(Protocol):
    """A two-rate controller: an outer law every ``T``, an inner law every ``Ti``.

    Attributes
    ----------
    loop : str
        ``"velocity"`` (the output ``y`` is the velocity ``v``) or ``"position"``
        (``y = q``).
    T : float
        The outer sample time (s).
    Ti : float
        The inner sample time (s), ``T / inner_ratio``.
    inner_ratio : int
        Inner samples per outer sample.
    K : sequence of float
        The continuous inner loop's state feedback: ``(K,)`` on ``v`` in the velocity
        loop, ``(K1, K2)`` on ``v`` and ``q`` in the position loop; empty when the
        controller has no such loop (the PID baselines).
    Pv : float or None
        The continuous inner loop's integrator gain, ``w' = Pv (rv - v)``; ``None``
        when the controller has no such loop.
    Pp : float or None
        The position loop's gain, ``rv = Pp (c - q)``; ``None`` in the velocity loop.
    states : tuple of str, optional
        The measured states ``inner_step`` takes after ``c``, and those ``K`` is a row
        over, in order (a design of a described plant: ``("q", "v", "q_l", "v_l")``).
        Absent: ``inner_step(c, q, v)``, and ``K`` on ``v`` (and ``q``) as above.

    Methods
    -------
    reset()
        Zero every state (called once before a run).
    outer_step(r, y)
        Reference ``r`` and sampled output ``y`` in, command ``c`` out (every ``T``).
    inner_step(c, q, v)
        Held command ``c``, position ``q`` and velocity ``v`` in, motor force ``u`` out
        (every ``Ti``; only with the digital inner loop).

    Examples
    --------
    >>> from symdesign.sim.loader import load_module
    >>> ctl = load_module("generated/vel_case2.py").Controller()
    >>> ctl.loop, ctl.inner_ratio, len(ctl.K), ctl.Pp
    ('velocity', 20, 1, None)
    """

    loop: str
    T: float
    Ti: float
    inner_ratio: int
    K: Sequence[float]
    Pv: float | None
    Pp: float | None

    def reset(self) -> None: ...

    def outer_step(self, r: float, y: float) -> float: ...

    def inner_step(self, c: float, q: float, v: float) -> float: ...


@dataclass(frozen=True)
class Gains:
    """The gains a continuous inner loop uses: ``K`` (``[K]`` or ``[K1, K2]``), ``Pv`` and
    ``Pp`` (position loop), and the states ``K`` is a row over (``()``: the rigid axis's,
    ``v`` and then ``q``; :func:`feedback_states`).

    Examples
    --------
    >>> Gains(K=(0.3,), Pv=50.0)
    Gains(K=(0.3,), Pv=50.0, Pp=None, states=())
    """

    K: tuple[float, ...]
    Pv: float
    Pp: float | None = None
    states: tuple[str, ...] = ()

    @classmethod
    def of(cls, controller: Controller) -> Gains:
        """The continuous inner loop's gains a controller states (``K``, ``Pv``, ``Pp``).

        Raises
        ------
        SimulationError
            The controller has no continuous inner loop (``Pv`` is ``None``).

        Examples
        --------
        >>> from symdesign.sim.loader import load_module
        >>> Gains.of(load_module("generated/pos_case1.py").Controller()).Pp
        1500.0
        """
        if controller.Pv is None:
            raise SimulationError("the controller has no continuous inner loop (its Pv is None); "
                                  "simulate it with the digital inner loop, or pass gains=")
        Pp = controller.Pp
        states = getattr(controller, "states", None)
        return cls(K=tuple(float(k) for k in controller.K), Pv=float(controller.Pv),
                   Pp=None if Pp is None else float(Pp),
                   states=() if states is None else tuple(str(s) for s in states))


def measured_states(controller: Any) -> tuple[str, ...]:
    """The states ``inner_step`` takes after ``c``: the controller's ``states``, or
    :data:`RIGID_STATES` when it states none.

    Examples
    --------
    >>> class TwoMass:
    ...     states = ("q", "v", "q_l", "v_l")
    >>> measured_states(TwoMass()), measured_states(object())
    (('q', 'v', 'q_l', 'v_l'), ('q', 'v'))
    """
    states = getattr(controller, "states", None)
    return RIGID_STATES if states is None else tuple(str(s) for s in states)


def feedback_states(gains: Gains, loop: str) -> tuple[str, ...]:
    """The states ``gains.K`` is a row over: ``gains.states``, or the rigid axis's ``("v",)``
    (velocity loop) and ``("v", "q")`` (position loop).

    Raises
    ------
    SimulationError
        ``K`` and the states differ in length.

    Examples
    --------
    >>> feedback_states(Gains(K=(1.5, 532.0), Pv=50.0, Pp=1500.0), "position")
    ('v', 'q')
    """
    states = gains.states or (("v",) if loop == "velocity" else ("v", "q"))
    if len(states) != len(gains.K):
        raise SimulationError(f"the inner loop's K has {len(gains.K)} gains but its states are "
                              f"{', '.join(states)}; give one gain per state")
    return states


def check_controller(controller: Any, cfg: Config) -> None:
    """Check that ``controller`` satisfies :class:`Controller` and was made for the loop
    and the rates of ``cfg`` (``[design] loop``, ``sample_time``, the inner ratio).

    Raises
    ------
    SimulationError
        An attribute of the protocol is missing, or a fact differs from ``cfg``.

    Examples
    --------
    >>> from symdesign.config import config_from_dict
    >>> cfg = config_from_dict({"plant": {"J": 0.0023, "Fc": 0.28, "Fv": 0.0176},
    ...                         "design": {"loop": "position"}})
    >>> check_controller(object(), cfg)              # doctest: +ELLIPSIS
    Traceback (most recent call last):
    ...
    symdesign.sim.scenario.SimulationError: the controller lacks loop, T, Ti, inner_ratio, K, ...
    """
    absent = object()
    missing = [name for name in (*PROTOCOL_ATTRIBUTES, "reset", "outer_step", "inner_step")
               if getattr(controller, name, absent) is absent]
    if missing:
        raise SimulationError(f"the controller lacks {', '.join(missing)} of the Controller "
                              "protocol (symdesign.sim.controller)")
    dsg = cfg.design
    for what, have, want in (("loop", controller.loop, dsg.loop),
                             ("T", float(controller.T), dsg.sample_time),
                             ("inner_ratio", int(controller.inner_ratio), dsg.inner_ratio)):
        if have != want:
            raise SimulationError(f"the controller's {what} = {have!r} but the configuration's is "
                                  f"{want!r}; simulate a controller made for this configuration")
    if getattr(controller, "states", None) is not None:
        have = cfg.plant.description.states
        missing = [s for s in measured_states(controller) if s not in have]
        if missing:
            raise SimulationError(f"the controller measures {', '.join(missing)} but the simulated "
                                  f"plant's states are {', '.join(have)}; simulate it on a plant "
                                  "with those states")
