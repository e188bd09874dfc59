"""Batched exact simulation: one controller on many Coulomb plants at once.

A robustness sweep simulates the same nominal controller on many perturbed true plants
(``J``, ``Fc``, ``Fv``).  :func:`simulate_batch` advances the augmented state
(:mod:`symdesign.sim.sampling`) of every row of a batch together, numpy over rows, each
row in its own friction mode:

* **The common step is one product.**  Over a step the mode's transition map
  ``e^{M h}`` (made per row, by scaling and squaring a Taylor series) carries the state,
  and the Taylor coefficients of the mode's event functions over the step, one product
  from the state, prove that no event falls in it (the bound of
  :meth:`~symdesign.sim.propagation.ModeMaps.certify`).
* **Events are located over rows.**  The rows whose step may hold an event are searched
  together (:func:`_locate_rows`): the search of
  :meth:`~symdesign.sim.propagation.ModeMaps.first_event` (Taylor parts, Bernstein
  coefficients isolating a crossing, bisection and Newton's method) elementwise over
  rows.  What it cannot decide goes through ``first_event`` with the row's own maps
  from that point, exactly as :func:`symdesign.sim.exact.simulate_coulomb` does.
* **A row's arithmetic does not depend on its batch.**  Every operation is elementwise
  over rows or a product of one row's own arrays: the small matrix products are
  ``numpy.matmul`` of stacks, one BLAS call per row with the same shapes for every row
  (never one product across rows, whose blocking would depend on the batch size), and
  products across rows are explicit sums in a fixed index order.  So a row gives the
  same bits whichever rows share its batch and however a sweep is chunked.

:func:`simulate_batch_metrics` gives each row's metrics instead of its trajectory (the
same bits as :func:`~symdesign.sim.metrics.metrics` of it, read over rows by
:func:`~symdesign.sim.row_metrics.metrics_rows`; no :class:`Trajectory` is made): what a
sweep keeps.

The controller enters as its linear outer law, read from the generated controller's
coefficients (``N1_i``, ``N2_i``, ``Dc_i``: ``Dc(q) c = N1(q) r - N2(q) y``) and checked
against its ``outer_step`` on a probe sequence.  :func:`coverage` says what is covered
(the Coulomb law with ``Fc > 0``, the continuous inner loop, an unlimited linear outer
law); a row outside it is ``None`` in the result, for the caller's per-row path.

The result agrees with :func:`~symdesign.sim.exact.simulate` on the sampled outputs to
about 1e-15 relative and has the same events; it is not bit-identical to it, whose
route through a step (stacked certify product, dyadic propagation) rounds differently
(``tests/sim/test_batch_simulation.py``).

Examples
--------
>>> import numpy as np
>>> from symdesign.config import load_config
>>> from symdesign.sim.loader import generated_controller
>>> from symdesign.sim.scenario import Scenario
>>> cfg = load_config("examples/velocity_settling.toml")
>>> ctl = generated_controller(cfg)
>>> out = simulate_batch(cfg, ctl, Scenario(duration=0.1),
...                      {"J": np.array([0.0023, 0.0025]), "Fc": np.array([0.28, 0.4])})
>>> [round(float(tr.yk[-1]), 3) for tr in out]
[0.983, 0.993]
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from symdesign.config import Config
from symdesign.sim.controller import Controller, Gains, check_controller
from symdesign.sim.dense import disturbance_row, reference_values
from symdesign.sim.propagation import (
    _BERNSTEIN_PARTS,
    _BERNSTEIN_TOL,
    MAX_TAYLOR_LEVEL,
    ModeMaps,
    _bernstein_matrix,
)
from symdesign.sim.row_metrics import metrics_rows
from symdesign.sim.sampling import (
    N_STATE,
    ONE,
    S2,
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
    timing,
)
from symdesign.sim.scenario import Scenario, SimulationError, reference_function
from symdesign.sim.trajectory import SLIP_BACKWARD, SLIP_FORWARD, STICK, Trajectory

__all__ = ["OuterLaw", "outer_law", "coverage", "simulate_batch", "simulate_batch_metrics",
           "BATCH_PARAMETERS"]

#: The plant parameters a batch may vary, one value per row each.
BATCH_PARAMETERS = ("J", "Fc", "Fv")
#: The Taylor degree of the event functions over a step.
_DEGREE = 30
#: Terms past :data:`_DEGREE` whose size decides whether one Taylor part covers a step.
_TAIL = 10
#: The Taylor remainder's bound, relative to the state (as in the propagation module).
_REMAINDER = 1e-22
#: Rows of a batch computed together (the memory of the dense output stays bounded);
#: a row's arithmetic does not depend on it.
_BLOCK = 256
#: Extra halvings of the Taylor parts for a step the coarse parts do not certify.
_FINE = 3
_MODES = (SLIP_FORWARD, SLIP_BACKWARD, STICK)
#: Rows whose metrics are computed together (their dense arrays stay in the cache); a
#: row's metrics do not depend on it.
_METRIC_ROWS = 16


# --------------------------------------------------------------------- the outer law

@dataclass(frozen=True)
class OuterLaw:
    """``c_k = sum_i N1_i r_{k-i} - sum_{j>=1} Dc_j c_{k-j} - sum_i N2_i y_{k-i}``."""

    n1: tuple[float, ...]
    n2: tuple[float, ...]
    dc: tuple[float, ...]          # Dc_1, Dc_2, ... (Dc_0 = 1)

    def step(self, r: Any, y: Any, hist: dict[str, list]) -> Any:
        """The command for reference ``r`` and output ``y`` (scalars or arrays over
        rows); ``hist`` holds the past values, newest first, and is updated."""
        rs, ys, cs = [r] + hist["r"], [y] + hist["y"], hist["c"]
        c = self.n1[0] * r
        for a, x in zip(self.n1[1:], rs[1:]):
            c = c + a * x
        for a, x in zip(self.dc, cs):
            c = c - a * x
        for a, x in zip(self.n2, ys):
            c = c - a * x
        hist["r"] = rs[: len(self.n1) - 1]
        hist["y"] = ys[: len(self.n2) - 1]
        hist["c"] = ([c] + cs)[: len(self.dc)]
        return c

    def history(self, zero: Any) -> dict[str, list]:
        """The zero past of a reset controller."""
        return {"r": [zero] * (len(self.n1) - 1), "y": [zero] * (len(self.n2) - 1),
                "c": [zero] * len(self.dc)}


def _coefficients(cls: Any, prefix: str, first: int) -> tuple[float, ...]:
    out, i = [], first
    while isinstance(getattr(cls, f"{prefix}_{i}", None), (int, float)):
        out.append(float(getattr(cls, f"{prefix}_{i}")))
        i += 1
    return tuple(out)


def outer_law(controller: Controller) -> OuterLaw | None:
    """The linear outer law of a generated controller, from its coefficients, or ``None``
    when it has none or its ``outer_step`` does not follow it (a limit, compensation,
    single precision): checked to 1e-12 on a probe sequence, then the controller is reset.

    Examples
    --------
    >>> from symdesign.config import load_config
    >>> from symdesign.sim.loader import generated_controller
    >>> law = outer_law(generated_controller(load_config("examples/velocity_settling.toml")))
    >>> len(law.n1), len(law.n2), len(law.dc)
    (1, 2, 1)
    """
    n1, n2, dc = (_coefficients(controller, "N1", 0), _coefficients(controller, "N2", 0),
                  _coefficients(controller, "Dc", 1))
    if not n1 or not n2 or getattr(controller, "C_MAX", None) is not None:
        return None
    law = OuterLaw(n1, n2, dc)
    rng = np.random.default_rng(12345)
    probe = rng.uniform(-1.0, 1.0, (24, 2))
    hist = law.history(0.0)
    try:
        controller.reset()
        ok = True
        for r, y in probe:
            want = float(controller.outer_step(float(r), float(y)))
            got = law.step(float(r), float(y), hist)
            if not abs(want - got) <= 1e-12 * max(1.0, abs(want)):
                ok = False
                break
    finally:
        controller.reset()
    return law if ok else None


def coverage(cfg: Config, controller: Controller, scenario: Scenario) -> str | None:
    """Why the batched path does not cover this run (``None``: it does).

    Per row, a plant with ``Fc = 0`` or a non-Coulomb friction law is not covered either
    (:func:`simulate_batch` returns ``None`` for it).

    Examples
    --------
    >>> from symdesign.config import load_config
    >>> from symdesign.sim.loader import generated_controller
    >>> cfg = load_config("examples/velocity_settling.toml")
    >>> coverage(cfg, generated_controller(cfg), Scenario(inner="digital"))
    'the digital inner loop'
    """
    if scenario.inner != "continuous":
        return "the digital inner loop"
    if cfg.simulated_plant.friction_law != "coulomb":
        return f"the friction law {cfg.simulated_plant.friction_law!r}"
    if not cfg.simulated_plant.is_rigid:
        return f"the {cfg.simulated_plant.structure} plant (symdesign.sim.described)"
    if getattr(controller, "states", None) is not None:
        return "a controller that states its measured states"
    if outer_law(controller) is None:
        return "an outer law that is not the linear law of its coefficients"
    return None


# -------------------------------------------------- row-independent linear algebra

def _mm(A: np.ndarray, B: np.ndarray) -> np.ndarray:
    """``A @ B`` over the last two axes: ``numpy.matmul`` of a stack, which multiplies
    the stack's matrices one by one (one BLAS product of each row's own small matrices,
    never a product across rows), so a row's bits do not depend on its batch."""
    return np.matmul(A, B)


