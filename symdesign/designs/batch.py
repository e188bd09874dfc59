"""Batch design: the cached closed forms evaluated over arrays of parameter sets.

:func:`batch_design` evaluates the design of one configuration for ``N`` parameter
sets at once.  The printed closed forms (:meth:`Derivation.evaluate
<symdesign.symbolic.cache.Derivation.evaluate>`) broadcast over numpy arrays, and so do
the deadbeat polynomials' closed forms in ``Np_k, Dp_k, Dr_k``; what a single
:func:`~symdesign.designs.evaluate.design` does per design besides is done here on stacked
arrays: the coprimality checks (in closed form, :mod:`symdesign.designs.coprime`: the
roots by the quadratic and cubic formulas, the Sylvester matrices' conditioning bounded
through the resultants' closed forms; the exact per-design check only where those do
not certify a row) and the achieved step-response metrics.  The result holds every quantity of ``symdesign
design --json`` as arrays with one row per parameter set, and equals ``N`` single
designs (``tests/designs/test_batch.py`` checks 1e-12 relative).

Gains: automatic tuning of ``Pv``/``Pp`` is a search per design, so a batch design
needs them given, in the configuration or as arrays; without them it raises
:class:`~symdesign.errors.ParameterError`.  Tune once on the nominal parameters with
:func:`~symdesign.designs.evaluate.design` and pass its gains (``cfg.with_gains(Pv=d.Pv,
Pp=d.Pp)``) to keep them fixed over the batch.

Examples
--------
>>> import numpy as np
>>> from symdesign.config import config_from_dict
>>> cfg = config_from_dict({"plant": {"J": 0.0023, "Fc": 0.28, "Fv": 0.0176},
...                         "design": {"loop": "velocity", "Pv": 50.975, "settling_rule": "thesis"}})
>>> b = batch_design(cfg, {"J": [0.0023, 0.0025, 0.003]})
>>> b.n, b.N1.shape, b.Dc.shape
(3, (3, 1), (3, 2))
>>> [round(float(x), 6) for x in b.N1[:, 0]]
[2.136004, 2.293859, 2.689722]
>>> round(b.to_dict(0)["Dc"][1], 6)
0.191597
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from symdesign.config import Config
from symdesign.designs import coprime, settling, tuning
from symdesign.designs.coprime import companion_roots as _companion_roots
from symdesign.errors import ConfigError, ParameterError
from symdesign.symbolic.cache import ARGUMENTS, Derivation, derive

__all__ = ["BatchDesign", "batch_design", "BATCH_PARAMETERS"]

#: Names a batch varies: the primary symbols (``T`` the sample time, ``Ts`` the
#: settling time, ``PO`` the overshoot as a fraction, ``A``/``omega`` the reference).
BATCH_PARAMETERS = tuple(a for a in ARGUMENTS if a != "wn_spec")   # wn_spec follows PO, Ts
#: Rows of the achieved-metrics computation held in memory at once.
_ACHIEVED_BLOCK = 256
#: Rows the closed forms are evaluated on at once: the temporaries of a block stay in the
#: cache (every operation is element by element, so the numbers do not depend on it).
#: 15872 rows (124 KiB a column) rather than 16384 (128 KiB): glibc serves requests of
#: 128 KiB and more by a fresh ``mmap`` until its threshold has moved up, and each page
#: of a fresh mapping is a page fault.
_BLOCK = 15872
#: Bytes of the one array :func:`_keep_heap` allocates and frees (just under glibc's
#: largest dynamic mmap threshold, 32 MiB on 64-bit systems).
_HEAP_PROBE = 32_000_000
_heap_kept = False


def _keep_heap() -> None:
    """Once per process: let freed block temporaries stay in the C heap.

    glibc returns the top of its heap to the system when more than its trim threshold
    (128 KiB at start) is free there, so every block's temporaries, freed at the block's
    end, came back as fresh pages: a page fault per 4 KiB (about 5 us each on the
    virtual machine these were measured on, 20-30 % of a velocity batch). Freeing a
    mapped allocation larger than the current threshold raises it, and the trim
    threshold to twice it (glibc's documented dynamic threshold, what any program that
    frees a large numpy array triggers). One ``numpy.empty`` of 32 MB, never written,
    does that once; elsewhere it is an allocation and a free, and changes nothing."""
    global _heap_kept
    if not _heap_kept:
        _heap_kept = True
        del_me = np.empty(_HEAP_PROBE, dtype=np.uint8)
        del del_me


def _column(value: Any, n: int) -> np.ndarray:
    """A coefficient (number or array) as a float array of shape ``(n,)``."""
    return np.broadcast_to(np.asarray(value, dtype=float), (n,)).copy()


def _stack(values: list, n: int) -> np.ndarray:
    """A coefficient list (numbers or arrays) as an ``(n, len)`` float array.

    Stored column by column (the transpose of a C-ordered ``(len, n)`` array), so that a
    coefficient over all rows, what the closed forms take, is contiguous; one copy."""
    out = np.empty((len(values), n))
    for j, v in enumerate(values):
        out[j] = v
    return out.T


class _Blocks:
    """The evaluator's outputs on consecutive blocks of rows, assembled leaf by leaf into
    the batch's arrays (one copy: no joined intermediate)."""

    def __init__(self, parts: list[tuple[slice, Any]], n: int):
        self.parts, self.n = parts, n

    def first(self, get) -> Any:
        """``get`` of the first block's output (what does not vary over the rows)."""
        return get(self.parts[0][1])

    def column(self, get) -> np.ndarray:
        """The ``(n,)`` array of the leaf ``get`` picks (a number or a block's array)."""
        out = np.empty(self.n)
        for rows, o in self.parts:
            out[rows] = get(o)
        return out

    def stack(self, get) -> np.ndarray:
        """The ``(n, len)`` array of the coefficient list ``get`` picks, stored column by column."""
        return self.stacks([get])[0]

    def stacks(self, gets: list) -> list[np.ndarray]:
        """:meth:`stack` of each of ``gets``, views into one new array.

        One allocation for all of them: writing fresh memory costs a page fault per
        page touched first, and one array of many megabytes can take huge pages."""
        widths = [len(self.first(get)) for get in gets]
        buf = np.empty((sum(widths), self.n))
        for rows, o in self.parts:
            j = 0
            for get in gets:
                for v in get(o):
                    buf[j, rows] = v
                    j += 1
        outs, j = [], 0
        for w in widths:
            outs.append(buf[j:j + w].T)
            j += w
        return outs


