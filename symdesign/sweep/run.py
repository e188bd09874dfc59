"""Robustness sweeps: one controller, many perturbed true plants.

The controller is designed (and generated) once, on the nominal configuration.  Each
sample then simulates that same generated controller on the true stick-slip plant
with perturbed ``J``, ``Fc``, ``Fv`` (:data:`VARY_NAMES`), on one scenario, and
records the metrics of :mod:`symdesign.sim.metrics`.  ``lam`` and the specs are design
parameters: perturbing them would mean a different controller, so they cannot be
varied here (:func:`symdesign.designs.batch.batch_design` evaluates designs over them).

Sampling
    Uniform in each range, drawn up front as one ``(samples, len(vary))`` array by
    ``numpy.random.default_rng(seed).random``, columns in the order of the ``--vary``
    options.  Sample ``i``'s parameters therefore depend only on the seed, the number
    of samples and the ranges, never on chunking, workers, Dask or resuming.
Execution
    Samples are cut into chunks (tasks); a chunk runs in this process (one worker), in a
    :class:`concurrent.futures.ProcessPoolExecutor`, or on a ``dask.distributed``
    cluster.  A task carries the generated controller's *source text* and plain data,
    so a worker needs symdesign installed but no derivation cache.
Table
    Columns :func:`columns`: ``sample``, the varied parameters, the
    :data:`~symdesign.sim.metrics.METRIC_KEYS`, ``meets_specs`` (1 or 0) and ``error``
    (empty, or why the simulation stopped).  CSV (``repr`` floats, so the numbers
    round-trip exactly; an empty field is a metric that does not apply) or Parquet
    (with pyarrow).  A sidecar ``OUT.meta.json`` records what made the table.
Resume
    Rows are appended chunk by chunk as whole lines, flushed and fsynced (for Parquet:
    to ``OUT.partial.csv``).  A rerun with the same configuration, scenario, ranges,
    seed and samples reads the rows already there (a half-written last line is
    dropped), computes only the missing samples, and at the end rewrites the table
    sorted by ``sample``, atomically — byte for byte what an uninterrupted run
    writes.  A different sweep's table is refused.

Examples
--------
>>> from symdesign.config import config_from_dict
>>> cfg = config_from_dict({"plant": {"J": 0.0023, "Fc": 0.28, "Fv": 0.0176},
...                         "design": {"loop": "velocity", "Pv": 50.975}})
>>> v = parse_vary("J=±20%", cfg)
>>> v.name, round(v.lo, 6), round(v.hi, 6)
('J', 0.00184, 0.00276)
>>> draw(SweepSpec(cfg, (v,), samples=3, seed=0)).shape
(3, 1)
"""

from __future__ import annotations

import contextlib
import csv
import hashlib
import io
import json
import math
import os
import re
import sys
import threading
import time
import types
from collections.abc import Callable, Iterable, Sequence
from dataclasses import asdict, dataclass, field, replace
from pathlib import Path
from typing import Any

import numpy as np

from symdesign.config import Config, config_from_dict
from symdesign.errors import ConfigError, ParameterError, SymdesignError
from symdesign.fileio import FILE_MODE, atomic_open, check_target, folder_lock, write_text
from symdesign.sim.exact import Scenario, SimulationError, simulate
from symdesign.sim.metrics import METRIC_KEYS, metrics

__all__ = ["VARY_NAMES", "Vary", "parse_vary", "SweepSpec", "SweepError", "SweepResult", "columns",
           "draw", "run_sweep", "read_table", "simulate_chunk", "TABLE_FORMAT", "SCHEDULER_TIMEOUT",
           "check_scheduler_address", "MAX_SAMPLES"]

#: The parameters a sweep perturbs: the true plant's.
VARY_NAMES = ("J", "Fc", "Fv")
#: The most samples one sweep may draw (its parameter array and table stay below ~100 MB).
MAX_SAMPLES = 1_000_000
#: Version of the table and its sidecar metadata.
TABLE_FORMAT = 1
_DESIGN_PARAMETERS = ("lam", "Pv", "Pp", "T", "Ts", "PO", "settling_time", "overshoot", "sample_time")