def _mv_rows(A: np.ndarray, z: np.ndarray) -> np.ndarray:
    """``A[i] @ z[i]`` of every row ``i`` (``A``: ``(g, ..., n)``, ``z``: ``(g, n)``; the
    result ``(g, ...)``): one BLAS product per row, of that row's own arrays (the same
    shape for every row), so a row's bits do not depend on its batch."""
    g, n = z.shape
    if not g:
        return np.zeros(A.shape[:-1])
    out = np.matmul(A.reshape(g, -1, n), z[:, :, None])
    return out.reshape(A.shape[:-1])


def _mv(A: np.ndarray, z: np.ndarray) -> np.ndarray:
    """``A @ z`` (``A``: ``(..., m, n)``, ``z``: ``(..., n)``), explicit fixed-order sum
    (the dense output's products: the same bits however its rows and steps are gathered)."""
    acc = A[..., 0] * z[..., 0, None]
    for i in range(1, A.shape[-1]):
        acc = acc + A[..., i] * z[..., i, None]
    return acc


def _dot(row: np.ndarray, z: np.ndarray) -> np.ndarray:
    """``z @ row`` over rows of ``z`` (``row``: ``(n,)``), explicit fixed-order sum."""
    acc = z[..., 0] * row[0]
    for i in range(1, row.shape[-1]):
        acc = acc + z[..., i] * row[i]
    return acc


def _expm(A: np.ndarray, scale: np.ndarray | None = None) -> np.ndarray:
    """``e^A`` of every matrix of a stack: balancing by the diagonal ``scale`` (powers
    of two, so exact), scaling each by its own power of two, a Taylor series of degree
    24 and squaring; row by row the same arithmetic."""
    n = A.shape[-1]
    if scale is not None:
        A = A * (scale[None, :] / scale[:, None])
    norm = np.abs(A).sum(axis=-1).max(axis=-1)
    s = np.maximum(0, np.ceil(np.log2(np.maximum(norm, 1e-300)))).astype(int)
    As = A * np.ldexp(1.0, -s)[:, None, None]
    eye = np.broadcast_to(np.eye(n), A.shape)
    E = eye + As / 24.0
    for k in range(23, 0, -1):                 # Horner: I + As/1 (I + As/2 (...))
        E = eye + _mm(As, E) / float(k)
    for j in range(int(s.max()) if s.size else 0):
        E = np.where((j < s)[:, None, None], _mm(E, E), E)
    if scale is not None:
        E = E * (scale[:, None] / scale[None, :])
    return E


def _balance(M: np.ndarray) -> np.ndarray:
    """The diagonal (powers of two) that balances the nominal ``M``: the same for every
    row, so a row's arithmetic does not depend on its batch."""
    import scipy.linalg
    return scipy.linalg.matrix_balance(M, permute=False, separate=True)[1][0]


# --------------------------------------------------------------- a row's own maps

class _RowMaps(ModeMaps):
    """:class:`ModeMaps` of one row made from the batch's data: ``2**level`` Taylor parts
    of degree :data:`_DEGREE` over the step, and the batch's transition maps."""

    def __init__(self, blk: _Block, m: int, i: int, h: float) -> None:
        M = blk.M[m][i]
        n = M.shape[0]
        level = int(blk.level[m][i])
        self.M, self.n, self.h = M, n, float(h)
        self.rows = blk.rows[m][i]
        self.nf = self.rows.shape[0]
        self.level, self.parts, self.dT, self.degree = level, 2**level, self.h / 2.0**level, _DEGREE
        part = blk.phi_part[m][i]
        maps = {level: part}
        for j in range(level - 1, 0, -1):            # the dyadic maps e^{M h / 2**j}
            maps[j] = maps[j + 1] @ maps[j + 1]
        maps[0] = blk.phi[m][i]
        self._phi = maps
        self.taylor = blk.taylor[m][i]
        TR = blk.TR[m][i]
        self.taylor_rows = TR
        self._part, self._part_rows = part, None
        # (No certify product: the batch certifies its common steps itself, _certify.)
        self._k = np.arange(_DEGREE + 1, dtype=float)

    @property
    def part_rows(self) -> np.ndarray:
        """The event functions' Taylor rows on every part, made on first use (a row's
        maps that only propagate, for the dense output, never need them)."""
        if self._part_rows is None:
            n = self.n
            pw = np.empty((self.parts, n, n))
            pw[0] = np.eye(n)
            for j in range(1, self.parts):
                pw[j] = self._part @ pw[j - 1]
            self._part_rows = np.einsum("kfj,ijm->ikfm", self.taylor_rows, pw)
        return self._part_rows

    def _taylor_state(self, z: np.ndarray, x: float) -> np.ndarray:
        """The state ``x`` of a part after ``z``: the Taylor polynomial as one product with
        the powers of ``x`` (rather than a loop of Horner steps; the same to rounding)."""
        return np.power(x, self._k) @ (self.taylor @ z)


