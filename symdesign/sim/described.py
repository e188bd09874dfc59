"""Exact sampled-data simulation of a described plant: Coulomb stick–slip at every site.

The plant is a description's numeric plant ``x' = A x + B u + E f + G d``
(:mod:`symdesign.sim.linear_plant`), ``f_s`` the Coulomb friction of each site ``s`` (a
state carrying ``friction(s)``), all sharing ``Fc``:

* a site **slips** in direction ``m = +-1`` with ``f_s = m Fc`` while ``m s > 0``;
* a site **sticks** with ``s = 0`` held exactly, its force the one that makes ``s' = 0``,
  while ``|f_s| <= Fc``.  Several sites sticking at once hold together: their forces
  solve the small linear system ``E[S, S] f_S = -(the rest of s')_S``.  A stuck site breaks
  away when its force reaches ``Fc``, in the direction of the net force on it
  (``sgn f_s``); a slipping site that reaches ``s = 0`` sticks if the forces then needed
  to hold every stuck site are within ``Fc``, else the site with the largest excess
  slips on in the direction of its force and the others are tried again.

So a two-mass axis sticks at the motor while its load still rings on the spring.  In
each combination of site modes the loop (plant, continuous inner loop, held inputs,
disturbance oscillator) is linear, ``z' = M z`` in the augmented state

``z = (x_1 .. x_n, w, c, u, sin Wt, cos Wt, 1)``,

and is propagated over each step by its exact transition map, with the events located as
the first zero of a short sum of exponentials — the machinery of the rigid simulator
(:class:`~symdesign.sim.propagation.ModeMaps`: no event missed however short, none found
that is not there), one map per mode and step made once per process.  The dense output
is evaluated afterwards from the same exact pieces, so it changes neither the events nor
the samples (``dense=False`` skips it).

The controller is any :class:`~symdesign.sim.controller.Controller`: its ``inner_step``
takes the true plant's states it names (:func:`~symdesign.sim.controller.measured_states`);
its continuous inner loop is ``w' = Pv (rv - v)``, ``u = w - K . x`` over the states
``K`` is a row over (:func:`~symdesign.sim.controller.feedback_states`).  A rigid
design's controller on a two-mass true plant measures the motor's ``q`` and ``v``.

Examples
--------
>>> from symdesign.config import config_from_dict
>>> cfg = config_from_dict({"plant": {"J": 0.0023, "Fc": 0.28, "Fv": 0.0176},
...                         "design": {"loop": "velocity", "Pv": 50.975},
...                         "true_plant": {"structure": "two_mass", "J_l": 0.0069, "k": 40.0,
...                                        "c": 0.01, "Fv_l": 0.0}})
>>> class Hold:                                    # a constant force of 0.2 N < Fc
...     loop, T, Ti, inner_ratio = "velocity", 0.01, 0.0005, 20
...     K, Pv, Pp = (), None, None
...     def reset(self): pass
...     def outer_step(self, r, y): return 0.0
...     def inner_step(self, c, q, v): return 0.2
>>> tr = simulate_described(cfg, Hold(), Scenario(duration=0.05, inner="digital"))
>>> float(abs(tr.v).max()), float(abs(tr.states["v_l"]).max()), set(tr.mode.tolist())
(0.0, 0.0, {0})
"""

from __future__ import annotations

import math

import numpy as np

from symdesign.config import Config
from symdesign.sim.controller import (
    Controller,
    Gains,
    check_controller,
    feedback_states,
    measured_states,
)
from symdesign.sim.dense import _grid_rows, reference_values
from symdesign.sim.linear_plant import LinearPlant, linear_plant
from symdesign.sim.propagation import ModeMaps, mode_maps
from symdesign.sim.sampling import DIVERGENCE_BOUND, check_chatter, divergence_bound, finite, timing
from symdesign.sim.scenario import (
    SINE_DISTURBANCE,
    STEP_DISTURBANCE,
    Scenario,
    SimulationError,
    reference_function,
)
from symdesign.sim.trajectory import SLIP_FORWARD, STICK, Trajectory

__all__ = ["simulate_described", "DescribedModes"]