class SweepError(SymdesignError):
    """A sweep cannot run or resume (an incompatible table, no Dask, a lost cluster)."""


# ------------------------------------------------------------------------------- ranges

@dataclass(frozen=True)
class Vary:
    """One perturbed parameter: ``name`` uniform in ``[lo, hi]`` (``text``: as given)."""

    name: str
    lo: float
    hi: float
    text: str = ""

    def plain(self) -> dict[str, Any]:
        return {"name": self.name, "lo": self.lo, "hi": self.hi}


# Matched with fullmatch ("$" alone would also match before a trailing newline).
_PERCENT = re.compile(r"(?:±|\+-|\+/-)\s*([0-9.eE+-]+)\s*%")


def parse_vary(text: str, cfg: Config) -> Vary:
    """Parse ``NAME=±P%`` (also ``NAME=+-P%``) or ``NAME=LO:HI`` against ``cfg``'s nominal values.

    ``±P%`` is the range ``nominal (1 ± P/100)``.  The range must keep the parameter
    physical: ``J > 0``, ``Fc >= 0``, ``Fv >= 0``.

    Raises
    ------
    ConfigError
        Not of that form, or not one of :data:`VARY_NAMES`.
    ParameterError
        A negative or non-finite width, ``LO > HI``, or a non-physical range.
    """
    if "=" not in text:
        raise ConfigError(f"--vary {text!r} is not of the form NAME=±P% or NAME=LO:HI "
                          "(for example J=±20% or Fc=0.1:0.4)")
    name, rng = (s.strip() for s in text.split("=", 1))
    if name not in VARY_NAMES:
        if name in _DESIGN_PARAMETERS:
            raise ConfigError(f"--vary {text!r}: {name} is a design parameter, and the controller is "
                              "designed once on the nominal configuration; vary the true plant's "
                              + ", ".join(VARY_NAMES))
        raise ConfigError(f"--vary {text!r}: unknown parameter {name!r}; valid names are "
                          + ", ".join(VARY_NAMES))
    nominal = float(getattr(cfg.plant, name))
    m = _PERCENT.fullmatch(rng)
    try:
        if m:
            pct = float(m.group(1))
            if not (math.isfinite(pct) and pct >= 0):
                raise ParameterError(f"--vary {text!r}: the width {m.group(1)}% must be a finite number >= 0")
            lo, hi = nominal * (1 - pct / 100), nominal * (1 + pct / 100)
        elif ":" in rng:
            a, b = rng.split(":", 1)
            lo, hi = float(a), float(b)
        else:
            raise ValueError
    except ValueError:
        raise ConfigError(f"--vary {text!r} is not of the form NAME=±P% or NAME=LO:HI "
                          "(for example J=±20% or Fc=0.1:0.4)") from None
    if not (math.isfinite(lo) and math.isfinite(hi)):
        raise ParameterError(f"--vary {text!r}: the range [{lo!r}, {hi!r}] must be finite")
    if lo > hi:
        raise ParameterError(f"--vary {text!r}: LO = {lo!r} exceeds HI = {hi!r}; give LO <= HI")
    if name == "J" and lo <= 0:
        raise ParameterError(f"--vary {text!r} makes J non-physical (down to {lo:.6g}); the inertia "
                             "must stay > 0, so keep the width below 100 %")
    if name != "J" and lo < 0:
        raise ParameterError(f"--vary {text!r} makes {name} negative (down to {lo:.6g}); friction "
                             "must stay >= 0, so keep the width at most 100 %")
    return Vary(name=name, lo=lo, hi=hi, text=text)


# --------------------------------------------------------------------------------- spec