@dataclass
class _Block:
    """The per-row data of a block of rows, per friction mode."""

    M: dict            # (b, n, n)
    rows: dict         # (b, nf, n) event functions
    phi: dict          # (b, n, n) e^{M h}
    level: dict        # (b,) halvings of the step to the Taylor parts; -1: none suffices
    phi_part: dict     # (b, n, n) e^{M h / 2**level}
    TR: dict           # (b, K + 1, nf, n): event functions' Taylor rows over a part
    balance: dict      # (n,) the nominal mode's balancing diagonal
    fine_of: dict      # (r, A over a fine part): what the finer parts are made from
    taylor: dict       # (b, K + 1, n, n): (M dT)^k / k! over a part
    Fc: np.ndarray
    bound: np.ndarray
    TR_fine: dict = None   # as TR and phi_part, over 2**_FINE times as many parts: made
    phi_fine: dict = None  # for the whole block when a step first needs them (rarely)

    def fine(self, mode: int) -> tuple[np.ndarray, np.ndarray]:
        """The event functions' Taylor rows and the map over the finer parts of ``mode``."""
        if self.TR_fine is None:
            self.TR_fine, self.phi_fine = {}, {}
        if mode not in self.TR_fine:
            r, Af = self.fine_of[mode]
            t = r
            coeffs = [t]
            for k in range(1, _DEGREE + 1):
                t = _mm(t, Af) / float(k)
                coeffs.append(t)
            shape = self.phi[mode].shape
            self.TR_fine[mode] = np.stack(coeffs, axis=1)
            self.phi_fine[mode] = np.broadcast_to(_expm(Af, self.balance[mode]), shape)
        return self.TR_fine[mode], self.phi_fine[mode]


def _block(mats: dict, force: np.ndarray, J, Fc, Fv, h: float, amplitude: float,
           duration: float) -> _Block:
    b = len(J)
    M, rows, phi, level, phi_part, TR, bal = {}, {}, {}, {}, {}, {}, {}
    fine_of, taylor = {}, {}
    for mode in _MODES:
        if mode != STICK:                          # as mode_matrices, row by row
            Mm = np.broadcast_to(mats[mode], (b, N_STATE, N_STATE)).copy()
            Mm[:, V, :] = force[None, :] / J[:, None]
            Mm[:, V, V] -= Fv / J
            Mm[:, V, ONE] -= mode * Fc / J
            r = np.zeros((b, 1, N_STATE))
            r[:, 0, V] = float(mode)
        else:
            # Sticking, the plant's J, Fc, Fv do not enter M: one matrix for every row
            # (the same bits as made row by row), only the event functions differ.
            Mm = np.array(mats[mode], dtype=float)[None]
            one = np.zeros((b, N_STATE))
            one[:, ONE] = Fc
            r = np.stack([one - force[None, :], one + force[None, :]], axis=1)
        bal[mode] = _balance(mats[mode])
        ph, lev, part, Pm, Af = _mode_maps(Mm * h, bal[mode])
        # The event functions' Taylor rows over a part, and over the finer parts.
        TRm = np.stack([_mm(r, Pm[:, k]) for k in range(_DEGREE + 1)], axis=1)
        shape = (b, N_STATE, N_STATE)
        M[mode], rows[mode] = np.broadcast_to(Mm, shape), r
        phi[mode], phi_part[mode] = np.broadcast_to(ph, shape), np.broadcast_to(part, shape)
        level[mode] = np.broadcast_to(lev, (b,))
        taylor[mode] = np.broadcast_to(Pm, (b,) + Pm.shape[1:])
        TR[mode], fine_of[mode] = TRm, (r, Af)
    bound = np.array([divergence_bound(amplitude, float(f), duration) for f in Fc])
    return _Block(M, rows, phi, level, phi_part, TR, bal, fine_of, taylor,
                  np.asarray(Fc, dtype=float), bound)


def _mode_maps(A: np.ndarray, bal: np.ndarray):
    """For ``A = M h`` of each row: ``e^A``, the least level whose Taylor parts of degree
    :data:`_DEGREE` leave a remainder below :data:`_REMAINDER` (``-1``: none up to
    :data:`~symdesign.sim.propagation.MAX_TAYLOR_LEVEL`), the map over one part, the
    Taylor matrices ``(A / 2**level)^k / k!`` and ``A`` over the finer parts."""
    g = A.shape[0]
    phi = _expm(A, bal)
    lev = np.full(g, -1)
    part = np.zeros_like(A)
    Pm = np.zeros((g, _DEGREE + 1, N_STATE, N_STATE))
    for L in range(MAX_TAYLOR_LEVEL + 1):
        idx = np.nonzero(lev < 0)[0]
        if not len(idx):
            break
        AL = A[idx] * 2.0**-L
        # The remainder of the whole motion's series (as for ModeMaps, whose Taylor
        # polynomial also carries the state to a located event), in the max-row norm.
        P = np.broadcast_to(np.eye(N_STATE), AL.shape)
        powers = [P]
        tail = np.zeros(len(idx))
        for k in range(1, _DEGREE + _TAIL + 1):
            P = _mm(AL, P) / float(k)
            norm = np.abs(P).sum(axis=2).max(axis=1)
            if k <= _DEGREE:
                powers.append(P)
            else:
                tail = tail + norm
        ok = np.isfinite(tail) & (tail <= _REMAINDER) & (norm <= _REMAINDER * 1e-3)
        good = idx[ok]
        lev[good] = L
        Pm[good] = np.stack(powers, axis=1)[ok]
        part[good] = phi[good] if L == 0 else _expm(AL[ok], bal)
    Af = A * np.ldexp(1.0, -(np.maximum(lev, 0) + _FINE))[:, None, None]
    return phi, lev, part, Pm, Af


def _free(TR: np.ndarray, P: np.ndarray, z: np.ndarray, parts: int) -> np.ndarray:
    """Rows whose event functions stay positive on every one of ``parts`` Taylor parts:
    ``c_0 + min(c_1, 0) - sum_{k>=2} |c_k| > 0`` on each (``x`` in ``[0, 1]``)."""
    good = np.ones(len(z), dtype=bool)
    for i in range(parts):
        if i:
            z = _mv_rows(P, z)
        Cf = _mv_rows(TR, z)                        # (g, K + 1, nf)
        acc = Cf[:, 0] + np.minimum(Cf[:, 1], 0.0)
        for k in range(2, Cf.shape[1]):
            acc = acc - np.abs(Cf[:, k])
        good &= (acc > 0.0).all(axis=1)
    return good


def _certify(blk: _Block, m: int, sel: np.ndarray, z: np.ndarray) -> np.ndarray:
    """Rows (of ``sel``, states ``z``) proven free of events over the step, on the Taylor
    parts of their level, else on parts :data:`_FINE` levels finer; ``False`` where no
    level suffices."""
    ok = np.zeros(len(sel), dtype=bool)
    lev = blk.level[m][sel]
    for L in np.unique(lev):
        if L < 0:
            continue
        g = np.nonzero(lev == L)[0]
        rows = sel[g]
        good = _free(blk.TR[m][rows], blk.phi_part[m][rows], z[g], 2**int(L))
        again = np.nonzero(~good)[0]
        if len(again):
            r2 = rows[again]
            TR_fine, phi_fine = blk.fine(m)
            good[again] = _free(TR_fine[r2], phi_fine[r2], z[g][again],
                                2**(int(L) + _FINE))
        ok[g] = good
    return ok