def _by_blocks(fn, n: int, columns: list) -> _Blocks:
    """``fn(*columns)`` over blocks of :data:`_BLOCK` rows (``columns``: lists of ``(n,)``
    arrays or numbers)."""
    if n <= _BLOCK:
        return _Blocks([(slice(0, n), fn(*columns))], n)
    cut = lambda c, i: [x[i:i + _BLOCK] if isinstance(x, np.ndarray) and x.ndim else x  # noqa: E731
                        for x in c]
    return _Blocks([(slice(i, min(i + _BLOCK, n)), fn(*(cut(c, i) for c in columns)))
                    for i in range(0, n, _BLOCK)], n)


def _first_bad(arrays: list[np.ndarray]) -> int | None:
    """The first row with a non-finite entry in one of ``arrays`` (``(n, len)``), or None."""
    if all(np.isfinite(a).all() for a in arrays):
        return None
    finite = np.all(np.isfinite(np.concatenate(arrays, axis=1)), axis=1)
    return int(np.flatnonzero(~finite)[0])


def _check_values(name: str, x: np.ndarray, cfg: Config) -> None:
    """The physical ranges :mod:`symdesign.config` enforces, row by row."""
    rules = {
        "J": (lambda v: v > 0, "> 0 (the inertia)"),
        "Fc": (lambda v: v >= 0, ">= 0 (friction)"), "Fv": (lambda v: v >= 0, ">= 0 (friction)"),
        "T": (lambda v: v > 0, "> 0 (the sample time)"), "Ts": (lambda v: v > 0, "> 0 (the settling time)"),
        "PO": (lambda v: (v > 0) & (v < 1), "in (0, 1) (the overshoot as a fraction)"),
        "Pv": (lambda v: v > 0, "> 0"), "Pp": (lambda v: v > 0, "> 0"),
        "omega": (lambda v: v > 0, "> 0 (rad/s)"), "A": (lambda v: v != 0, "non-zero"),
        "lam": ((lambda v: v > 0) if cfg.design.design_model == "tanh" else (lambda v: v == v),
                "> 0 with friction = 'tanh'"),
        # The LuGre design model's bristles (0, and unused, with the other design models).
        "sigma0": ((lambda v: v > 0) if cfg.design.design_model == "lugre" else (lambda v: v == 0),
                   "> 0 with friction = 'lugre' (0 otherwise)"),
        "sigma1": ((lambda v: v >= 0) if cfg.design.design_model == "lugre" else (lambda v: v == 0),
                   ">= 0 with friction = 'lugre' (0 otherwise)"),
    }
    ok, what = rules[name]
    bad = ~(np.isfinite(x) & ok(x))
    if bad.any():
        i = int(np.flatnonzero(bad)[0])
        raise ParameterError(f"batch parameter {name}[{i}] = {float(x[i])!r} is not valid; {name} must be "
                             f"finite and {what}")