@dataclass(frozen=True)
class SweepSpec:
    """What a sweep computes: nominal configuration, ranges, samples, seed, scenario, specs.

    ``settling_spec`` (seconds) and ``overshoot_spec`` (percent) default to the
    configuration's ``design.settling_time`` and ``design.overshoot``.  A sample meets
    the specs when its simulation finished, its settling time is at most
    ``settling_spec`` and its overshoot is at most ``overshoot_spec`` (the overshoot
    condition is skipped where the metric does not apply: ramp and sine references).
    """

    config: Config
    vary: tuple[Vary, ...]
    samples: int
    seed: int = 0
    scenario: Scenario = field(default_factory=Scenario)
    settling_spec: float | None = None
    overshoot_spec: float | None = None

    def __post_init__(self):
        if isinstance(self.samples, bool) or not isinstance(self.samples, int) or self.samples < 1:
            raise ParameterError(f"--samples {self.samples!r} must be a whole number >= 1")
        if self.samples > MAX_SAMPLES:
            raise ParameterError(f"--samples {self.samples!r} is more than the {MAX_SAMPLES} samples a "
                                 "sweep may have; split it into several sweeps with different --seed")
        if isinstance(self.seed, bool) or not isinstance(self.seed, int) or not 0 <= self.seed < 2**63:
            raise ParameterError(f"--seed {self.seed!r} must be a whole number from 0 to 2**63 - 1")
        if not self.vary:
            raise ConfigError("a sweep needs at least one --vary NAME=±P% (NAME one of "
                              + ", ".join(VARY_NAMES) + ")")
        names = [v.name for v in self.vary]
        for n in names:
            if names.count(n) > 1:
                raise ConfigError(f"--vary names {n} more than once; give each parameter one range")
        for key, val in (("--settling-spec", self.settling_spec), ("--overshoot-spec", self.overshoot_spec)):
            if val is not None and not (math.isfinite(val) and val > 0):
                raise ParameterError(f"{key} {val!r} must be a positive number")

    @property
    def specs(self) -> dict[str, float]:
        d = self.config.design
        return {"settling_time": d.settling_time if self.settling_spec is None else self.settling_spec,
                "overshoot": d.overshoot if self.overshoot_spec is None else self.overshoot_spec}

    def metadata(self) -> dict[str, Any]:
        """Plain data of everything the table's rows depend on (the sidecar's content)."""
        cfg = self.config.to_dict()
        return {
            "format": TABLE_FORMAT, "columns": list(columns(self)),
            "config": cfg, "config_hash": hashlib.sha256(json.dumps(cfg, sort_keys=True).encode())
            .hexdigest()[:16],
            "vary": [v.plain() for v in self.vary], "samples": self.samples, "seed": self.seed,
            "scenario": asdict(self.scenario), "specs": self.specs,
        }


def columns(spec: SweepSpec) -> tuple[str, ...]:
    """The table's header: ``sample``, the varied names, the metric keys, ``meets_specs``, ``error``."""
    return ("sample", *(v.name for v in spec.vary), *METRIC_KEYS, "meets_specs", "error")


def draw(spec: SweepSpec) -> np.ndarray:
    """The ``(samples, len(vary))`` parameter values, uniform in each range."""
    u = np.random.default_rng(spec.seed).random((spec.samples, len(spec.vary)))
    lo = np.array([v.lo for v in spec.vary])
    hi = np.array([v.hi for v in spec.vary])
    return lo + (hi - lo) * u


# ----------------------------------------------------------------------- worker side

_CLASSES: dict[str, type] = {}
_CLASSES_LOCK = threading.Lock()


def _controller_class(source: str) -> type:
    """The ``Controller`` class of a generated module's source, executed once per process."""
    key = hashlib.sha256(source.encode()).hexdigest()[:16]
    with _CLASSES_LOCK:
        if key not in _CLASSES:
            name = f"symdesign_sweep_controller_{key}"
            module = types.ModuleType(name)
            sys.modules[name] = module
            exec(compile(source, f"<generated controller {key}>", "exec"), module.__dict__)
            _CLASSES[key] = module.Controller
        return _CLASSES[key]


def _meets(m: dict[str, Any], specs: dict[str, float]) -> bool:
    ts, po = m["settling_time"], m["overshoot"]
    if ts is None or not ts <= specs["settling_time"]:
        return False
    return po is None or po <= specs["overshoot"]