class DescribedModes:
    """The loop's matrix, friction rows, event rows and transition maps of each mode.

    A mode is a tuple with one entry per friction site: ``+1``, ``-1`` (slipping) or ``0``
    (sticking).  ``base`` is the plant's rate ``x'`` as rows over ``z`` with no friction;
    ``extra`` the rows of ``w, c, u, sin, cos, 1``.
    """

    def __init__(self, lp: LinearPlant, base: np.ndarray, extra: np.ndarray, h: float) -> None:
        self.lp, self.base, self.extra, self.h = lp, base, extra, h
        self.n, self.N = lp.n, base.shape[1]
        self.one = self.N - 1
        self.vs = lp.site_index
        self.Fc = lp.Fc
        self._mats: dict[tuple[int, ...], tuple[np.ndarray, np.ndarray]] = {}
        self._maps: dict[tuple[int, ...], ModeMaps] = {}
        self._rows: dict[tuple[int, ...], tuple[np.ndarray, list[int]]] = {}

    def matrix(self, mode: tuple[int, ...]) -> tuple[np.ndarray, np.ndarray]:
        """``(M, F)``: ``z' = M z`` and each site's friction force ``F @ z`` in ``mode``."""
        got = self._mats.get(mode)
        if got is not None:
            return got
        E, n = self.lp.E, self.n
        X = self.base.copy()
        F = np.zeros((len(mode), self.N))
        for i, m in enumerate(mode):
            if m != STICK:
                F[i, self.one] = m * self.Fc
        slip = [i for i, m in enumerate(mode) if m != STICK]
        stuck = [i for i, m in enumerate(mode) if m == STICK]
        if slip:
            X += E[:, slip] @ F[slip]
        if stuck:
            rows = [self.vs[i] for i in stuck]
            Ess = E[np.ix_(rows, stuck)]
            try:
                F[stuck] = -np.linalg.solve(Ess, X[rows])
            except np.linalg.LinAlgError:
                raise SimulationError("the friction sites " + ", ".join(self.lp.sites[i] for i in stuck)
                                      + " cannot stick together: their forces are not determined "
                                      "(a singular system)") from None
            X += E[:, stuck] @ F[stuck]
            X[rows] = 0.0                      # a stuck site's rate is exactly 0
        M = np.zeros((self.N, self.N))
        M[:n] = X
        M[n:] = self.extra
        M.setflags(write=False)
        F.setflags(write=False)
        self._mats[mode] = (M, F)
        return M, F

    def rows(self, mode: tuple[int, ...]) -> tuple[np.ndarray, list[int]]:
        """The event functions of ``mode`` (positive while it holds) and the site of each:
        ``m s`` for a slipping site, ``Fc - f_s`` and ``Fc + f_s`` for a stuck one."""
        got = self._rows.get(mode)
        if got is not None:
            return got
        if self.Fc == 0.0:
            return np.zeros((0, self.N)), []
        F = self.matrix(mode)[1]
        out, owner = [], []
        for i, m in enumerate(mode):
            if m != STICK:
                r = np.zeros(self.N)
                r[self.vs[i]] = float(m)
                out.append(r)
                owner.append(i)
            else:
                one = np.zeros(self.N)
                one[self.one] = self.Fc
                out += [one - F[i], one + F[i]]
                owner += [i, i]
        self._rows[mode] = (np.array(out).reshape(-1, self.N), owner)
        return self._rows[mode]

    def __getitem__(self, mode: tuple[int, ...]) -> ModeMaps:
        m = self._maps.get(mode)
        if m is None:
            m = mode_maps(self.matrix(mode)[0], self.rows(mode)[0], self.h)
            self._maps[mode] = m
        return m

    def settle(self, z: np.ndarray, mode: list[int], orders: dict[int, int]) -> tuple[int, ...]:
        """The consistent mode from ``mode`` at ``z``: every stuck site whose holding force
        exceeds ``Fc`` (the largest excess first) slips in its force's direction, its
        event's zero of order 1 recorded in ``orders``."""
        while True:
            stuck = [i for i, m in enumerate(mode) if m == STICK]
            if not stuck:
                return tuple(mode)
            f = self.matrix(tuple(mode))[1] @ z
            worst, at = 0.0, -1
            for i in stuck:
                excess = abs(float(f[i])) - self.Fc
                if not excess <= 0.0 and (at < 0 or excess > worst):
                    worst, at = excess, i
            if at < 0:
                return tuple(mode)
            mode[at] = SLIP_FORWARD if f[at] > 0 else -SLIP_FORWARD
            orders[at] = 1


def _event_orders(modes: DescribedModes, mode: tuple[int, ...], orders: dict[int, int]):
    """The ``orders`` tuple of ``first_event`` for the event rows of ``mode`` (``None``: none)."""
    if not any(orders.values()):
        return None
    owner = modes.rows(mode)[1]
    return tuple(orders.get(i, 0) if mode[i] != STICK else 0 for i in owner)


