"""The dense output of an exact Coulomb run, from the same exact solution.

The exact simulator (:mod:`symdesign.sim.exact`) steps by samples: it keeps the state at
the start of every step, its friction mode, and the located events inside a step
(:class:`Run`).  :func:`dense_trajectory` evaluates the same exact solution
``z(t) = e^{M (t - t_a)} z(t_a)`` of each piece at the output grid (``resolution``
points per outer sample) and at the events, afterwards and vectorized over the steps: the
output grid never enters the event search, so it cannot change the event sequence or the
sampled outputs.  :class:`ModeSet` holds the three modes' transition maps
(:class:`~symdesign.sim.propagation.ModeMaps`) with their event functions.

Examples
--------
>>> import numpy as np
>>> from symdesign.config import config_from_dict
>>> from symdesign.sim.sampling import mode_matrices
>>> from symdesign.sim.scenario import Scenario
>>> cfg = config_from_dict({"plant": {"J": 0.0023, "Fc": 0.28, "Fv": 0.0176},
...                         "design": {"loop": "velocity", "Pv": 50.975}})
>>> mats = mode_matrices(cfg.plant, "velocity", Scenario(inner="digital"), None)
>>> force = mats.pop("force")
>>> modes = ModeSet(mats, force, 0.28, 0.0005)
>>> modes[0].nf, modes[1].nf                 # sticking: two event functions, slipping: one
(2, 1)
"""

from __future__ import annotations

import threading
from collections import OrderedDict
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import scipy.linalg

from symdesign.config import Config
from symdesign.sim.propagation import ModeMaps, mode_maps
from symdesign.sim.sampling import N_STATE, ONE, S1, C, Q, V
from symdesign.sim.scenario import SINE_DISTURBANCE, STEP_DISTURBANCE, Scenario
from symdesign.sim.trajectory import STICK, Trajectory

__all__ = ["ModeSet", "Run", "dense_trajectory", "reference_values", "disturbance_row"]


class ModeSet:
    """The transition maps of the three friction modes over the step ``h``, made on first
    use: slipping in direction ``m`` holds while ``m v > 0``, sticking while
    ``|F| < Fc`` (``F = force @ z``).  ``Fc = 0``: one linear mode, no events."""

    def __init__(self, mats: dict, force: np.ndarray, Fc: float, h: float) -> None:
        self.mats, self.force, self.Fc, self.h = mats, np.asarray(force, dtype=float), Fc, h
        self._maps: dict[int, ModeMaps] = {}

    def rows(self, mode: int) -> np.ndarray:
        """The event functions of ``mode`` (positive while it holds)."""
        if self.Fc == 0.0:
            return np.zeros((0, N_STATE))
        if mode == STICK:
            one = np.zeros(N_STATE)
            one[ONE] = self.Fc
            return np.array([one - self.force, one + self.force])
        r = np.zeros((1, N_STATE))
        r[0, V] = float(mode)
        return r

    def __getitem__(self, mode: int) -> ModeMaps:
        m = self._maps.get(mode)
        if m is None:
            m = mode_maps(self.mats[mode], self.rows(mode), self.h)
            self._maps[mode] = m
        return m


@dataclass
class Run:
    """What an exact run keeps: the state and mode at each step's start, at each sample
    (after the controller's update), and the events inside a step, per step index:
    ``(offset in the step, state, new mode)``."""

    starts: list = field(default_factory=list)
    modes: list = field(default_factory=list)
    samples: list = field(default_factory=list)
    sample_modes: list = field(default_factory=list)
    segments: dict = field(default_factory=dict)


def reference_values(cfg: Config, t: np.ndarray) -> np.ndarray:
    """``r(t)`` of the configuration's reference over an array of times.

    Examples
    --------
    >>> from symdesign.config import config_from_dict
    >>> cfg = config_from_dict({"plant": {"J": 1.0, "Fc": 0.0, "Fv": 0.0},
    ...                         "design": {"loop": "position"}, "reference": {"kind": "ramp"}})
    >>> reference_values(cfg, np.array([0.0, 0.5])).tolist()
    [0.0, 0.5]
    """
    ref = cfg.reference
    t = np.asarray(t, dtype=float)
    if ref.kind == "step":
        return np.full(t.shape, float(ref.amplitude))
    if ref.kind == "ramp":
        return ref.amplitude * t
    return ref.amplitude * np.sin(ref.omega * t)