def simulate_chunk(task: dict[str, Any]) -> list[tuple]:
    """Simulate the samples of one task; the rows of the table, in the task's order.

    ``task`` is plain data: ``source`` (the generated controller), ``config`` (nominal,
    as :meth:`Config.to_dict`), ``scenario``, ``names``, ``indices``, ``values``
    (one list of parameter values per index) and ``specs``.
    """
    cfg = config_from_dict(task["config"])
    scenario = Scenario(**task["scenario"])
    ctl = _controller_class(task["source"])()
    rows = []
    for i, vals in zip(task["indices"], task["values"]):
        plant = replace(cfg.plant, **dict(zip(task["names"], vals)))
        try:
            m = metrics(simulate(replace(cfg, plant=plant), ctl, scenario),
                        reference_kind=cfg.reference.kind)
            err = ""
        except SimulationError as exc:
            m, err = dict.fromkeys(METRIC_KEYS), str(exc)
        meets = 0 if err else int(_meets(m, task["specs"]))
        rows.append((int(i), *(float(v) for v in vals), *(m[k] for k in METRIC_KEYS), meets, err))
    return rows


# --------------------------------------------------------------------------- table I/O

def _cell(value: Any) -> str:
    if value is None:
        return ""
    if isinstance(value, float):
        return repr(value)
    return str(value)


def _line(row: Sequence[Any]) -> str:
    buf = io.StringIO()
    csv.writer(buf, lineterminator="\n").writerow([_cell(v) for v in row])
    return buf.getvalue()


def _parse(fields: list[str], cols: Sequence[str], where: str = "") -> tuple:
    """One table row from its text fields; :class:`SweepError` naming the cell if one is not
    the number its column holds."""
    out: list[Any] = []
    for name, text in zip(cols, fields):
        try:
            if name == "error":
                out.append(text)
            elif name in ("sample", "meets_specs", "events"):
                out.append(None if text == "" and name != "sample" else int(text))
            else:
                out.append(None if text == "" else float(text))
        except ValueError:
            kind = "a whole number" if name in ("sample", "meets_specs", "events") else "a number"
            raise SweepError(f"{where}column {name!r} holds {text[:40]!r}, not {kind}: the table is "
                             "corrupt; delete it and its sidecar to start the sweep again") from None
    return tuple(out)


def _read_journal(path: Path, cols: Sequence[str], *, repair: bool = True) -> list[tuple]:
    """The rows of a CSV journal; a half-written last line is dropped (and, with ``repair``,
    cut off the file, which the sweep then appends to: never through a link)."""
    data = path.read_bytes()
    if data and not data.endswith(b"\n"):
        cut = data.rfind(b"\n") + 1
        if repair:
            with open(path, "r+b", opener=lambda p, flags: os.open(p, flags | os.O_NOFOLLOW)) as fh:
                fh.truncate(cut)
                fh.flush()
                os.fsync(fh.fileno())
        data = data[:cut]
    try:
        lines = data.decode("utf-8").splitlines()
    except UnicodeDecodeError as exc:
        raise SweepError(f"{str(path)!r} is not UTF-8 text (byte {exc.start}): the table is corrupt; "
                         "delete it and its sidecar to start the sweep again") from None
    header = _line(cols).rstrip("\n")
    if not lines:
        return []
    if lines[0] != header:
        raise SweepError(f"{str(path)!r} has the header {lines[0]!r}, not this sweep's {header!r}; "
                         "choose another --out or delete it")
    rows = []
    for n, fields in enumerate(csv.reader(lines[1:]), start=2):
        if len(fields) != len(cols):
            raise SweepError(f"{str(path)!r} line {n} has {len(fields)} fields, not {len(cols)}: the "
                             "table is corrupt; delete it to start the sweep again")
        rows.append(_parse(fields, cols, f"{str(path)!r} line {n}: "))
    return rows


def read_table(path: str | os.PathLike[str]) -> tuple[tuple[str, ...], list[tuple]]:
    """``(columns, rows)`` of a finished sweep table (CSV or Parquet) and its sidecar."""
    p = Path(path)
    meta = _read_meta(p)
    if meta is None:
        raise SweepError(f"{str(p)!r} has no sidecar {str(_meta_path(p))!r}; it is not a sweep table")
    cols = tuple(meta["columns"])
    if p.suffix == ".parquet":
        df = _pandas_parquet().read_parquet(p)
        rows = [_from_frame(r, cols) for r in df.itertuples(index=False, name=None)]
    else:
        rows = _read_journal(p, cols, repair=False)          # reading never changes the table
    return cols, rows