def simulate_described(cfg: Config, controller: Controller, scenario: Scenario | None = None, *,
                       gains: Gains | None = None, dense: bool = True) -> Trajectory:
    """Simulate ``controller`` on the described true plant of ``cfg`` (exact stick-slip).

    Same arguments and result as :func:`symdesign.sim.exact.simulate`, which sends a
    plant that is not the rigid axis here; ``dense=False`` leaves the dense series at the
    samples only (the events and samples are the same).

    Raises
    ------
    SimulationError
        A controller output is not finite, the loop chatters or diverges, the duration
        is out of bounds, the controller is not one made for ``cfg`` or measures a state
        the plant lacks, or the plant's friction law is not Coulomb's.
    ConfigError
        The plant is not linear apart from its friction (:func:`linear_plant`), or has
        no state ``v`` (``q`` in the position loop).
    """
    scenario = Scenario() if scenario is None else scenario
    cfg = cfg.simulated()
    if cfg.plant.friction_law != "coulomb":
        raise SimulationError(f"plant.model = {cfg.plant.friction_law!r}: a plant described as data "
                              "is simulated with Coulomb friction only (model = 'coulomb')")
    check_controller(controller, cfg)
    lp = linear_plant(cfg.plant)
    loop = controller.loop
    iq, iv = lp.index("q"), lp.index("v")
    y_index = iq if loop == "position" else iv
    meas = [lp.index(s) for s in measured_states(controller)]
    digital = scenario.inner == "digital"
    if not digital and gains is None:
        gains = Gains.of(controller)
    if scenario.disturbance != "none" and lp.G is None:
        raise SimulationError(f"disturbance {scenario.disturbance!r}: the plant has no friction(v) "
                              "on its velocity v, where the disturbance force acts; simulate it with "
                              "disturbance 'none'")
    T, ratio, per_inner, hd, n_samples = timing(float(controller.T), int(controller.inner_ratio),
                                                scenario)
    n = lp.n
    W, C, U, S1, S2, ONE = range(n, n + 6)
    N = n + 6
    u_row = np.zeros(N)                      # the input as a row over z
    w_row = np.zeros(N)                      # w' as a row over z
    if digital:
        u_row[U] = 1.0
    else:
        u_row[W] = 1.0
        for name, k in zip(feedback_states(gains, loop), gains.K, strict=True):
            u_row[lp.index(name)] -= k
        w_row[iv] -= gains.Pv
        if loop == "position":
            if gains.Pp is None:
                raise SimulationError("the position loop's controller has no Pp")
            w_row[C] += gains.Pv * gains.Pp
            w_row[iq] -= gains.Pv * gains.Pp
        else:
            w_row[C] += gains.Pv
    d_row = np.zeros(N)
    if scenario.disturbance == "step":
        d_row[ONE] = STEP_DISTURBANCE
    elif scenario.disturbance == "sine":
        d_row[S1] = SINE_DISTURBANCE[0]
    base = np.zeros((n, N))
    base[:, :n] = lp.A
    base += np.outer(lp.B, u_row)
    if lp.G is not None:
        base += np.outer(lp.G, d_row)
    omega_d = 2 * math.pi * SINE_DISTURBANCE[1]
    extra = np.zeros((6, N))
    extra[0] = w_row
    extra[S1 - n, S2], extra[S2 - n, S1] = omega_d, -omega_d
    steps = ratio if digital else 1
    h = T / steps
    modes = DescribedModes(lp, base, extra, h)
    linear = lp.Fc == 0.0
    vs = lp.site_index
    r_of = reference_function(cfg)

    z = np.zeros(N)
    z[S2], z[ONE] = 1.0, 1.0
    controller.reset()
    samples, sample_modes, sample_t, sample_r = [], [], [], []
    starts, step_modes, segments = [], [], {}
    events: list[tuple[float, int, int]] = []
    site_events: list[tuple[float, str, int, int]] = []
    orders: dict[int, int] = {}
    # At rest at t = 0: every site sticks until the first step's force check frees it.
    mode = tuple([SLIP_FORWARD if linear else STICK] * len(vs))
    pending = None
    bound = divergence_bound(cfg.reference.amplitude, lp.Fc, scenario.duration)
    loop_site = lp.sites.index("v") if "v" in lp.sites else None
    live = list(range(n)) + [W, C, U]

    def record(te: float, old: tuple[int, ...], new: tuple[int, ...]) -> None:
        for i, (a, b) in enumerate(zip(old, new)):
            if a != b:
                site_events.append((te, lp.sites[i], a, b))
                if i == loop_site:
                    events.append((te, a, b))

    with np.errstate(over="ignore", invalid="ignore"):
        for k in range(n_samples + 1):
            t = k * T
            r = r_of(t)
            c = float(controller.outer_step(r, float(z[y_index])))
            if not math.isfinite(c):
                finite(c, "outer_step", k, T)
            z[C] = c
            for i in range(steps):
                t0 = t + i * h
                if digital:
                    u = float(controller.inner_step(c, *(float(z[j]) for j in meas)))
                    if not math.isfinite(u):
                        finite(u, "inner_step", k, T)
                    z[U] = u
                if STICK in mode and not linear:     # a jump of the force may break one loose
                    orders = {}
                    new = modes.settle(z, list(mode), orders)
                    if new != mode:
                        record(t0, mode, new)
                        mode, pending = new, _event_orders(modes, new, orders)
                if i == 0:
                    sample_t.append(t)
                    sample_r.append(r)
                    samples.append(z.copy())
                    sample_modes.append(mode)
                    if k == n_samples:
                        break
                starts.append(z)
                step_modes.append(mode)
                mm = modes[mode]
                if pending is None:
                    ok, end = mm.certify(z)
                    if ok:
                        for m, j in zip(mode, vs):
                            if m == STICK:
                                end[j] = 0.0
                        z = end
                        continue
                done, segs = 0.0, None
                while True:
                    s, zz, f = mm.first_event(z, h - done, pending)
                    pending = None
                    if s is None:
                        for m, j in zip(mode, vs):
                            if m == STICK:
                                zz[j] = 0.0
                        z = zz
                        break
                    done += s
                    te = t0 + done
                    zz = zz.copy()
                    site = modes.rows(mode)[1][f]
                    nm = list(mode)
                    orders = {}
                    for m, j in zip(mode, vs):
                        if m == STICK:
                            zz[j] = 0.0
                    zz[vs[site]] = 0.0
                    if mode[site] == STICK:          # breakaway, in the force's direction
                        fs = float(modes.matrix(mode)[1][site] @ zz)
                        nm[site] = SLIP_FORWARD if fs > 0 else -SLIP_FORWARD
                        orders[site] = 2             # s = 0 and s' = 0 at a breakaway
                        new = modes.settle(zz, nm, orders)
                    else:                            # a slipping site at rest: stick or reverse
                        nm[site] = STICK
                        new = modes.settle(zz, nm, orders)
                    record(te, mode, new)
                    if segs is None:
                        segs = segments.setdefault(len(step_modes) - 1, [])
                    segs.append((done, zz, new))
                    check_chatter(site_events, te + T, te)
                    mode, z = new, zz
                    pending = _event_orders(modes, mode, orders)
                    mm = modes[mode]
                    if done >= h:
                        break
            if k < n_samples and not float(np.abs(z[live]).max()) <= bound:
                _diverged(z[live], bound, k, t + T, (*lp.states, "w", "c", "u"))

    Zs = np.array(samples).reshape(-1, N)
    smp = {"t": sample_t, "r": sample_r, "y": Zs[:, y_index], "c": Zs[:, C],
           "u": Zs @ u_row, "q": Zs[:, iq], "v": Zs[:, iv]}
    info = {"inner": scenario.inner, "disturbance": scenario.disturbance,
            "dense_step": hd if dense else T, "duration": n_samples * T,
            "plant": cfg.plant.structure, "site_events": site_events}
    out = _Outputs(lp, modes, u_row, d_row, C, iq, iv, loop_site)
    per_step = (per_inner if digital else ratio * per_inner) if dense else 0
    return _trajectory(cfg, loop, T, out, modes, Zs, sample_modes, starts, step_modes, segments,
                       smp, events, info, steps=steps, per_step=per_step)