# ---------------------------------------------------------------------- simulation

def simulate_batch(cfg: Config, controller: Controller, scenario: Scenario | None,
                   params: dict[str, Any]) -> list[Trajectory | SimulationError | None]:
    """Simulate ``controller`` on the plants ``cfg.simulated_plant`` with ``params``
    (``J``, ``Fc``, ``Fv``: one value per row each; the others from ``cfg``).

    Parameters
    ----------
    cfg
        The configuration the controller was made for; its true plant is the base of
        every row.
    controller
        A generated controller (its outer law is read from its coefficients).
    scenario
        As for :func:`~symdesign.sim.exact.simulate`; must be covered (:func:`coverage`).
    params
        Per-row plant parameters (1-D arrays of one length, or scalars).

    Returns
    -------
    list
        Per row, the :class:`Trajectory` :func:`~symdesign.sim.exact.simulate` gives (to
        rounding), the :class:`SimulationError` it would raise, or ``None`` for a row the
        batched path does not cover (``Fc = 0``).

    Raises
    ------
    ParameterError
        An unknown parameter name, or arrays of different lengths.
    SimulationError
        The run is not covered (:func:`coverage`), or its duration is out of bounds.

    Examples
    --------
    >>> from symdesign.config import load_config
    >>> from symdesign.sim.loader import generated_controller
    >>> cfg = load_config("examples/velocity_settling.toml")
    >>> tr, = simulate_batch(cfg, generated_controller(cfg), Scenario(duration=0.05),
    ...                      {"Fc": [0.3]})
    >>> [(round(t, 6), a, b) for t, a, b in tr.events]
    [(0.002755, 0, 1)]
    """
    return _simulate_rows(cfg, controller, scenario, params, None)


def simulate_batch_metrics(cfg: Config, controller: Controller, scenario: Scenario | None,
                           params: dict[str, Any], *, reference_kind: str, band: float = 0.02,
                           reversal_window: float = 0.1) -> list[dict | SimulationError | None]:
    """As :func:`simulate_batch`, but per row the metrics of its trajectory (the dict
    :func:`symdesign.sim.metrics.metrics` gives for the :class:`Trajectory`
    :func:`simulate_batch` returns, the same bits) instead of the trajectory, which is
    never made: what a sweep keeps.

    Parameters
    ----------
    cfg, controller, scenario, params
        As for :func:`simulate_batch`.
    reference_kind, band, reversal_window
        As for :func:`~symdesign.sim.metrics.metrics`.

    Returns
    -------
    list
        Per row, the metrics dict, the :class:`SimulationError` of the row, or ``None``
        for a row the batched path does not cover.

    Examples
    --------
    >>> from symdesign.config import load_config
    >>> from symdesign.sim.loader import generated_controller
    >>> cfg = load_config("examples/velocity_settling.toml")
    >>> m, = simulate_batch_metrics(cfg, generated_controller(cfg), Scenario(duration=0.05),
    ...                             {"Fc": [0.3]}, reference_kind="step")
    >>> m["events"]
    1
    """
    from symdesign.sim.metrics import _checked_kind

    options = {"reference_kind": _checked_kind(reference_kind), "band": band,
               "reversal_window": reversal_window}
    return _simulate_rows(cfg, controller, scenario, params, options)


def _simulate_rows(cfg, controller, scenario, params, metric_options) -> list:
    from symdesign.errors import ParameterError

    scenario = Scenario() if scenario is None else scenario
    cfg = cfg.simulated()
    unknown = sorted(set(params) - set(BATCH_PARAMETERS))
    if unknown:
        raise ParameterError(f"batch parameter {unknown[0]!r} is not one of "
                             f"{', '.join(BATCH_PARAMETERS)}")
    base = cfg.plant
    arrays = {k: np.atleast_1d(np.asarray(params.get(k, getattr(base, k)), dtype=float))
              for k in BATCH_PARAMETERS}
    n_rows = max(len(a) for a in arrays.values())
    for k, a in arrays.items():
        if len(a) == 1:
            arrays[k] = np.repeat(a, n_rows)
        elif len(a) != n_rows:
            raise ParameterError(f"batch parameter {k} has {len(a)} values, not {n_rows}")
    why = coverage(cfg, controller, scenario)
    if why is not None:
        raise SimulationError(f"the batched simulation does not cover {why}")
    check_work(cfg.design.sample_time, cfg.design.inner_ratio, scenario.duration)
    check_controller(controller, cfg)
    out: list[Trajectory | SimulationError | None] = []
    for lo in range(0, n_rows, _BLOCK):
        sl = slice(lo, min(lo + _BLOCK, n_rows))
        out.extend(_simulate_block(cfg, controller, scenario,
                                   {k: a[sl] for k, a in arrays.items()}, metric_options))
    return out