def _from_frame(values: tuple, cols: Sequence[str]) -> tuple:
    out: list[Any] = []
    for name, v in zip(cols, values):
        if name == "error":
            out.append(str(v))
        elif name in ("sample", "meets_specs", "events"):
            out.append(None if v is None or (isinstance(v, float) and math.isnan(v)) else int(v))
        else:
            out.append(None if v is None or math.isnan(v) else float(v))
    return tuple(out)


def _pandas_parquet():
    try:
        import pandas as pd
        import pyarrow  # noqa: F401
    except ImportError:
        raise SweepError("a .parquet table needs pandas and pyarrow (pip install pandas pyarrow); "
                         "or write CSV with --out FILE.csv") from None
    return pd


def _meta_path(out: Path) -> Path:
    return out.with_name(out.name + ".meta.json")


def _journal_path(out: Path) -> Path:
    return out if out.suffix != ".parquet" else out.with_name(out.name + ".partial.csv")


def _read_meta(out: Path) -> dict[str, Any] | None:
    p = _meta_path(out)
    if not p.is_file():
        return None
    try:
        meta = json.loads(p.read_text(encoding="utf-8"))
    except (OSError, ValueError) as exc:
        raise SweepError(f"cannot read the sweep metadata {str(p)!r}: {exc}; delete it and the "
                         "table to start again") from None
    if not isinstance(meta, dict) or not isinstance(meta.get("columns"), list):
        raise SweepError(f"the sweep metadata {str(p)!r} is not an object with the table's columns; "
                         "delete it and the table to start again")
    return meta


def _write_text_atomic(path: Path, text: str) -> None:
    write_text(path, text, what="sweep file")


def _write_meta(out: Path, meta: dict[str, Any], *, complete: bool) -> None:
    _write_text_atomic(_meta_path(out), json.dumps({**meta, "complete": complete}, indent=1,
                                                   sort_keys=True) + "\n")


def _write_final(out: Path, cols: Sequence[str], rows: list[tuple]) -> None:
    if out.suffix == ".parquet":
        pd = _pandas_parquet()
        frame = pd.DataFrame([[(np.nan if v is None else v) if c != "error" else v
                               for c, v in zip(cols, r)] for r in rows], columns=list(cols))
        with atomic_open(out, what="table") as fh:
            frame.to_parquet(fh, index=False)
    else:
        _write_text_atomic(out, "".join(_line(r) for r in [tuple(cols), *rows]))


class _Journal:
    """Appends whole lines, flushed and fsynced, so an interruption loses at most a chunk."""

    def __init__(self, path: Path, cols: Sequence[str], fresh: bool):
        # Never through a link nor into a FIFO or device (checked before, and O_NOFOLLOW here).
        self._fh = open(path, "w" if fresh else "a", encoding="utf-8", newline="",
                        opener=lambda p, flags: os.open(p, flags | os.O_NOFOLLOW | os.O_CLOEXEC, FILE_MODE))
        if fresh:
            self.append([tuple(cols)])

    def append(self, rows: Iterable[Sequence[Any]]) -> None:
        self._fh.write("".join(_line(r) for r in rows))
        self._fh.flush()
        os.fsync(self._fh.fileno())

    def close(self) -> None:
        self._fh.close()


# ------------------------------------------------------------------------------ running

@dataclass
class SweepResult:
    """A finished sweep: its spec, header, rows sorted by ``sample``, and what this run did."""

    spec: SweepSpec
    columns: tuple[str, ...]
    rows: list[tuple]
    computed: int
    seconds: float
    out: str | None = None

    def column(self, name: str) -> list[Any]:
        j = self.columns.index(name)
        return [r[j] for r in self.rows]


def _controller_source(cfg: Config) -> str:
    from symdesign.codegen.render import render_files
    from symdesign.codegen.spec import controller_spec
    from symdesign.designs.evaluate import design
    return render_files(controller_spec(design(cfg), name="controller"),
                        languages=("python",))["controller.py"]


def _chunks(indices: list[int], size: int) -> list[list[int]]:
    return [indices[k:k + size] for k in range(0, len(indices), size)]


