"""What one task runs: the nominal generated controller on a chunk of perturbed true plants.

A task is plain data (the controller's source text, the configuration, the scenario, the
sample indices and their parameters), so it runs the same in this process, in a process
pool or on a Dask worker.
"""

from __future__ import annotations

import hashlib
import sys
import threading
import types
from dataclasses import replace
from typing import Any

from symdesign.config import Config, config_from_dict
from symdesign.sim.batch import BATCH_PARAMETERS, coverage, simulate_batch_metrics
from symdesign.sim.exact import Scenario, SimulationError, simulate
from symdesign.sim.metrics import METRIC_KEYS, metrics
from symdesign.sweep.allocator import tune_allocator

__all__ = ["simulate_chunk"]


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

    The rows the batched simulation covers (:func:`symdesign.sim.batch.coverage`: a
    Coulomb plant with ``Fc > 0``, the continuous inner loop, a linear outer law) are
    simulated together by :func:`symdesign.sim.batch.simulate_batch_metrics` (their
    metrics straight from the batched arrays, no trajectory); the others one by
    one by :func:`symdesign.sim.exact.simulate`.  Which path a row takes, and its bits,
    depend only on the row, never on the other rows of its chunk.

    In a process whose environment pins glibc's trim threshold (a Dask worker), the
    allocator's thresholds are raised first (:func:`symdesign.sweep.allocator.tune_allocator`).
    """
    tune_allocator()
    cfg = config_from_dict(task["config"])
    scenario = Scenario(**task["scenario"])
    ctl = _controller_class(task["source"])()
    names = list(task["names"])
    results: list[Any] = [None] * len(task["indices"])
    # ``per_row`` (not set by the sweep; the benchmarks' baseline): every row one by one.
    batched = not task.get("per_row", False)
    if (batched and task["values"] and set(names) <= set(BATCH_PARAMETERS)
            and coverage(cfg, ctl, scenario) is None):
        params = {n: [float(v[j]) for v in task["values"]] for j, n in enumerate(names)}
        try:
            results = simulate_batch_metrics(cfg, ctl, scenario, params,
                                             reference_kind=cfg.reference.kind)
        except SimulationError:
            results = [None] * len(task["indices"])      # the per-row path says why, row by row
    rows = []
    for i, vals, res in zip(task["indices"], task["values"], results):
        err = ""
        if isinstance(res, SimulationError):
            m, err = dict.fromkeys(METRIC_KEYS), str(res)
        elif isinstance(res, dict):                  # the batched path's metrics
            m = res
        else:
            try:
                if res is None:
                    # On top of the true plant: [plant] overridden by [true_plant].
                    plant = replace(cfg.simulated_plant, **dict(zip(names, vals)))
                    res = simulate(replace(cfg, true_plant=plant), ctl, scenario)
                m = metrics(res, reference_kind=cfg.reference.kind)
            except SimulationError as exc:
                m, err = dict.fromkeys(METRIC_KEYS), str(exc)
        meets = 0 if err else int(_meets(m, task["specs"]))
        rows.append((int(i), *(float(v) for v in vals), *(m[k] for k in METRIC_KEYS), meets, err))
    return rows


def _controller_source(cfg: Config) -> str:
    from symdesign.codegen.render import render_files
    from symdesign.codegen.spec import controller_spec
    from symdesign.designs.evaluate import design
    return render_files(controller_spec(design(cfg), name="controller"),
                        languages=("python",))["controller.py"]