def _simulate_block(cfg: Config, controller: Controller, scenario: Scenario,
                    arrays: dict[str, np.ndarray], metric_options: dict | None = None) -> list:
    J, Fc, Fv = arrays["J"], arrays["Fc"], arrays["Fv"]
    b = len(J)
    law = outer_law(controller)
    gains = Gains.of(controller)
    loop = controller.loop
    T, ratio, per_inner, _, n_samples = timing(float(controller.T), int(controller.inner_ratio),
                                               scenario)
    h = T
    mats = mode_matrices(cfg.plant, loop, scenario, gains)
    force = mats.pop("force")
    blk = _block(mats, force, J, Fc, Fv, h, cfg.reference.amplitude, scenario.duration)
    r_of = reference_function(cfg)
    y_index = Q if loop == "position" else V
    covered = (Fc > 0.0) & np.isfinite(J) & (J > 0.0)
    active = covered.copy()
    errors: dict[int, SimulationError] = {}
    z = np.zeros((b, N_STATE))
    z[:, S2], z[:, ONE] = 1.0, 1.0
    mode = np.full(b, STICK)
    pending: dict[int, tuple] = {}             # rows whose mode starts at a zero (orders)
    events: list[list] = [[] for _ in range(b)]
    segments: list[dict] = [{} for _ in range(b)]
    samples = np.empty((b, n_samples + 1, N_STATE))
    sample_modes = np.empty((b, n_samples + 1), dtype=int)
    starts = np.empty((b, n_samples, N_STATE))
    modes = np.empty((b, n_samples), dtype=int)
    hist = law.history(np.zeros(b))
    row_maps: dict[tuple[int, int], _RowMaps] = {}
    t_r = []

    def maps_of(i: int, m: int) -> _RowMaps:
        mm = row_maps.get((i, m))
        if mm is None:
            mm = _RowMaps(blk, m, i, h)
            row_maps[(i, m)] = mm
        return mm

    def fail(i: int, exc: SimulationError) -> None:
        errors[i] = exc
        active[i] = False

    with np.errstate(over="ignore", invalid="ignore"):
        for k in range(n_samples + 1):
            t = k * T
            r = r_of(t)
            t_r.append(r)
            c = law.step(r, z[:, y_index].copy(), hist)
            bad = active & ~np.isfinite(c)
            for i in np.nonzero(bad)[0]:
                try:
                    finite(float(c[i]), "outer_step", k, T)
                except SimulationError as exc:
                    fail(int(i), exc)
            z[:, C] = c
            # A jump of the applied force may break a sticking row loose.
            F = _dot(force, z)
            st = active & (mode == STICK)
            loose = st & ~(np.abs(F) <= Fc)
            for i in np.nonzero(loose)[0]:
                new = SLIP_FORWARD if F[i] > 0 else SLIP_BACKWARD
                events[i].append((t, STICK, new))
                mode[i] = new
                pending[int(i)] = (1,)
            samples[:, k] = z
            sample_modes[:, k] = mode
            if k == n_samples:
                break
            starts[:, k] = z
            modes[:, k] = mode
            new_z = z.copy()
            slow = np.zeros(b, dtype=bool)
            for m in _MODES:
                sel = np.nonzero(active & (mode == m))[0]
                if not len(sel):
                    continue
                zs = z[sel]
                ok = _certify(blk, m, sel, zs)
                end = _mv_rows(blk.phi[m][sel], zs)
                if m == STICK:
                    end[:, V] = 0.0
                new_z[sel] = end
                slow[sel[~ok]] = True
            for i in pending:
                slow[i] = active[i]
            _event_rows([int(i) for i in np.nonzero(slow)[0]], z, mode, pending, t, h, k, T,
                        force, Fc, blk, maps_of, events, segments, new_z, covered, active,
                        fail)
            pending = {i: o for i, o in pending.items() if active[i]}
            z = new_z
            big = active & ~(np.abs(z[:, :U + 1]).max(axis=1) <= blk.bound)
            for i in np.nonzero(big)[0]:
                try:
                    check_bounded(z[i], float(blk.bound[i]), k, t + T)
                except SimulationError as exc:
                    fail(int(i), exc)
    d_row = disturbance_row(scenario, N_STATE)
    u_row = force - d_row
    result: list = []
    per_step = ratio * per_inner
    grids = _grids(blk, mode_set=set(np.unique(modes).tolist()) | set(np.unique(sample_modes)
                                                                        .tolist()),
                   force=force, d_row=d_row, hd=h / per_step, per_step=per_step)
    if metric_options is not None:
        return _block_metrics(cfg, loop, T, i_ok=[i for i in range(b) if i not in errors
                                                  and covered[i]],
                              errors=errors, b=b, blk=blk, grids=grids, starts=starts,
                              modes=modes, samples=samples, sample_modes=sample_modes,
                              segments=segments, events=events, y_index=y_index,
                              per_step=per_step, h=h, maps_of=maps_of,
                              options=metric_options)
    vals_all = _dense_values(grids, starts, modes, per_step)
    for i in range(b):
        if i in errors:
            result.append(errors[i])
        elif not covered[i]:
            result.append(None)
        else:
            result.append(_trajectory(cfg, loop, T, scenario, i, blk, grids, vals_all[i],
                                      starts[i], modes[i], samples[i], sample_modes[i],
                                      segments[i], events[i], t_r, u_row, y_index, force,
                                      per_step, h, maps_of, float(Fc[i]), float(Fv[i])))
    return result


class _NotCovered(Exception):
    """One Taylor part does not cover a step of this row: the per-row path takes it."""


def _event_rows(idx, z, mode, pending, t0, h, k, T, force, Fc, blk, maps_of, events,
                segments, new_z, covered, active, fail) -> None:
    """The step of the rows ``idx`` whose step may hold an event: their events located
    together (:func:`_locate_rows`, rows of one mode, level and orders at a time), event
    after event, until each row's step ends; a row the vectorized search cannot decide
    goes through :func:`_event_step` from that point.  Sets ``new_z``, ``mode`` and
    ``pending`` of each row, and appends its events and segments."""
    level = blk.level
    work = [(i, int(mode[i]), pending.pop(i, None), 0.0, z[i].copy()) for i in idx]
    while work:
        groups: dict = {}
        for item in work:
            i, m, orders = item[0], item[1], item[2]
            groups.setdefault((m, int(level[m][i]), orders), []).append(item)
        work = []
        for (m, L, orders), items in groups.items():
            if L < 0:
                for item in items:
                    covered[item[0]] = active[item[0]] = False
                continue
            rows = np.array([item[0] for item in items])
            done = np.array([item[3] for item in items])
            s, out, undecided = _locate_rows(blk, m, L, rows, np.stack([it[4] for it in items]),
                                             h - done, orders, h)
            for j, (i, _, _, d, zi) in enumerate(items):
                if undecided[j]:
                    try:
                        new_z[i], left = _event_step(i, zi.copy(), m, orders, t0, h, k, T,
                                                     force, float(Fc[i]), maps_of, events[i],
                                                     segments[i], mode, level, done=d)
                        if left is not None:
                            pending[i] = left
                    except _NotCovered:
                        covered[i] = active[i] = False
                    except SimulationError as exc:
                        fail(i, exc)
                    continue
                zz = out[j].copy()
                if np.isnan(s[j]):
                    if m == STICK:
                        zz[V] = 0.0
                    new_z[i] = zz
                    mode[i] = m
                    continue
                dn = d + float(s[j])
                te = t0 + dn
                zz[V] = 0.0
                F = float(force @ zz)
                if m == STICK:
                    new = SLIP_FORWARD if F > 0 else SLIP_BACKWARD
                    new_orders = (2,)
                else:
                    new = STICK if abs(F) <= Fc[i] else (SLIP_FORWARD if F > 0
                                                         else SLIP_BACKWARD)
                    new_orders = None if new == STICK else (1,)
                events[i].append((te, m, new))
                segments[i].setdefault(k, []).append((dn, zz, new))
                try:
                    check_chatter(events[i], te + T, te)
                except SimulationError as exc:
                    fail(i, exc)
                    continue
                if level[new][i] < 0:
                    covered[i] = active[i] = False
                    continue
                if dn >= h:
                    new_z[i] = zz
                    mode[i] = new
                    if new_orders is not None:
                        pending[i] = new_orders
                    continue
                work.append((i, new, new_orders, dn, zz))


def _event_step(i, z, mode, orders, t0, h, k, T, force, Fc, maps_of, events, segments,
                modes_arr, level, done=0.0):
    """One step of row ``i`` through the exact per-row event location (as
    :func:`~symdesign.sim.exact.simulate_coulomb`), from ``done`` into it; returns the
    state at its end."""

    def mode_at_rest(zz) -> int:
        F = float(force @ zz)
        if abs(F) <= Fc:
            return STICK
        return SLIP_FORWARD if F > 0 else SLIP_BACKWARD

    if level[mode][i] < 0:
        raise _NotCovered
    mm = maps_of(i, mode)
    segs = None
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
            new_orders = (2,)
        else:
            new = mode_at_rest(zz)
            new_orders = None if new == STICK else (1,)
        events.append((te, mode, new))
        if segs is None:
            segs = segments.setdefault(k, [])
        segs.append((done, zz, new))
        check_chatter(events, te + T, te)
        if level[new][i] < 0:
            raise _NotCovered
        mode, orders, z = new, new_orders, zz
        mm = maps_of(i, mode)
        if done >= h:
            break
    modes_arr[i] = mode
    return z, orders                  # orders: an event exactly at the step's end