def _parameters(cfg: Config, params: Mapping[str, Any]
                ) -> tuple[dict[str, np.ndarray], dict[str, Any], int]:
    """The numbers of ``cfg`` with ``params`` broadcast over them, as ``(n,)`` arrays, and
    the same numbers for evaluation (arrays where varied, floats elsewhere)."""
    for name in params:
        if name not in BATCH_PARAMETERS:
            raise ConfigError(f"unknown batch parameter {name!r}; valid names are the primary symbols "
                              + ", ".join(BATCH_PARAMETERS))
    arrays = {k: np.asarray(v, dtype=float) for k, v in params.items()}
    for name, a in arrays.items():
        if a.ndim > 1:
            raise ConfigError(f"batch parameter {name!r} has shape {a.shape}; give a number or a 1-D array")
    try:
        shape = np.broadcast_shapes(*(a.shape for a in arrays.values())) if arrays else ()
    except ValueError:
        raise ConfigError("batch parameters have different lengths: "
                          + ", ".join(f"{k}: {a.size}" for k, a in arrays.items())) from None
    n = shape[0] if shape else 1
    if n == 0:
        raise ConfigError("batch parameters are empty arrays; give at least one parameter set")
    numbers = dict(cfg.numbers())
    numbers.update(arrays)
    loop = cfg.design.loop
    missing = [k for k in (("Pv", "Pp") if loop == "position" else ("Pv",)) if k not in numbers]
    if missing:
        raise ParameterError(
            f"batch design needs explicit gains, {' and '.join(missing)} missing: give design."
            f"{missing[0]} in the configuration or as an array (automatic tuning is a search per "
            "design; tune once on the nominal with symdesign.design(cfg) and pass cfg.with_gains(...))")
    if loop != "position":
        numbers.pop("Pp", None)
    # What is not varied is checked once, and held as a read-only view of one number.
    out = {k: (_column(v, n) if k in arrays and arrays[k].ndim else
               np.broadcast_to(np.asarray(v, dtype=float), (n,))) for k, v in numbers.items()}
    for name, x in out.items():
        _check_values(name, x if name in arrays and arrays[name].ndim else x[:1], cfg)
    if cfg.design.settling_rule == "exact":
        # The exact rule's wn from each row's PO and Ts (one root search per distinct
        # overshoot: a batch with PO fixed costs one).
        out["wn_spec"] = _column(settling.natural_frequency(
            cfg.design.loop, cfg.design.method, out["PO"], out["Ts"]), n)
        if any(k in arrays and arrays[k].ndim for k in ("PO", "Ts")):
            arrays = dict(arrays, wn_spec=out["wn_spec"])
    # What is not varied stays a Python float, so its arithmetic is the single design's
    # (numpy's array power differs from the scalar one in the last bit).
    evaluated = {k: (out[k] if k in arrays and arrays[k].ndim else float(out[k][0])) for k in out}
    return out, evaluated, n