def disturbance_row(scenario: Scenario, size: int = N_STATE) -> np.ndarray:
    """The row over ``z`` of the disturbance ``d``.

    Examples
    --------
    >>> disturbance_row(Scenario(disturbance="step"))[ONE]
    np.float64(-1.0)
    """
    row = np.zeros(size)
    if scenario.disturbance == "step":
        row[ONE] = STEP_DISTURBANCE
    elif scenario.disturbance == "sine":
        row[S1] = SINE_DISTURBANCE[0]
    return row


def _output_rows(force: np.ndarray, scenario: Scenario) -> np.ndarray:
    """Rows over ``z`` of ``q, v, c, F = u + d, d``."""
    out = np.zeros((5, N_STATE))
    out[0, Q], out[1, V], out[2, C] = 1.0, 1.0, 1.0
    out[3] = force
    out[4] = disturbance_row(scenario)
    return out


def dense_trajectory(cfg: Config, loop: str, T: float, scenario: Scenario, modes: ModeSet,
                     run: Run, smp: dict, events: list, info: dict[str, Any], *, steps: int,
                     per_step: int) -> Trajectory:
    """The :class:`Trajectory` of an exact run: the samples as the run took them, the
    dense series on ``per_step`` points per step (``steps`` steps per outer sample) and at
    every located event."""
    OUT = _output_rows(modes.force, scenario)
    h = modes.h
    hd = h / per_step
    n_steps = len(run.modes)
    n_samples = len(run.samples) - 1
    NP = steps * per_step
    n_grid = n_samples * NP + 1
    Z = np.concatenate(run.starts).reshape(n_steps, N_STATE)
    mode_of_step = np.array(run.modes, dtype=int)
    # The regular grid, output by output: column 1 + s * per_step + p is the point p + 1 of
    # step s; the columns k * NP (a sample's end point) are the samples, set below.
    dense = np.empty((5, n_grid))
    body = dense[:, 1:].reshape(5, n_steps, per_step)
    pmode = np.empty(n_grid, dtype=int)
    pmode[1:] = np.repeat(mode_of_step, per_step)
    # The runs of steps in one mode (a mode changes only at an event): one product each.
    cuts = [0, *(np.nonzero(mode_of_step[1:] != mode_of_step[:-1])[0] + 1).tolist(), n_steps]
    for a, b in zip(cuts[:-1], cuts[1:]):
        G = _grid_rows(modes.mats[int(mode_of_step[a])], OUT, hd, per_step)[1]  # (5, n, per_step)
        np.matmul(Z[None, a:b], G, out=body[:, a:b])
    # Steps with events: the grid points after the first event come from their piece.
    offsets = np.arange(1, per_step + 1) * hd
    ev_t, ev_vals, ev_modes, ev_idx = [], [], [], []
    for s_idx, segs in run.segments.items():
        k, i_step = divmod(s_idx, steps)
        t0 = k * T + i_step * h
        bounds = [seg[0] for seg in segs] + [np.inf]
        for n, (a, za, ma) in enumerate(segs):
            ev_t.append(t0 + a)
            ev_vals.append(OUT @ za)
            ev_modes.append(ma)
            count = int(np.searchsorted(offsets, a, side="left"))
            ev_idx.append((k, 1 + i_step * per_step + count))
            first = int(np.searchsorted(offsets, a, side="right"))
            last = int(np.searchsorted(offsets, bounds[n + 1], side="left"))
            if first >= last:
                continue
            zz = modes[ma].propagate(za, float(offsets[first] - a))
            D = _grid_rows(modes.mats[ma], OUT, hd, per_step)[0]   # (per_step + 1, 5, N_STATE)
            body[:, s_idx, first:last] = (D[: last - first] @ zz).T
            pmode[1 + s_idx * per_step + first: 1 + s_idx * per_step + last] = ma
    S = np.concatenate(run.samples).reshape(-1, N_STATE) @ OUT.T               # (n + 1, 5)
    dense[:, ::NP] = S.T
    pmode[::NP] = run.sample_modes
    tt = np.empty(n_grid)
    tt[:-1] = (np.arange(n_samples)[:, None] * T + np.arange(NP)[None, :] * hd).reshape(-1)
    tt[-1] = n_samples * T
    dmode = pmode
    if ev_t:
        order = sorted(range(len(ev_t)), key=lambda j: (ev_idx[j], ev_t[j]))
        pos = [ev_idx[j][0] * NP + ev_idx[j][1] for j in order]
        tt, dense, dmode = _insert_events(pos, (tt, np.array(ev_t)[order]),
                                          (dense, np.array(ev_vals)[order].T),
                                          (dmode, np.array(ev_modes, dtype=int)[order]))
    qq, vv, cc, FF, dd = dense
    # While sticking, static friction balances the applied force.
    fr = np.where(dmode == STICK, FF, dmode * modes.Fc + cfg.plant.Fv * vv)
    rr = reference_values(cfg, tt)
    return Trajectory(
        loop=loop, T=T, t=tt, r=rr, y=qq if loop == "position" else vv, c=cc, u=FF - dd,
        q=qq, v=vv, d=dd, friction=fr, mode=dmode,
        tk=np.array(smp["t"]), rk=np.array(smp["r"]), yk=np.array(smp["y"]),
        ck=np.array(smp["c"]), uk=np.array(smp["u"]), qk=np.array(smp["q"]),
        vk=np.array(smp["v"]), events=events, info=info)


