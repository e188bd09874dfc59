"""Benchmark: a robustness sweep with the batched simulation, beside the per-row path.

Run from the repository root::

    .venv/bin/python benchmarks/bench_sweep_batch.py [--samples N] [--per-row M]
                                                     [--dask-samples K] [--duration D]
                                                     [--json FILE]

What is measured (see benchmarks/README.md), on the thesis's velocity loop
(``examples/velocity_settling.toml``), a step reference, ``J`` within +-20 % and ``Fc``
within +-50 %, ``D`` s per sample (default 0.5):

1. *batched, one core* -- ``symdesign.sweep.run.run_sweep`` of ``N`` samples (default
   10,000) with ``workers=1`` (in this process, the default chunking), wall time.
2. *per-row, one core* -- the same sweep's first ``M`` samples (default 200) simulated
   one by one by ``symdesign.sim.exact.simulate`` (``simulate_chunk`` with the per-row
   switch, in this process), as simulations per second: today's path.
3. *Dask* -- the batched sweep of ``K`` samples (``--dask-samples``, default 2,000) on a
   ``distributed.LocalCluster`` of 1 and of 2 worker processes (one thread each), started
   and warmed up before timing: wall time, the workers' own CPU seconds
   (``time.process_time`` in each worker, before and after) and the load average.

Wall time (``time.perf_counter``) and, for the in-process runs, this process's CPU time
(``time.process_time``): on a loaded machine the CPU time is what one free core would take.

The load average is printed before and after: the machine is shared.  Nothing asserts
anything about times.  The derivation cache is a fresh temporary folder.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import shutil
import sys
import tempfile
import time
from dataclasses import asdict
from pathlib import Path

from machine import cpu_model  # noqa: E402  (benchmarks/machine.py; run as a script)

ROOT = Path(__file__).resolve().parent.parent
if str(ROOT) not in sys.path:
    sys.path.insert(0, str(ROOT))
CFG = ROOT / "examples" / "velocity_settling.toml"


def _spec(samples: int, duration: float):
    from symdesign import load_config
    from symdesign.sim.exact import Scenario
    from symdesign.sweep.run import SweepSpec, parse_vary
    cfg = load_config(CFG)
    return SweepSpec(cfg, (parse_vary("J=±20%", cfg), parse_vary("Fc=±50%", cfg)),
                     samples=samples, seed=0, scenario=Scenario(duration=duration))


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--samples", type=int, default=10_000)
    ap.add_argument("--per-row", type=int, default=200)
    ap.add_argument("--duration", type=float, default=0.5)
    ap.add_argument("--dask-samples", type=int, default=2000)
    ap.add_argument("--json", default=None)
    args = ap.parse_args(argv)
    cache = tempfile.mkdtemp(prefix="symdesign-bench-")
    os.environ["SYMDESIGN_CACHE_DIR"] = cache
    try:
        out = run(args)
    finally:
        shutil.rmtree(cache, ignore_errors=True)
    print(json.dumps(out, indent=2))
    if args.json:
        Path(args.json).write_text(json.dumps(out, indent=2) + "\n")
    return 0


def run(args) -> dict:
    import distributed

    from symdesign.sweep.run import draw, run_sweep
    from symdesign.sweep.workers import _controller_source, simulate_chunk

    res: dict = {"machine": {"cpu": cpu_model(), "cores": os.cpu_count(),
                             "python": platform.python_version(),
                             "load_before": list(os.getloadavg())},
                 "samples": args.samples, "duration": args.duration}
    spec = _spec(args.samples, args.duration)
    run_sweep(_spec(8, args.duration), workers=1, progress=False)          # warm-up

    t0, c0 = time.perf_counter(), time.process_time()
    batched = run_sweep(spec, workers=1, progress=False)
    res["batched_one_core_s"] = time.perf_counter() - t0
    res["batched_one_core_cpu_s"] = time.process_time() - c0
    res["batched_one_core_per_s"] = args.samples / res["batched_one_core_s"]
    res["batched_one_core_per_cpu_s"] = args.samples / res["batched_one_core_cpu_s"]
    print(f"batched: {res['batched_one_core_s']:.1f} s wall, {res['batched_one_core_cpu_s']:.1f} s CPU",
          file=sys.stderr)

    values = draw(spec)[: args.per_row]
    task = {"source": _controller_source(spec.config), "config": spec.config.to_dict(),
            "scenario": asdict(spec.scenario), "names": [v.name for v in spec.vary],
            "specs": spec.specs, "indices": list(range(len(values))),
            "values": [[float(x) for x in v] for v in values], "per_row": True}
    t0, c0 = time.perf_counter(), time.process_time()
    per_row = simulate_chunk(task)
    res["per_row_one_core_per_s"] = len(values) / (time.perf_counter() - t0)
    res["per_row_one_core_per_cpu_s"] = len(values) / (time.process_time() - c0)
    res["speedup_batched_over_per_row"] = (res["batched_one_core_per_s"]
                                           / res["per_row_one_core_per_s"])
    res["speedup_batched_over_per_row_cpu"] = (res["batched_one_core_per_cpu_s"]
                                               / res["per_row_one_core_per_cpu_s"])
    print(f"per-row: {res['per_row_one_core_per_s']:.1f}/s wall", file=sys.stderr)
    # The two paths agree to rounding: the largest relative difference of a metric.
    worst = 0.0
    for a, b in zip(per_row, batched.rows):
        for x, y in zip(a[3:-2], b[3:-2]):
            if isinstance(x, float) and isinstance(y, float) and x != y:
                worst = max(worst, abs(x - y) / max(abs(x), 1e-300))
    res["per_row_vs_batched_max_rel_metric_difference"] = worst

    dspec = _spec(args.dask_samples, args.duration)
    res["dask_samples"] = args.dask_samples
    for n in (1, 2):
        with distributed.LocalCluster(processes=True, n_workers=n, threads_per_worker=1,
                                      dashboard_address=None) as cluster, \
                distributed.Client(cluster) as client:
            run_sweep(_spec(8, args.duration), scheduler=cluster.scheduler_address,
                      progress=False)                                       # warm-up
            load = os.getloadavg()[0]
            cpu0 = client.run(time.process_time)
            t0 = time.perf_counter()
            run_sweep(dspec, scheduler=cluster.scheduler_address, progress=False)
            wall = time.perf_counter() - t0
            cpu1 = client.run(time.process_time)
            # The workers' own CPU seconds: what the sweep cost them, whatever else ran.
            cpu = sum(cpu1[w] - cpu0[w] for w in cpu1)
            res[f"dask_{n}_workers_s"] = wall
            res[f"dask_{n}_workers_cpu_s"] = cpu
            res[f"dask_{n}_workers_load"] = [load, os.getloadavg()[0]]
            print(f"dask {n}: {wall:.1f} s wall, {cpu:.1f} s CPU in the workers, "
                  f"load {load:.1f} -> {os.getloadavg()[0]:.1f}", file=sys.stderr)
    res["dask_scaling_2_over_1"] = res["dask_1_workers_s"] / res["dask_2_workers_s"]
    # On 2 shared cores a second worker can only help as far as a core is free: the
    # ratio of wall times beside the CPU the workers spent says how far it was.
    res["dask_cpu_2_over_1"] = res["dask_2_workers_cpu_s"] / res["dask_1_workers_cpu_s"]
    print(f"dask 2 workers over 1: {res['dask_scaling_2_over_1']:.2f}x wall "
          f"(CPU {res['dask_cpu_2_over_1']:.2f}x of 1 worker's)", file=sys.stderr)
    res["machine"]["load_after"] = list(os.getloadavg())
    return res


if __name__ == "__main__":
    sys.exit(main())