def _check_coprime_rows(a: np.ndarray, b: np.ndarray, equation: str, degrees: tuple[int, int] | None,
                        describe, det: np.ndarray | None = None) -> np.ndarray:
    """The conditioning figures of every row; raises like a single design
    (:func:`symdesign.designs.coprime.check_rows`, ``det`` the resultants' closed forms).

    Block by block, in order, so the first row refused is the one named."""
    n = a.shape[0]
    if det is not None:
        det = np.broadcast_to(np.asarray(det, dtype=float), (n,))
    if n <= _BLOCK:
        return coprime.check_rows(a, b, det, equation, degrees, describe)
    out = np.empty(n)
    for i in range(0, n, _BLOCK):
        rows = slice(i, i + _BLOCK)
        named = None if describe is None else (lambda j, i=i: describe(i + j))
        out[rows] = coprime.check_rows(a[rows], b[rows], None if det is None else det[rows], equation,
                                       degrees, named)
    return out


@dataclass(frozen=True)
class BatchDesign:
    """The designs of ``n`` parameter sets of one configuration, as arrays.

    Every field of :class:`~symdesign.designs.evaluate.Design` with one leading axis of length
    ``n``: scalars are ``(n,)``, polynomials ``(n, len)``, matrices ``(n, rows, cols)``.
    Polynomials in ``q`` are ascending, in ``s`` descending.  ``None`` where the single
    design has ``None`` (``zeta`` of the velocity loop, ``Pp``, the deadbeat
    polynomials of pole placement).  :meth:`to_dict` gives one design's ``design
    --json`` dict; :meth:`achieved` the measured step-response metrics.
    """

    config: Config
    n: int
    numbers: dict[str, np.ndarray]
    zeta: np.ndarray | None
    wn: np.ndarray
    K: np.ndarray
    Pv: np.ndarray
    Pp: np.ndarray | None
    target: np.ndarray
    Tf_num: np.ndarray
    Tf_den: np.ndarray
    Np: np.ndarray
    Dp: np.ndarray
    Nr: np.ndarray
    Dr: np.ndarray
    N1: np.ndarray | None
    Q1: np.ndarray | None
    N2: np.ndarray | None
    Dc: np.ndarray | None
    controllable: np.ndarray
    observable: np.ndarray
    A: np.ndarray
    B: np.ndarray
    C: np.ndarray
    D: np.ndarray
    sylvester_condition: dict[str, np.ndarray] = field(default_factory=dict)
    _derivation: Derivation | None = field(default=None, repr=False, compare=False)
    _achieved: dict[str, np.ndarray] = field(default_factory=dict, repr=False, compare=False)
    _evaluated: dict[str, Any] = field(default_factory=dict, repr=False, compare=False)

    def achieved(self) -> dict[str, np.ndarray]:
        """``settling_time``, ``overshoot``, ``placement_settling_time``,
        ``placement_overshoot`` as ``(n,)`` arrays (what ``Design.achieved`` holds).

        Computed on first call, in blocks of rows: the step responses of ``Tf`` sampled
        exactly (the ZOH closed forms at a fine step) and run as one vectorized
        recursion over the block.
        """
        if not self._achieved:
            parts = [_achieved_block(self, slice(i, min(i + _ACHIEVED_BLOCK, self.n)))
                     for i in range(0, self.n, _ACHIEVED_BLOCK)]
            for key in parts[0]:
                self._achieved[key] = np.concatenate([p[key] for p in parts])
        return self._achieved

    def to_dict(self, i: int) -> dict[str, Any]:
        """Design ``i`` as plain data: the keys of ``symdesign design --json`` (``tuning``, ``effort``: None)."""
        d, r = self.config.design, self.config.reference
        row = lambda a: None if a is None else [float(x) for x in a[i]]  # noqa: E731
        ach = self.achieved()
        return {
            "loop": d.loop, "friction": d.friction, "method": d.method,
            "settling_rule": d.settling_rule,
            "controller": d.controller, "deadbeat_model": d.deadbeat_model,
            "reference": r.kind, "T": float(self.numbers["T"][i]),
            "zeta": None if self.zeta is None else float(self.zeta[i]), "wn": float(self.wn[i]),
            "K": row(self.K), "Pv": float(self.Pv[i]),
            "Pp": None if self.Pp is None else float(self.Pp[i]),
            "target": {"den": row(self.target)},
            "Tf": {"num": row(self.Tf_num), "den": row(self.Tf_den)},
            "Np": row(self.Np), "Dp": row(self.Dp), "Nr": row(self.Nr), "Dr": row(self.Dr),
            "N1": row(self.N1), "Q1": row(self.Q1), "N2": row(self.N2), "Dc": row(self.Dc),
            "controllable": bool(self.controllable[i]), "observable": bool(self.observable[i]),
            "tuning": None, "effort": None, "achieved": {k: float(v[i]) for k, v in ach.items()},
            "sylvester_condition": {k: float(v[i]) for k, v in self.sylvester_condition.items()},
        }