def _insert_events(pos: list[int], *pairs: tuple[np.ndarray, np.ndarray]) -> list[np.ndarray]:
    """For each ``(a, values)``: ``a`` with ``values[..., j]`` inserted before its column
    ``pos[j]`` (``pos`` sorted), as ``np.insert(a, pos, values, axis=-1)``, by slices.

    Examples
    --------
    >>> _insert_events([1, 1, 3], (np.arange(4.0), np.array([7.0, 8.0, 9.0])))[0].tolist()
    [0.0, 7.0, 8.0, 1.0, 2.0, 9.0, 3.0]
    """
    out = []
    for a, values in pairs:
        n = a.shape[-1]
        b = np.empty(a.shape[:-1] + (n + len(pos),), dtype=a.dtype)
        prev = 0
        for j, p in enumerate(pos):
            b[..., prev + j: p + j] = a[..., prev:p]
            b[..., p + j] = values[..., j]
            prev = p
        b[..., prev + len(pos):] = a[..., prev:]
        out.append(b)
    return out


_GRIDS: OrderedDict = OrderedDict()
_GRIDS_LOCK = threading.Lock()
#: The output grids kept per process (:func:`_grid_rows`).
_GRIDS_SIZE = 64


def _grid_rows(M: np.ndarray, OUT: np.ndarray, hd: float, per_step: int
               ) -> tuple[np.ndarray, np.ndarray]:
    """``OUT e^{M i hd}`` for ``i = 0 .. per_step`` (shape ``(per_step + 1, rows, n)``), and
    the same for ``i >= 1`` laid out for ``Z @ G`` (shape ``(5, n, per_step)``); made once
    per process for the same arguments (the last :data:`_GRIDS_SIZE` kept)."""
    key = (M.tobytes(), OUT.tobytes(), float(hd), int(per_step))
    with _GRIDS_LOCK:
        got = _GRIDS.get(key)
        if got is not None:
            _GRIDS.move_to_end(key)
            return got
    E = scipy.linalg.expm(M * hd)
    D = np.empty((per_step + 1, OUT.shape[0], M.shape[0]))
    P = np.eye(M.shape[0])
    for i in range(per_step + 1):
        D[i] = OUT @ P
        P = E @ P
    G = np.ascontiguousarray(D[1:].transpose(1, 2, 0))
    D.setflags(write=False)
    G.setflags(write=False)
    with _GRIDS_LOCK:
        _GRIDS[key] = (D, G)
        while len(_GRIDS) > _GRIDS_SIZE:
            _GRIDS.popitem(last=False)
    return D, G