def _pool(workers: int):
    """A process pool whose workers (and forkserver) die with this process
    (:mod:`symdesign.sweep.lifetime`)."""
    import multiprocessing
    from concurrent.futures import ProcessPoolExecutor

    from symdesign.sweep.lifetime import die_with_parent
    methods = multiprocessing.get_all_start_methods()
    if "forkserver" in methods:
        # A server that imported symdesign once forks every worker: quick to start and
        # free of the parent's threads (a progress bar, a Dask client).  It preloads the
        # module that ties its life to this process's first.
        ctx = multiprocessing.get_context("forkserver")
        ctx.set_forkserver_preload(["symdesign.sweep._forkserver", "symdesign.sweep.run"])
    else:
        ctx = multiprocessing.get_context("spawn")
    return ProcessPoolExecutor(max_workers=workers, mp_context=ctx, initializer=die_with_parent)


def _stop_workers(pool: Any) -> None:
    """End a pool's worker processes now (on an interrupt: their running chunks are lost and
    recomputed by the next run; every finished chunk is already in the journal)."""
    for proc in list(getattr(pool, "_processes", {}).values()):
        if proc.is_alive():
            proc.terminate()
    pool.shutdown(wait=True, cancel_futures=True)


class _Terminated(BaseException):
    """``SIGTERM`` arrived while a sweep ran (raised in the main thread by the handler)."""


def _on_sigterm(signum, frame):
    import signal
    signal.signal(signal.SIGTERM, signal.SIG_IGN)      # once: the shutdown must not be interrupted
    raise _Terminated()


#: Seconds to wait for a Dask scheduler to answer (connecting and the handshake together).
SCHEDULER_TIMEOUT = 10.0
_ADDRESS = re.compile(r"(?:tcp://)?(\[[0-9A-Fa-f:.]+\]|[A-Za-z0-9._-]+):([0-9]{1,5})")


def check_scheduler_address(address: str) -> str:
    """``address`` as ``tcp://HOST:PORT`` if it is one, else :class:`ConfigError`.

    Only plain TCP is supported (``tls://``, ``ucx://`` and others need certificates or
    libraries a sweep does not set up), and ``inproc://`` addresses of a cluster in this
    same process (``distributed.LocalCluster(processes=False)``, from Python).

    Examples
    --------
    >>> check_scheduler_address("localhost:8786")
    'tcp://localhost:8786'
    """
    if isinstance(address, str) and re.fullmatch(r"inproc://\S+", address):
        return address
    m = _ADDRESS.fullmatch(address.strip()) if isinstance(address, str) else None
    if m is None or not 0 < int(m.group(2)) < 65536:
        raise ConfigError(f"--scheduler {address!r} is not a Dask scheduler address tcp://HOST:PORT "
                          "(for example tcp://127.0.0.1:8786); only plain TCP is supported")
    return f"tcp://{m.group(1)}:{int(m.group(2))}"


def _dask_client(address: str):
    try:
        import distributed
    except ImportError:
        raise SweepError("--scheduler needs dask.distributed, which is not installed "
                         "(pip install 'dask[distributed]')") from None
    address = check_scheduler_address(address)
    # The client is made in a helper thread with a hard deadline: a listener that accepts
    # the connection but never answers would otherwise hold the handshake forever, and
    # one that answers another protocol (HTTP) makes the client misread a frame length.
    box: dict[str, Any] = {}

    def connect() -> None:
        try:
            box["client"] = distributed.Client(address, timeout=f"{SCHEDULER_TIMEOUT:g}s")
        except BaseException as exc:            # reported in the caller's thread
            box["error"] = exc
    worker = threading.Thread(target=connect, name="symdesign-dask-connect", daemon=True)
    worker.start()
    worker.join(SCHEDULER_TIMEOUT + 5.0)
    if worker.is_alive():
        raise SweepError(f"the Dask scheduler {address!r} accepted the connection but did not "
                         f"answer within {SCHEDULER_TIMEOUT + 5.0:g} s; check the address and "
                         "that a dask scheduler listens there")
    exc = box.get("error")
    if exc is None:
        return box["client"]
    if isinstance(exc, (MemoryError, OverflowError)):
        raise SweepError(f"{address!r} does not speak the Dask protocol (it answered something "
                         "else, perhaps HTTP); give the address of a dask scheduler") from None
    if isinstance(exc, (OSError, TimeoutError, ValueError, EOFError)) or type(exc).__name__ in (
            "CommClosedError", "TimeoutError"):
        text = str(exc).splitlines()[0] if str(exc) else type(exc).__name__
        raise SweepError(f"cannot connect to the Dask scheduler {address!r}: {text}") from None
    raise SweepError(f"cannot connect to the Dask scheduler {address!r}: {type(exc).__name__}: "
                     f"{str(exc).splitlines()[0] if str(exc) else ''}") from None