def batch_design(cfg: Config, params: Mapping[str, Any] | None = None, *,
                 derivation: Derivation | None = None) -> BatchDesign:
    """Evaluate the design of ``cfg`` for every parameter set in ``params`` at once.

    Parameters
    ----------
    cfg
        The configuration: structure, and the values of every parameter not in ``params``.
    params
        Primary symbol name (:data:`BATCH_PARAMETERS`: ``J``, ``Fc``, ``Fv``, ``lam``,
        ``T``, ``Ts``, ``PO`` as a fraction, ``Pv``, ``Pp``, ``A``, ``omega``) -> number
        or 1-D array; arrays of one common length ``n`` (numbers broadcast).
    derivation
        The derivation to evaluate (default: :func:`~symdesign.symbolic.cache.derive` of
        ``cfg``'s structure, cached).

    Raises
    ------
    ConfigError
        An unknown parameter name, arrays of different lengths.
    ParameterError
        A value out of its range (the row is named), ``Pv``/``Pp`` not given, a
        non-finite design.
    NotCoprimeError
        A parameter set whose ``Np`` shares a root with ``Dr`` or ``Dp`` (the row and
        its parameters are named).
    """
    if not isinstance(cfg, Config):
        raise ConfigError(f"batch_design() takes a Config (from symdesign.load_config), not "
                          f"{type(cfg).__name__} {str(cfg)[:60]!r}")
    dsg = cfg.design
    if dsg.peak_command is not None or dsg.peak_force is not None:
        raise ConfigError("batch designs do not search effort-limited deadbeat degrees "
                          f"(design.peak_command = {dsg.peak_command}, design.peak_force = {dsg.peak_force}); "
                          "remove the limits, or design each parameter set with symdesign.design")
    if not cfg.plant.is_rigid:
        # A described plant is designed one parameter set at a time so far (docs/plants.md).
        from symdesign.config.plant_description import loop_design_unavailable
        raise ConfigError(loop_design_unavailable(cfg.plant.structure, "batch_design"))
    der = derivation or derive(cfg.structure())
    numbers, evaluated, n = _parameters(cfg, params or {})
    if n > _BLOCK:
        _keep_heap()
    varied = sorted(params or {})

    def describe(i: int) -> str:
        vals = ", ".join(f"{k}={numbers[k][i]:.6g}" for k in varied)
        return f"parameter set {i}" + (f" ({vals})" if vals else "")

    names = list(evaluated)
    out = _by_blocks(lambda vals: der.evaluate(dict(zip(names, vals)), round_digits=cfg.reference.round_digits),
                     n, [[evaluated[k] for k in names]])
    key = lambda k: lambda o: o[k]  # noqa: E731
    shapes = {m: (len(out.first(key(m))), len(out.first(key(m))[0])) for m in ("A", "B", "C", "D")}
    scalars = ["wn", "ctrb_det", "obsv_det"] + ([] if out.first(key("zeta")) is None else ["zeta"])
    Np, Dp, Nr, Dr, Tf_num, Tf_den, K, target, *rest = out.stacks(
        [key(k) for k in ("Np", "Dp", "Nr", "Dr", "Tf_num", "Tf_den", "K", "target")]
        + [lambda o, m=m: [x for row in o[m] for x in row] for m in shapes]
        + [lambda o, k=k: [o[k]] for k in scalars])
    # A matrix's entries row by row over the rows of one array: (n, rows, cols) without a copy.
    mats = {m: part.reshape(n, *shape) for (m, shape), part in zip(shapes.items(), rest)}
    column = {k: part[:, 0] for k, part in zip(scalars, rest[len(shapes):])}
    i = _first_bad([Np, Dp, Tf_num, Tf_den, K])
    if i is not None:
        raise ParameterError(f"{describe(i)} gives a non-finite design (overflow in e^{{AT}}); check "
                             "that the sample time is not far beyond the loop's time constants")
    polys: dict[str, np.ndarray | None] = dict.fromkeys(("N1", "Q1", "N2", "Dc"))
    cond: dict[str, np.ndarray] = {}
    if dsg.controller == "deadbeat":
        # The resultants' closed forms in Np_k, Dp_k, Dr_k broadcast over the columns.
        cols = [list(Np.T), list(Dp.T), list(Dr.T)]
        res = _by_blocks(der.evaluate_resultants, n, cols)
        cond["tracking"] = _check_coprime_rows(Np, Dr, "Np N1 + Dr Q1 = 1", dsg.tracking_degrees, describe,
                                               res.column(key("tracking")))
        cond["feedback"] = _check_coprime_rows(Np, Dp, "Np N2 + Dp Dc = 1", dsg.feedback_degrees, describe,
                                               res.column(key("feedback")))
        # The closed forms in Np_k, Dp_k, Dr_k broadcast over the columns.
        outer = _by_blocks(der.evaluate_outer, n, cols)
        polys.update(zip(polys, outer.stacks([key(name) for name in polys])))
    ctrb, obsv = column["ctrb_det"], column["obsv_det"]
    return BatchDesign(
        config=cfg, n=n, numbers=numbers, _evaluated=evaluated,
        zeta=column.get("zeta"), wn=column["wn"],
        K=K, Pv=numbers["Pv"], Pp=numbers.get("Pp") if dsg.loop == "position" else None,
        target=target, Tf_num=Tf_num, Tf_den=Tf_den,
        Np=Np, Dp=Dp, Nr=Nr, Dr=Dr, **polys,
        controllable=np.isfinite(ctrb) & (ctrb != 0.0), observable=np.isfinite(obsv) & (obsv != 0.0),
        sylvester_condition=cond, _derivation=der, **mats,
    )