def _diverged(values: np.ndarray, bound: float, k: int, t: float, names) -> None:
    """The closed loop diverged: :class:`SimulationError` naming the entry, as
    :func:`~symdesign.sim.sampling.check_bounded` does for the rigid axis."""
    a = np.abs(values)
    i = int(np.argmax(np.where(np.isfinite(a), a, np.inf)))
    raise SimulationError(f"the closed loop diverged: |{names[i]}| = {float(a[i]):.3g} exceeds the bound "
                          f"{bound:.3g} ({DIVERGENCE_BOUND:g} times max(1, |A|, Fc, |d|) (1 + duration)^2) "
                          f"at sample k={k} (t={t:.6g} s); the simulation stopped there")


class _Outputs:
    """The dense output's rows over ``z`` per mode: every state, ``c``, ``u``, ``d`` and the
    friction force at ``v``."""

    def __init__(self, lp, modes, u_row, d_row, C, iq, iv, loop_site) -> None:
        self.lp, self.modes, self.loop_site = lp, modes, loop_site
        N = modes.N
        base = np.zeros((lp.n + 4, N))
        base[np.arange(lp.n), np.arange(lp.n)] = 1.0
        base[lp.n, C] = 1.0
        base[lp.n + 1] = u_row
        base[lp.n + 2] = d_row
        self.base = base
        self._rows: dict[tuple[int, ...], np.ndarray] = {}

    def __call__(self, mode: tuple[int, ...]) -> np.ndarray:
        got = self._rows.get(mode)
        if got is None:
            got = self.base.copy()
            if self.loop_site is not None:
                got[-1] = self.modes.matrix(mode)[1][self.loop_site]
            got.setflags(write=False)
            self._rows[mode] = got
        return got