def _execute(tasks: list[dict[str, Any]], *, workers: int, client: Any,
             on_rows: Callable[[list[tuple]], None]) -> None:
    """Run ``tasks`` (on a Dask ``client``, else in this process or a process pool), handing
    each task's rows to ``on_rows`` as it completes."""
    if client is not None:
        import distributed
        futures = [client.submit(simulate_chunk, t, pure=False) for t in tasks]
        try:
            for fut in distributed.as_completed(futures):
                on_rows(fut.result())
        except BaseException:
            client.cancel(futures)
            raise
        return
    if workers <= 1:
        for t in tasks:
            on_rows(simulate_chunk(t))
        return
    import signal
    from concurrent.futures import as_completed
    pool = _pool(workers)
    # SIGTERM ends the sweep like an interrupt: the pool is shut down, its workers ended,
    # the journal closed; the process then exits with status 143 (128 + SIGTERM).
    main_thread = threading.current_thread() is threading.main_thread()
    previous = signal.signal(signal.SIGTERM, _on_sigterm) if main_thread else None
    try:
        futures = [pool.submit(simulate_chunk, t) for t in tasks]
        for fut in as_completed(futures):
            on_rows(fut.result())
    except _Terminated:
        _stop_workers(pool)
        raise SystemExit(128 + signal.SIGTERM) from None
    except BaseException:
        _stop_workers(pool)
        raise
    else:
        pool.shutdown(wait=True)
    finally:
        if main_thread:
            signal.signal(signal.SIGTERM, previous)


def run_sweep(spec: SweepSpec, *, out: str | os.PathLike[str] | None = None, workers: int | None = None,
              chunk_size: int | None = None, scheduler: str | None = None,
              progress: bool | None = None) -> SweepResult:
    """Run (or resume) the sweep ``spec``.

    Parameters
    ----------
    spec
        What to compute.
    out
        The table (``.csv``, or ``.parquet`` with pyarrow); resumed if it holds part of
        this same sweep.  ``None``: keep the rows in memory only.
    workers
        Local processes (default ``os.cpu_count()``); ``1`` runs in this process.
        Ignored with ``scheduler``.
    chunk_size
        Samples per task (default: about four tasks per worker, at most 64 samples).
    scheduler
        Address of a ``dask.distributed`` scheduler (``tcp://host:8786``).
    progress
        Show a tqdm progress bar on stderr (``None``: only on a terminal).

    Raises
    ------
    SweepError
        ``out`` belongs to a different sweep or another sweep is writing it, ``out`` (or its
        sidecar or journal) is not a regular file, Dask is missing or unreachable.
    """
    if out is not None:
        # One writer per table: a second sweep into the same --out fails at once.
        target = _check_table_paths(out)
        with contextlib.ExitStack() as stack:
            try:
                stack.enter_context(folder_lock(target.parent, name=f".{target.name}.lock", timeout=0,
                                                what=f"the table {str(target)!r}"))
            except ConfigError as exc:
                raise SweepError(str(exc)) from None
            return _run_sweep(spec, out=out, workers=workers, chunk_size=chunk_size,
                              scheduler=scheduler, progress=progress)
    return _run_sweep(spec, out=out, workers=workers, chunk_size=chunk_size, scheduler=scheduler,
                      progress=progress)


def _check_table_paths(out: str | os.PathLike[str]) -> Path:
    """``out`` as a Path if the table, its sidecar and its journal may be written, else raise."""
    try:
        target = check_target(out, what="table")
        check_target(_meta_path(target), what="sweep metadata")
        # The journal is appended to in place, so not even a link to a regular file will do.
        check_target(_journal_path(target), what="table", symlinks=False)
    except ConfigError as exc:
        raise SweepError(str(exc)) from None
    return target