# ------------------------------------------------------------------ achieved, vectorized

def _settling_rows(y: np.ndarray, h: np.ndarray, band: float = tuning.BAND) -> tuple[np.ndarray, np.ndarray]:
    """:func:`symdesign.designs.tuning.settling_and_overshoot` of every row of ``y`` (steps ``h``)."""
    err = np.abs(y - 1.0)
    overshoot = np.maximum(0.0, np.max(y, axis=1) - 1.0) * 100.0
    outside = err > band
    m = y.shape[1]
    any_out = outside.any(axis=1)
    last = m - 1 - np.argmax(outside[:, ::-1], axis=1)
    ts = np.zeros(y.shape[0])
    k = np.minimum(last, m - 2)
    rows = np.arange(y.shape[0])
    e0, e1 = err[rows, k], err[rows, k + 1]
    with np.errstate(all="ignore"):
        frac = np.where(e0 != e1, (e0 - band) / (e0 - e1), 0.0)
    ts = np.where(any_out, (k + frac) * h, 0.0)
    ts = np.where(any_out & (last >= m - 2), np.inf, ts)
    return ts, overshoot


def _lfilter_rows(b: np.ndarray, a: np.ndarray, steps: int) -> np.ndarray:
    """Unit-step responses of ``b(q)/a(q)`` (``a[:, 0] = 1``, equal lengths), one row each.

    The transposed direct form II recursion of :func:`scipy.signal.lfilter`, in its
    order of operations, vectorized over the rows: the step responses of poles near
    ``q = 1`` carry rounding errors of about 1e-8, and this order makes them the same
    errors as a single design's.
    """
    n, L = b.shape
    z = np.zeros((n, L - 1))
    y = np.empty((n, steps))
    for k in range(steps):
        yk = z[:, 0] + b[:, 0]
        for i in range(L - 2):
            z[:, i] = z[:, i + 1] + b[:, i + 1] - yk * a[:, i + 1]
        z[:, L - 2] = b[:, L - 1] - yk * a[:, L - 1]
        y[:, k] = yk
    return y