def _trajectory(cfg, loop, T, out, modes, Zs, sample_modes, starts, step_modes, segments, smp,
                events, info, *, steps, per_step) -> Trajectory:
    """The :class:`Trajectory` of a run: the samples as taken, and the dense series on
    ``per_step`` points per step and at every event (``per_step = 0``: the samples only)."""
    lp = out.lp
    n = lp.n
    h = modes.h
    ts = [np.asarray(smp["t"], dtype=float)]
    vals = [np.array([out(m) @ z for m, z in zip(sample_modes, Zs)]).reshape(-1, n + 4)]
    pmodes = list(sample_modes)
    prio = [np.ones(len(Zs))]                 # a sample sorts after the points of its time
    if per_step:
        hd = h / per_step
        offsets = np.arange(1, per_step + 1) * hd
        grid_t, grid_v, grid_m = [], [], []
        for s_idx, (z_start, m_start) in enumerate(zip(starts, step_modes)):
            k, i_step = divmod(s_idx, steps)
            t0 = k * T + i_step * h
            pieces = [(0.0, z_start, m_start), *segments.get(s_idx, [])]
            # The end of an outer sample's last step is the next sample, kept as taken.
            limit = per_step - 1 if i_step == steps - 1 else per_step
            for j, (a, za, ma) in enumerate(pieces):
                b = pieces[j + 1][0] if j + 1 < len(pieces) else math.inf
                if j:                               # the event itself
                    grid_t.append(t0 + a)
                    grid_v.append(out(ma) @ za)
                    grid_m.append(ma)
                first = 0 if j == 0 else int(np.searchsorted(offsets, a, side="right"))
                stop = min(int(np.searchsorted(offsets, b, side="right")), limit)
                if first >= stop:
                    continue
                D = _grid_rows(modes.matrix(ma)[0], out(ma), hd, per_step)[0]
                if j == 0:
                    rows = D[1 + first: 1 + stop] @ za
                else:
                    rows = D[: stop - first] @ modes[ma].propagate(za, float(offsets[first] - a))
                grid_t.extend((t0 + offsets[first:stop]).tolist())
                grid_v.extend(rows)
                grid_m.extend([ma] * (stop - first))
        if grid_t:
            ts.append(np.array(grid_t))
            vals.append(np.array(grid_v).reshape(-1, n + 4))
            pmodes.extend(grid_m)
            prio.append(np.zeros(len(grid_t)))
    tt = np.concatenate(ts)
    V = np.concatenate(vals)
    order = np.lexsort((np.concatenate(prio), tt))
    tt, V = tt[order], V[order]
    M = np.array(pmodes, dtype=int).reshape(len(pmodes), -1)[order]
    iq, iv = lp.index("q"), lp.index("v")
    qq, vv = V[:, iq], V[:, iv]
    cc, uu, dd, fr = V[:, n], V[:, n + 1], V[:, n + 2], V[:, n + 3]
    if out.loop_site is None:
        fr = np.zeros_like(tt)
        dmode = np.full(tt.shape, SLIP_FORWARD)
    else:
        dmode = M[:, out.loop_site]
    others = [s for s in lp.states if s not in ("q", "v")]
    Zk = Zs[:, :n]
    return Trajectory(
        loop=loop, T=T, t=tt, r=reference_values(cfg, tt), y=qq if loop == "position" else vv,
        c=cc, u=uu, q=qq, v=vv, d=dd, friction=fr, mode=dmode,
        tk=np.array(smp["t"]), rk=np.array(smp["r"]), yk=np.asarray(smp["y"]),
        ck=np.asarray(smp["c"]), uk=np.asarray(smp["u"]), qk=np.asarray(smp["q"]),
        vk=np.asarray(smp["v"]), events=events, info=info,
        states={s: V[:, lp.index(s)] for s in others},
        statesk={s: Zk[:, lp.index(s)] for s in others},
        site_modes={s: M[:, i] for i, s in enumerate(lp.sites)})
