"""The inner loop of a design, described once: its continuous and its digital law.

The hierarchical inner loop (docs/method.md §3 and §4) closes a velocity loop around
the plant, and in the position loop a proportional position loop around that::

    rv = c                    (velocity loop)        rv = Pp (c - q)      (position loop)
    u  = w - K v              (velocity loop)        u  = w - K1 v - K2 q

    continuous (the thesis):  w' = Pv (rv - v)
    digital, every Ti:        w[k+1] = w[k] + Ti Pv (rv[k] - v[k]),
                              u = clamp(u*, u_max), and the integrator holds while u* is
                              saturated and the error rv - v drives it further
                              (conditional-integration anti-windup, :func:`saturate`)

:class:`InnerLoop` holds the numbers of one design's inner loop (loop kind, gains,
``Ti``, ``u_max``).  Its methods state the law in any arithmetic — floats, or SymPy
symbols, which is how the code printers (:mod:`symdesign.codegen.printing`) write the
generated ``inner_step`` — and derive from it what the numeric users need: the rows of
the continuous law over the loop's signals (the simulator's augmented state,
:mod:`symdesign.sim.sampling`) and the closed inner loop on a linear plant (the
effort-limited deadbeat's force map, :mod:`symdesign.designs.effort`).  The numeric
twin (:mod:`symdesign.twin.law`) keeps its own statement on purpose: it is the
independent reference the generated code is checked against.

Examples
--------
>>> il = InnerLoop(loop="position", K=(1.5, 532.0), Pv=50.0, Pp=1500.0, Ti=0.0005)
>>> il.force_row()                   # u = w - K1 v - K2 q
{'q': -532.0, 'v': -1.5, 'w': 1.0}
>>> il.integrator_row()              # w' = Pv (Pp (c - q) - v)
{'c': 75000.0, 'q': -75000.0, 'v': -50.0}
>>> saturate(2.5, 0.1, 2.0)          # saturated and the error drives it further: hold
(2.0, False)
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from symdesign.config import LOOPS

__all__ = ["InnerLoop", "saturate", "INNER_METHOD"]

#: The digital law in one line (the generated files' docstrings print it).
INNER_METHOD = ("forward Euler: w[k+1] = w[k] + Ti Pv (rv[k] - v[k]); integration is held "
                "while the motor force is saturated and the error drives it further "
                "(conditional-integration anti-windup)")


def saturate(u_star: float, e: float, u_max: float | None) -> tuple[float, bool]:
    """The clamp of the digital law and its anti-windup: ``(u, integrate)``.

    ``u = clamp(u_star, u_max)``; ``integrate`` is false while ``u_star`` is saturated
    and the error ``e`` drives it further (``u_star > u_max`` with ``e > 0``, or
    ``u_star < -u_max`` with ``e < 0``).  ``u_max = None``: no limit.

    Examples
    --------
    >>> saturate(2.5, -0.1, 2.0), saturate(0.5, 1.0, None)
    ((2.0, True), (0.5, True))
    """
    if u_max is None:
        return u_star, True
    u = min(max(u_star, -u_max), u_max)
    return u, not ((u_star > u_max and e > 0.0) or (u_star < -u_max and e < 0.0))


@dataclass(frozen=True)
class InnerLoop:
    """The inner loop of one design: loop kind, gains, inner sample time and force limit.

    Parameters
    ----------
    loop
        ``"velocity"`` or ``"position"``.
    K
        State feedback: ``(K,)`` on ``v`` (velocity loop), ``(K1, K2)`` on ``v`` and ``q``
        (position loop).
    Pv, Pp
        The integrator's gain and the position loop's proportional gain (``None`` in
        the velocity loop).
    Ti
        The digital law's sample time (``None``: only the continuous law is used).
    u_max
        The digital law's force limit (``None``: unlimited).
    states
        The states ``K`` multiplies, in ``K``'s order (a described plant's feedback
        states, :attr:`~symdesign.designs.closed_form.Design.states`); ``()``: the rigid
        axis's ``v`` (velocity loop) or ``v, q`` (position loop).

    The gains may be numbers or SymPy symbols; the rows and matrices need numbers.

    Examples
    --------
    >>> import sympy as sp
    >>> K, Pv, Ti = sp.symbols("K Pv Ti")
    >>> law = InnerLoop(loop="velocity", K=(K,), Pv=Pv, Ti=Ti)
    >>> c, v, w = sp.symbols("c v w")
    >>> law.force(w, 0, v), law.integrator_increment(law.velocity_demand(c, 0), v)
    (-K*v + w, Pv*Ti*(c - v))
    """

    loop: str
    K: tuple[Any, ...]
    Pv: Any
    Pp: Any = None
    Ti: Any = None
    u_max: float | None = None
    states: tuple[str, ...] = ()

    def __post_init__(self) -> None:
        if self.loop not in LOOPS:
            raise ValueError(f"loop {self.loop!r} is not one of {', '.join(LOOPS)}")
        if self.states:
            needed = ("v",) if self.loop == "velocity" else ("q", "v")
            if len(self.K) != len(self.states) or not set(needed) <= set(self.states):
                raise ValueError(f"the {self.loop} loop over the states {', '.join(self.states)} "
                                 f"needs one gain per state and the states {', '.join(needed)}; "
                                 f"got {len(self.K)} gains")
        elif len(self.K) != (1 if self.loop == "velocity" else 2):
            raise ValueError(f"the {self.loop} loop has {1 if self.loop == 'velocity' else 2} "
                             f"state-feedback gains, not {len(self.K)}")

    @classmethod
    def of(cls, design) -> InnerLoop:
        """The inner loop of an evaluated design (:class:`~symdesign.designs.evaluate.Design`)."""
        cfg = design.config
        return cls(loop=cfg.design.loop, K=tuple(design.K), Pv=design.Pv, Pp=design.Pp,
                   Ti=cfg.design.inner_period, u_max=cfg.limits.u_max,
                   states=tuple(getattr(design, "states", ())))

    # -- the law, in any arithmetic
    def velocity_demand(self, c, q):
        """``rv = c`` (velocity loop) or ``Pp (c - q)`` (position loop)."""
        if self.loop == "velocity":
            return c
        return self.Pp * (c - q)

    def force(self, w, q, v):
        """The motor force before the limit: ``u* = w - K v`` or ``w - K1 v - K2 q``.

        The rigid axis's; a loop over named :attr:`states` takes them all
        (:meth:`state_force`), so it is refused here rather than read wrongly.
        """
        if self.states:
            raise ValueError(f"the loop over the states {', '.join(self.states)} needs every one of "
                             "them: use state_force(w, x)")
        if self.loop == "velocity":
            return w - self.K[0] * v
        return w - self.K[0] * v - self.K[1] * q

    @property
    def feedback_states(self) -> tuple[str, ...]:
        """The states ``K`` multiplies, in ``K``'s order: :attr:`states`, or the rigid
        axis's ``("v",)`` / ``("v", "q")``.

        Examples
        --------
        >>> InnerLoop(loop="position", K=(1.0, 2.0), Pv=1.0).feedback_states
        ('v', 'q')
        >>> InnerLoop(loop="position", K=(1.0, 2.0, 3.0, 4.0), Pv=1.0,
        ...           states=("q", "v", "q_l", "v_l")).feedback_states
        ('q', 'v', 'q_l', 'v_l')
        """
        return self.states or (("v",) if self.loop == "velocity" else ("v", "q"))

    def state_force(self, w, x):
        """The force before the limit over named states: ``u* = w - sum_i K_i x[s_i]``,
        ``s_i`` the :attr:`feedback_states` (``x`` maps each name to its value).

        For the rigid axis it is :meth:`force`: ``w - K v`` or ``w - K1 v - K2 q``.

        Examples
        --------
        >>> import sympy as sp
        >>> law = InnerLoop(loop="position", K=sp.symbols("K_0:4"), Pv=1.0,
        ...                 states=("q", "v", "q_l", "v_l"))
        >>> law.state_force(sp.Symbol("w"), {s: sp.Symbol(s) for s in law.feedback_states})
        -K_0*q - K_1*v - K_2*q_l - K_3*v_l + w
        """
        return w - sum(k * x[s] for k, s in zip(self.K, self.feedback_states))

    def integrator_rate(self, rv, v):
        """The continuous law's ``w' = Pv (rv - v)``."""
        return self.Pv * (rv - v)

    def integrator_increment(self, rv, v):
        """The digital law's forward-Euler step ``Ti Pv (rv - v)`` (held by :func:`saturate`)."""
        return self.Ti * self.Pv * (rv - v)

    # -- the continuous law as linear rows (numbers)
    def force_row(self) -> dict[str, float]:
        """``u`` as a row over ``w, v, q``: ``u = row["w"] w + row["v"] v + row["q"] q``."""
        unit = {"w": (1.0, 0.0, 0.0), "q": (0.0, 1.0, 0.0), "v": (0.0, 0.0, 1.0)}
        return {k: float(self.force(*x)) for k, x in sorted(unit.items())}

    def integrator_row(self) -> dict[str, float]:
        """``w'`` as a row over ``c, q, v`` (the held command, position and velocity)."""
        unit = {"c": (1.0, 0.0, 0.0), "q": (0.0, 1.0, 0.0), "v": (0.0, 0.0, 1.0)}
        return {k: float(self.integrator_rate(self.velocity_demand(c, q), v))
                for k, (c, q, v) in sorted(unit.items())}

    def closed_loop(self, J: float, damping: float, spring: float = 0.0
                    ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """The continuous inner loop closed around ``J v' = u - damping v - spring q``.

        ``x' = A x + B c``, ``y = Cy x``, ``u = Cu x`` with ``x = (v, w)`` (velocity loop,
        ``y = v``) or ``(q, v, w)`` (position loop, ``y = q``).

        Examples
        --------
        >>> A, B, Cy, Cu = InnerLoop(loop="velocity", K=(0.5,), Pv=50.0).closed_loop(1.0, 0.1)
        >>> A.tolist(), B.tolist(), Cu.tolist()
        ([[-0.6, 1.0], [-50.0, 0.0]], [0.0, 50.0], [-0.5, 1.0])
        """
        f, i = self.force_row(), self.integrator_row()
        if self.loop == "velocity":
            A = np.array([[(f["v"] - damping) / J, f["w"] / J], [i["v"], 0.0]])
            B = np.array([0.0, i["c"]])
            return A, B, np.array([1.0, 0.0]), np.array([f["v"], f["w"]])
        A = np.array([[0.0, 1.0, 0.0],
                      [(f["q"] - spring) / J, (f["v"] - damping) / J, f["w"] / J],
                      [i["q"], i["v"], 0.0]])
        B = np.array([0.0, 0.0, i["c"]])
        return A, B, np.array([1.0, 0.0, 0.0]), np.array([f["q"], f["v"], f["w"]])
