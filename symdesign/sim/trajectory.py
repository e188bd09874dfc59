"""The result of one closed-loop simulation: dense and sampled time series.

Plain numpy arrays, so metrics, plots, CSV traces and comparisons read the same data.

Dense arrays (``t``, ``q``, ``v``, ...) hold every integration point, including the
located switching events of the friction mode; sampled arrays (``tk``, ``yk``, ...)
hold one row per outer sample ``kT``: ``yk`` the sampled output, ``ck`` the command
held over the following interval, ``uk`` the motor force at ``kT``.

Friction modes: ``+1`` slipping forward, ``-1`` slipping backward, ``0`` sticking.

A plant described as data (docs/plants.md) has states beyond ``q`` and ``v``: their
dense and sampled series are in :attr:`Trajectory.states` and :attr:`Trajectory.statesk`
(by name, empty for the rigid axis), and the mode of each friction site in
:attr:`Trajectory.site_modes`; the trace adds them as columns after :data:`TRACE_HEADER`.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np

__all__ = ["Trajectory", "SLIP_FORWARD", "SLIP_BACKWARD", "STICK", "TRACE_HEADER"]

SLIP_FORWARD, SLIP_BACKWARD, STICK = 1, -1, 0
#: The columns of ``symdesign simulate --trace`` (one row per sample kT).
TRACE_HEADER = ("t", "r", "y", "c", "u", "q", "v")


@dataclass(frozen=True)
class Trajectory:
    """Time series of a simulated loop."""

    loop: str
    T: float
    # dense
    t: np.ndarray
    r: np.ndarray
    y: np.ndarray
    c: np.ndarray
    u: np.ndarray
    q: np.ndarray
    v: np.ndarray
    d: np.ndarray
    friction: np.ndarray
    mode: np.ndarray
    # sampled at kT
    tk: np.ndarray
    rk: np.ndarray
    yk: np.ndarray
    ck: np.ndarray
    uk: np.ndarray
    qk: np.ndarray
    vk: np.ndarray
    events: list[tuple[float, int, int]] = field(default_factory=list)
    info: dict[str, Any] = field(default_factory=dict)
    #: The plant's states beyond ``q`` and ``v``, dense (on ``t``), by name.
    states: dict[str, np.ndarray] = field(default_factory=dict)
    #: The same at each sample ``kT``.
    statesk: dict[str, np.ndarray] = field(default_factory=dict)
    #: The friction mode of each friction site (dense, on ``t``), by its state's name.
    site_modes: dict[str, np.ndarray] = field(default_factory=dict)

    @property
    def trace_header(self) -> tuple[str, ...]:
        """The trace's columns: :data:`TRACE_HEADER`, then the plant's further states."""
        return TRACE_HEADER + tuple(self.statesk)

    @property
    def error(self) -> np.ndarray:
        """Dense tracking error ``r - y``."""
        return self.r - self.y

    def trace_rows(self) -> list[tuple[float, ...]]:
        """Rows ``t, r, y, c, u, q, v`` (and the further states) at each sample ``kT``."""
        cols = (self.tk, self.rk, self.yk, self.ck, self.uk, self.qk, self.vk,
                *self.statesk.values())
        return [tuple(float(c[i]) for c in cols) for i in range(len(self.tk))]

    def inner_trace_rows(self, inner_ratio: int) -> list[tuple[float, ...]]:
        """Rows ``t, r, y, c, u, q, v`` at each inner sample ``j Ti`` (``Ti = T / inner_ratio``).

        ``q``, ``v``, ``r`` and ``y`` are the dense values at ``j Ti``; ``c`` and ``u`` are
        those held over ``[j Ti, (j + 1) Ti)`` (read inside that interval), so with a digital
        inner loop the row's ``u`` is exactly the force applied until the next row.
        """
        Ti = self.T / int(inner_ratio)
        n = int(round(float(self.tk[-1]) / Ti)) + 1 if len(self.tk) else 0
        n = min(n, int(np.floor(float(self.t[-1]) / Ti + 1e-9)) + 1)
        tj = np.arange(n) * Ti
        # The dense record at j Ti holds the force of the interval that ends there; any
        # point inside (j Ti, (j + 1) Ti] holds the one applied from j Ti.
        mid = np.minimum(tj + 0.999 * Ti, float(self.t[-1]))
        idx = np.clip(np.searchsorted(self.t, mid, side="right") - 1, 0, len(self.t) - 1)
        cols = (tj, np.interp(tj, self.t, self.r), np.interp(tj, self.t, self.y), self.c[idx],
                self.u[idx], np.interp(tj, self.t, self.q), np.interp(tj, self.t, self.v),
                *(np.interp(tj, self.t, x) for x in self.states.values()))
        return [tuple(float(c[i]) for c in cols) for i in range(n)]