def _achieved_block(b: BatchDesign, rows: slice) -> dict[str, np.ndarray]:
    der = b._derivation
    numbers = {k: (v[rows] if isinstance(v, np.ndarray) else v) for k, v in b._evaluated.items()}
    den = b.Tf_den[rows]
    m = den.shape[0]
    poles = _companion_roots(den)
    stable = np.all(poles.real < 0, axis=1)
    with np.errstate(all="ignore"):
        horizon = np.where(stable, 10.0 / np.min(-poles.real, axis=1), np.nan)
    h = np.where(np.isfinite(horizon), horizon, 1.0) / tuning._SAMPLES
    zoh = der.evaluate(dict(numbers, T=h))
    y = _lfilter_rows(_stack(zoh["Np"], m), _stack(zoh["Dp"], m), tuning._SAMPLES + 1)
    ts, po = _settling_rows(y, h)
    settled = stable & np.all(np.isfinite(y), axis=1)     # as tuning.tf_step_metrics
    ts = np.where(settled, ts, np.inf)
    po = np.where(settled, po, np.inf)
    if b.config.design.loop == "velocity":
        pts, ppo = np.log(1.0 / tuning.BAND) / b.wn[rows], np.zeros(m)
    else:
        pts, ppo = _second_order_rows(b.target[rows, 1], b.target[rows, 2])
    return {"settling_time": ts, "overshoot": po, "placement_settling_time": pts,
            "placement_overshoot": ppo}


def _second_order_rows(a1: np.ndarray, a0: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """:func:`symdesign.designs.tuning.second_order_step_metrics` of every ``(a1, a0)``."""
    from symdesign.symbolic.numeric import NUMERIC
    m = -a1 / 2.0
    delta = a1 * a1 / 4.0 - a0
    horizon = 10.0 / (-m - np.sqrt(np.maximum(delta, 0.0)))
    t = np.linspace(0.0, horizon, 2 * tuning._SAMPLES + 1, axis=-1)
    w = delta[:, None] * t * t
    y = 1.0 - np.exp(m[:, None] * t) * (NUMERIC["coshsqrt"](w) - m[:, None] * t * NUMERIC["sinhcsqrt"](w))
    return _settling_rows(y, t[:, 1] - t[:, 0])