# ------------------------------------------------------- event location over rows
#
# The rows of a step whose certificate fails are located together: the same search as
# ModeMaps.first_event (part by part: the Taylor polynomials of the event functions, a
# bound that clears a part, Bernstein coefficients that isolate a crossing, 16 bisections
# and Newton's method), elementwise over rows in a fixed order.  What the vectorized
# search cannot decide (a part that needs halving) goes to the per-row search, from that
# point; the choice depends only on the row.

def _horner_rows(c: np.ndarray, x: np.ndarray) -> np.ndarray:
    """``sum_k c[:, k] x^k`` by Horner's rule from the highest degree (as ``_horner``:
    the same roundings as the scalar code, row by row)."""
    y = np.zeros(len(x))
    for k in range(c.shape[1] - 1, -1, -1):
        y = y * x + c[:, k]
    return y


def _rowsum(x: np.ndarray) -> np.ndarray:
    """``x.sum(axis=1)`` as an explicit sum in a fixed order (row by row the same)."""
    acc = x[:, 0].copy()
    for k in range(1, x.shape[1]):
        acc = acc + x[:, k]
    return acc


def _sign_change_rows(c: np.ndarray, xmax: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """:func:`~symdesign.sim.propagation._first_sign_change` of each row of ``c`` on
    ``(0, xmax]``: ``(x, undecided)``, ``x`` NaN where there is no crossing; an undecided
    row (a part that needs halving, a polished root that fails its check) takes the
    per-row search."""
    g, n = c.shape
    x = np.full(g, np.nan)
    undecided = ~np.isfinite(c).all(axis=1)
    ac = np.abs(c)
    scale = ac.max(axis=1)
    keep = ac > 1e-30 * scale[:, None]
    any_keep = keep.any(axis=1) & (scale > 0.0) & ~undecided
    last = n - 1 - np.argmax(keep[:, ::-1], axis=1)          # the last kept coefficient
    first = c[np.arange(g), np.argmax(keep, axis=1)]
    todo = any_keep & ~(first < 0.0)
    x[any_keep & (first < 0.0)] = 0.0                        # negative at once
    for deg in np.unique(last[todo]):
        rows = np.nonzero(todo & (last == deg))[0]
        if deg == 0:
            continue                                         # a positive constant
        cc = c[rows, : deg + 1]
        xm = xmax[rows]
        pw = xm[:, None] ** np.arange(1, deg + 1)[None, :]
        quick = (cc[:, 0] > 0.0) & (cc[:, 0] - _rowsum(np.abs(cc[:, 1:]) * pw) > 0.0)
        a = cc * np.concatenate([np.ones((len(rows), 1)), pw], axis=1)
        tol = _BERNSTEIN_TOL * _rowsum(np.abs(a))
        B = _bernstein_matrix(int(deg))
        b = a[:, 0, None] * B[None, :, 0]
        for k in range(1, deg + 1):
            b = b + a[:, k, None] * B[None, :, k]
        positive = b.min(axis=1) > tol
        go = ~quick & ~positive
        if not go.any():
            continue
        r2 = np.nonzero(go)[0]
        parts = b[r2].reshape(len(r2), _BERNSTEIN_PARTS, deg + 1)
        t2 = tol[r2, None]
        low = parts.min(axis=2) <= t2                        # parts that may hold a zero
        j = np.argmax(low, axis=1)
        pb = parts[np.arange(len(r2)), j]
        signs = pb > t2
        clean = ((pb[:, 0] > tol[r2]) & (pb[:, -1] < -tol[r2])
                 & ~(np.abs(pb) <= t2).any(axis=1)
                 & ((signs[:, 1:] != signs[:, :-1]).sum(axis=1) == 1))
        undecided[rows[r2[~clean]]] = True
        r3 = r2[clean]
        if not len(r3):
            continue
        c3, x3 = cc[r3], xm[r3]
        width = 1.0 / _BERNSTEIN_PARTS
        lo_t = j[clean] * width
        lo, hi = lo_t * x3, (lo_t + width) * x3
        for _ in range(16):                                  # as _bisect
            mid = 0.5 * (lo + hi)
            up = _horner_rows(c3, mid) > 0.0
            lo = np.where(up, mid, lo)
            hi = np.where(up, hi, mid)
        xr = 0.5 * (lo + hi)
        dc = c3[:, 1:] * np.arange(1, deg + 1)[None, :]
        going = np.ones(len(r3), dtype=bool)
        for _ in range(8):                                   # as _polish
            p = _horner_rows(c3, xr)
            dp = _horner_rows(dc, xr)
            with np.errstate(divide="ignore", invalid="ignore"):
                step = p / dp
            going &= (dp != 0.0) & np.isfinite(step)
            xr = np.where(going, xr - step, xr)
            going &= ~(np.abs(step) <= 1e-16 * np.maximum(np.abs(xr), 1e-300))
            if not going.any():
                break
        inside = (0.0 < xr) & (xr <= x3 * (1 + 1e-12))
        eta = np.maximum(1e-9 * xr, 1e-15)
        ok = (inside & (_horner_rows(c3, np.maximum(xr - eta, 0.0)) > 0.0)
              & (0.0 >= _horner_rows(c3, xr + eta)))
        dest = rows[r3]
        x[dest[ok]] = np.minimum(xr, x3)[ok]
        undecided[dest[~ok]] = True
    return x, undecided


def _taylor_rows_state(taylor: np.ndarray, z: np.ndarray, x: np.ndarray) -> np.ndarray:
    """``sum_k x^k (taylor_k z)`` of each row (explicit sums in a fixed order)."""
    Tz = _mv_rows(taylor, z)                          # (g, K + 1, n)
    w = np.power(x[:, None], np.arange(Tz.shape[1], dtype=float)[None, :])
    acc = w[:, 0, None] * Tz[:, 0]
    for k in range(1, Tz.shape[1]):
        acc = acc + w[:, k, None] * Tz[:, k]
    return acc


def _locate_rows(blk: _Block, m: int, L: int, rows: np.ndarray, Z: np.ndarray,
                 length: np.ndarray, orders: tuple | None, h: float):
    """:meth:`~symdesign.sim.propagation.ModeMaps.first_event` of every row of ``rows``
    (mode ``m``, Taylor level ``L``, states ``Z``, search lengths ``length``, the same
    ``orders``) at once: ``(s, z, undecided)``, ``s`` NaN where no event falls (``z``
    the state at ``length``, else at the event)."""
    g = len(rows)
    parts = 2**L
    dT = h / 2.0**L
    full = np.minimum(np.floor(length / dT), parts)
    full = np.where(full * dT > length, full - 1, full)
    rest = (length - full * dT) / dT
    last = np.where(rest <= 1e-15, 0.0, rest)
    count = full + (last > 0.0)
    TR, part_map, taylor = blk.TR[m][rows], blk.phi_part[m][rows], blk.taylor[m][rows]
    nf = TR.shape[2]
    deflate = orders is not None and any(orders)
    s = np.full(g, np.nan)
    out = np.empty_like(Z)
    undecided = np.zeros(g, dtype=bool)
    open_ = count > 0
    zi = Z.copy()
    kk = np.arange(_DEGREE + 1, dtype=float)
    for i in range(int(count.max()) if g else 0):
        idx = np.nonzero(open_ & (count > i))[0]
        if not len(idx):
            break
        zc = zi[idx]
        xmax = np.where(i < full[idx], 1.0, last[idx])
        coef = _mv_rows(TR[idx], zc)                  # (p, K + 1, nf)
        Cw = coef * (xmax[:, None] ** kk[None, :])[:, :, None]
        lb = Cw[:, 0] + np.minimum(Cw[:, 1], 0.0)
        for k in range(2, Cw.shape[1]):
            lb = lb - np.abs(Cw[:, k])
        search = lb.min(axis=1) <= 0.0
        if deflate and i == 0:
            search[:] = True
        sr = np.nonzero(search)[0]
        if len(sr):
            best = np.full(len(sr), np.nan)
            und = np.zeros(len(sr), dtype=bool)
            for f in range(nf):
                c = coef[sr, :, f]
                mo = orders[f] if (orders is not None and i == 0) else 0
                if mo:
                    c = c[:, mo:]
                xf, uf = _sign_change_rows(c, xmax[sr])
                und |= uf
                better = ~np.isnan(xf) & (np.isnan(best) | (xf < best))
                best = np.where(better, xf, best)
            hit = ~und & ~np.isnan(best)
            gi = idx[sr]
            undecided[gi[und]] = True
            open_[gi[und]] = False
            hi_ = gi[hit]
            if len(hi_):
                s[hi_] = (i + best[hit]) * dT
                out[hi_] = _taylor_rows_state(taylor[hi_], zi[hi_], best[hit])
                open_[hi_] = False
        # The rows still open go on to their next part (or end within this one).
        nxt = idx[open_[idx]]
        if len(nxt):
            whole = i < full[nxt]
            zi[nxt[whole]] = _mv_rows(part_map[nxt[whole]], zi[nxt[whole]])
            part_end = nxt[~whole]
            if len(part_end):
                out[part_end] = _taylor_rows_state(taylor[part_end], zi[part_end],
                                                   rest[part_end])
    done = open_ & np.isnan(s)
    at_h = done & (length == h)
    out[at_h] = _mv_rows(blk.phi[m][rows[at_h]], Z[at_h])
    plain = done & ~at_h & (last == 0.0)
    out[plain] = zi[plain]
    zero = count == 0
    out[zero] = Z[zero]
    return s, out, undecided


# ------------------------------------------------------------------- dense output

def _out_rows(force: np.ndarray, d_row: np.ndarray) -> np.ndarray:
    out = np.zeros((5, N_STATE))
    out[0, Q], out[1, V], out[2, C] = 1.0, 1.0, 1.0
    out[3] = force
    out[4] = d_row
    return out


def _grids(blk: _Block, *, mode_set, force, d_row, hd: float, per_step: int) -> dict:
    """Per mode, ``OUT e^{M i hd}`` for ``i = 0 .. per_step`` and every row, for the
    outputs that move within a step (``grids["DYN"]``): ``(b, per_step + 1, len(DYN), n)``.

    The held command ``c`` is a state that stays constant over a step (its row of ``M``
    is zero), and without a disturbance ``d`` is zero: those are filled in, not computed.
    """
    OUT = _out_rows(force, d_row)
    dyn = np.array([0, 1, 3] + ([4] if d_row.any() else []))
    grids = {"OUT": OUT, "DYN": dyn}
    OUT = OUT[dyn]
    for m in _MODES:
        if m not in mode_set:
            continue
        Mm = blk.M[m]
        b = Mm.shape[0]
        if m == STICK:                                 # one matrix for every row
            Mm = Mm[:1]
        E = _expm(Mm * hd, blk.balance[m])
        D = np.empty((E.shape[0], per_step + 1, len(dyn), N_STATE))
        D[:, 0] = OUT
        for j in range(1, per_step + 1):
            D[:, j] = _mm(D[:, j - 1], E)
        grids[m] = np.broadcast_to(D, (b,) + D.shape[1:])
    return grids


def _dense_values(grids: dict, starts: np.ndarray, modes: np.ndarray, per_step: int) -> np.ndarray:
    """The dense outputs at the grid points of every step from the state at its start:
    ``(b, n_steps, per_step, 5)``.

    Per mode a row's whole grid times all its step starts is one BLAS product of that
    row's own arrays (the same shapes for every row), then the steps in that mode are
    kept: a row's bits depend neither on the rows beside it nor on their modes."""
    b, n_steps, _ = starts.shape
    dyn = grids["DYN"]
    d = len(dyn)
    moving = np.zeros((b, n_steps, per_step, d))
    Zt = None
    for m in _MODES:
        if m not in grids:
            continue
        sel = modes == m
        if not sel.any():
            continue
        if Zt is None:
            Zt = np.ascontiguousarray(starts.transpose(0, 2, 1))         # (b, n, n_steps)
        G = np.ascontiguousarray(grids[m][:, 1:]).reshape(b, per_step * d, N_STATE)
        full = np.matmul(G, Zt).reshape(b, per_step, d, n_steps)
        moving[sel] = full.transpose(0, 3, 1, 2)[sel]
    vals = np.zeros((b, n_steps, per_step, 5))
    vals[..., dyn] = moving
    vals[..., 2] = starts[:, :, None, C]               # the held command
    return vals


def _trajectory(cfg, loop, T, scenario, i, blk, grids, vals, starts, modes, samples,
                sample_modes, segments, events, t_r, u_row, y_index, force, per_step, h,
                maps_of, Fc, Fv) -> Trajectory:
    """Row ``i``'s :class:`Trajectory`, laid out as :func:`~symdesign.sim.dense.dense_trajectory`'s."""
    OUT = grids["OUT"]
    hd = h / per_step
    n_samples = len(modes)
    pmode = np.repeat(modes[:, None], per_step, axis=1)
    if segments:
        vals = vals.copy()
    ev_t, ev_vals, ev_modes, ev_idx = _segment_values(i, blk, grids, vals, pmode, segments, T,
                                                      hd, per_step, maps_of)
    S = _mv(OUT[None], samples)                           # (n + 1, 5)
    NP = per_step
    dense = np.concatenate([S[:-1, None, :], vals[:, :-1, :]], axis=1).reshape(-1, 5)
    dmode = np.concatenate([sample_modes[:-1, None], pmode[:, :-1]], axis=1).reshape(-1)
    tt = (np.arange(n_samples)[:, None] * T + np.arange(NP)[None, :] * hd).reshape(-1)
    dense = np.concatenate([dense, S[-1:]])
    dmode = np.concatenate([dmode, sample_modes[-1:]])
    tt = np.concatenate([tt, [n_samples * T]])
    if ev_t:
        order = sorted(range(len(ev_t)), key=lambda j: (ev_idx[j], ev_t[j]))
        pos = np.array([ev_idx[j][0] * NP + ev_idx[j][1] for j in order])
        tt = np.insert(tt, pos, np.array(ev_t)[order])
        dense = np.insert(dense, pos, np.array(ev_vals)[order], axis=0)
        dmode = np.insert(dmode, pos, np.array(ev_modes, dtype=int)[order])
    qq, vv, cc, FF, dd = (np.ascontiguousarray(dense[:, j]) for j in range(5))
    fr = np.where(dmode == STICK, FF, dmode * Fc + Fv * vv)
    rr = reference_values(cfg, tt)
    tk = np.arange(n_samples + 1) * T
    info = {"inner": scenario.inner, "disturbance": scenario.disturbance, "dense_step": hd,
            "duration": n_samples * T, "batched": True}
    return Trajectory(
        loop=loop, T=T, t=tt, r=rr, y=qq if loop == "position" else vv, c=cc, u=FF - dd,
        q=qq, v=vv, d=dd, friction=fr, mode=dmode.astype(int),
        tk=tk, rk=np.array(t_r, dtype=float), yk=samples[:, y_index].copy(),
        ck=samples[:, C].copy(), uk=_dot(u_row, samples), qk=samples[:, Q].copy(),
        vk=samples[:, V].copy(), events=list(events), info=info)

def _segment_values(i, blk, grids, vals, pmode, segments, T, hd, per_step, maps_of):
    """Row ``i``'s dense values and modes after its events within a step (``vals``,
    ``pmode``: ``(n_steps, per_step, ...)``, changed in place), and the event points:
    times, values, modes and ``(step, index)`` places."""
    OUT = grids["OUT"]
    offsets = np.arange(1, per_step + 1) * hd
    ev_t, ev_vals, ev_modes, ev_idx = [], [], [], []
    for s_idx, segs in segments.items():
        t0 = s_idx * T
        bounds = [seg[0] for seg in segs] + [np.inf]
        for n, (a, za, ma) in enumerate(segs):
            ev_t.append(t0 + a)
            ev_vals.append(OUT @ za)
            ev_modes.append(ma)
            count = int(np.searchsorted(offsets, a, side="left"))
            ev_idx.append((s_idx, 1 + count))
            first = np.searchsorted(offsets, a, side="right")
            last = np.searchsorted(offsets, bounds[n + 1], side="left")
            if first >= last:
                continue
            zz = maps_of(i, ma).propagate(za, float(offsets[first] - a))
            if ma in grids:
                D = grids[ma][i][: last - first]
            else:                                     # a mode no step starts in
                D = _single_grid(blk.M[ma][i], blk.balance[ma], OUT[grids["DYN"]], hd,
                                 per_step)[: last - first]
            vals[s_idx, first:last][:, grids["DYN"]] = D @ zz
            vals[s_idx, first:last, 2] = zz[C]
            pmode[s_idx, first:last] = ma
    return ev_t, ev_vals, ev_modes, ev_idx


def _block_metrics(cfg, loop, T, *, i_ok, errors, b, blk, grids, starts, modes, samples,
                   sample_modes, segments, events, y_index, per_step, h, maps_of,
                   options) -> list:
    """The metrics of the block's rows (:func:`~symdesign.sim.row_metrics.metrics_rows`),
    from the dense series of the whole block laid out as :func:`_trajectory` lays out one
    row's: rows with the same number of events stacked together."""
    result: list = [None] * b
    for i, exc in errors.items():
        result[i] = exc
    if not i_ok:
        return result
    OUT = grids["OUT"]
    hd = h / per_step
    NP = per_step
    n_samples = modes.shape[1]
    tt = (np.arange(n_samples)[:, None] * T + np.arange(NP)[None, :] * hd).reshape(-1)
    tt = np.concatenate([tt, [n_samples * T]])
    tk = np.arange(n_samples + 1) * T
    L0 = tt.size
    count = {i: sum(len(segs) for segs in segments[i].values()) for i in i_ok}
    # Rows with as many event points stacked, a few at a time (the arrays stay in cache).
    for ne in sorted(set(count.values())):
        same = [i for i in i_ok if count[i] == ne]
        for lo in range(0, len(same), _METRIC_ROWS):
            rows = same[lo: lo + _METRIC_ROWS]
            R = np.array(rows)
            g = len(rows)
            # The dense values of these rows only (elementwise over rows: the same bits).
            sub = {m: grids[m][R] for m in _MODES if m in grids}
            sub["OUT"], sub["DYN"] = grids["OUT"], grids["DYN"]
            vals = _dense_values(sub, starts[R], modes[R], per_step)
            pmode = np.repeat(modes[R][:, :, None], per_step, axis=2)
            ev = {i: _segment_values(i, blk, grids, vals[k], pmode[k], segments[i], T, hd,
                                     per_step, maps_of)
                  for k, i in enumerate(rows) if segments[i]}
            S = _mv(OUT[None, None], samples[R])                       # (g, n + 1, 5)
            # Only the series the metrics read, laid out as a trajectory's: the output,
            # the command and the motor force u = F - d (elementwise, so the same bits
            # as the trajectory's u computed after the layout).
            yc = 0 if loop == "position" else 1

            def laid(at_samples, within):
                x = np.concatenate([at_samples[:, :-1, None], within[:, :, :-1]],
                                   axis=2).reshape(len(at_samples), -1)
                return np.concatenate([x, at_samples[:, -1:]], axis=1)

            series = (laid(S[..., yc], vals[..., yc]), laid(S[..., 2], vals[..., 2]),
                      laid(S[..., 3] - S[..., 4], vals[..., 3] - vals[..., 4]))
            dmode = laid(sample_modes[R], pmode)
            if ne == 0:
                tg, mg = np.broadcast_to(tt, (g, L0)), dmode
                yg, cg, ug = series
            else:
                # np.insert's layout: the sorted event points before the dense points
                # they precede, each row on its own.
                L = L0 + ne
                tg, yg, cg, ug = (np.empty((g, L)) for _ in range(4))
                mg = np.empty((g, L), dtype=dmode.dtype)
                ins = np.zeros((g, L), dtype=bool)
                for k, i in enumerate(rows):
                    ev_t, ev_vals, ev_modes, ev_idx = ev[i]
                    order = sorted(range(ne), key=lambda j: (ev_idx[j], ev_t[j]))
                    pos = (np.array([ev_idx[j][0] * NP + ev_idx[j][1] for j in order])
                           + np.arange(ne))
                    ins[k, pos] = True
                    tg[k, pos] = np.array(ev_t)[order]
                    evv = np.array(ev_vals)[order]
                    yg[k, pos], cg[k, pos], ug[k, pos] = evv[:, yc], evv[:, 2], evv[:, 3] - evv[:, 4]
                    mg[k, pos] = np.array(ev_modes, dtype=int)[order]
                keep = ~ins
                tg[keep] = np.broadcast_to(tt, (g, L0)).reshape(-1)
                for out, x in zip((yg, cg, ug), series):
                    out[keep] = x.reshape(-1)
                mg[keep] = dmode.reshape(-1)
            ms = metrics_rows(tg, reference_values(cfg, tg), yg, cg, ug, mg.astype(int), tk,
                              samples[R][:, :, y_index], [events[i] for i in rows], loop=loop,
                              **options)
            for i, m in zip(rows, ms):
                result[i] = m
    return result



def _single_grid(M: np.ndarray, scale: np.ndarray, OUT: np.ndarray, hd: float,
                 per_step: int) -> np.ndarray:
    E = _expm((M * hd)[None], scale)[0]
    D = np.empty((per_step + 1, OUT.shape[0], N_STATE))
    D[0] = OUT
    for j in range(1, per_step + 1):
        D[j] = _mm(D[j - 1], E)
    return D