def _run_sweep(spec: SweepSpec, *, out, workers, chunk_size, scheduler, progress) -> SweepResult:
    t0 = time.perf_counter()
    cols = columns(spec)
    meta = spec.metadata()
    values = draw(spec)
    done: dict[int, tuple] = {}
    out_path = Path(out) if out is not None else None
    journal = None
    if workers is not None and (isinstance(workers, bool) or workers < 1):
        raise ParameterError(f"--workers {workers!r} must be a whole number >= 1")
    if chunk_size is not None and chunk_size < 1:
        raise ParameterError(f"--chunk-size {chunk_size!r} must be a whole number >= 1")
    if out_path is not None:
        _check_table_paths(out_path)
        if out_path.suffix == ".parquet":
            _pandas_parquet()
        old = _read_meta(out_path)
        jpath = _journal_path(out_path)
        if old is None and (out_path.exists() or jpath.exists()):
            raise SweepError(f"{str(out_path)!r} exists but has no sidecar {str(_meta_path(out_path))!r}, "
                             "so it is not a table of this sweep; choose another --out or delete it")
        if old is not None:
            diff = [k for k in meta if old.get(k) != meta[k]]
            if diff:
                raise SweepError(f"{str(out_path)!r} holds a different sweep (it differs in "
                                 f"{', '.join(diff)}); choose another --out or delete it and its "
                                 "sidecar to start again")
            if old.get("complete") and out_path.exists():
                _, rows = read_table(out_path)
                done = {r[0]: r for r in rows}
            elif jpath.exists():
                done = {r[0]: r for r in _read_journal(jpath, cols)}
        for i, r in done.items():
            if not (0 <= i < spec.samples) or any(a != float(b) for a, b in zip(r[1:], values[i])):
                raise SweepError(f"{str(out_path)!r} row for sample {i} does not match this sweep's "
                                 "parameters; delete it and its sidecar to start again")
    missing = [i for i in range(spec.samples) if i not in done]
    source = _controller_source(spec.config) if missing else ""
    client = _dask_client(scheduler) if scheduler is not None and missing else None
    bar = None
    try:
        if client is not None:
            slots = max(1, sum(client.nthreads().values()))
        else:
            slots = workers or os.cpu_count() or 1
        size = chunk_size or max(1, min(64, math.ceil(len(missing) / (4 * slots))))
        base = {"source": source, "config": spec.config.to_dict(), "scenario": asdict(spec.scenario),
                "names": [v.name for v in spec.vary], "specs": spec.specs}
        tasks = [dict(base, indices=c, values=[[float(x) for x in values[i]] for i in c])
                 for c in _chunks(missing, size)]
        if out_path is not None and missing:
            _write_meta(out_path, meta, complete=False)
            journal = _Journal(_journal_path(out_path), cols, fresh=not done)
        from tqdm import tqdm
        bar = tqdm(total=spec.samples, initial=len(done), unit="sim", desc="sweep", file=sys.stderr,
                   disable=(not progress) if progress is not None else None, leave=False)

        def on_rows(rows: list[tuple]) -> None:
            if journal is not None:
                journal.append(rows)
            for r in rows:
                done[r[0]] = r
            bar.update(len(rows))

        _execute(tasks, workers=slots, client=client, on_rows=on_rows)
    finally:
        if bar is not None:
            bar.close()
        if journal is not None:
            journal.close()
        if client is not None:
            client.close()
    rows = [done[i] for i in range(spec.samples)]
    if out_path is not None and (missing or not _read_meta(out_path).get("complete")):
        _write_final(out_path, cols, rows)
        _write_meta(out_path, meta, complete=True)
    if out_path is not None and _journal_path(out_path) != out_path:
        # Only once the sidecar says the table is complete: killed before, a rerun resumes
        # from the journal instead of starting again.
        _journal_path(out_path).unlink(missing_ok=True)
    return SweepResult(spec=spec, columns=cols, rows=rows, computed=len(missing),
                       seconds=time.perf_counter() - t0, out=None if out is None else str(out))
