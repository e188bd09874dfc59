"""Benchmark: cold SymPy derivation vs. cached closed forms vs. the numeric twin.

Run from the repository root::

    .venv/bin/python benchmarks/bench_design.py [--repeat N] [--cold-repeat M]
                                                [--blas-threads K] [--json FILE]

What is measured (see benchmarks/README.md for the meaning of every row):

1. *cold derive()* -- in a fresh Python process, with ``SYMDESIGN_CACHE_DIR`` pointed at
   a new, empty temporary folder and the in-memory cache cleared, the wall time of
   ``symdesign.symbolic.cache.derive(structure)`` (this runs SymPy and writes the disk
   cache).  The import time of the process is reported separately.
2. *cached design()* -- in this process, with the derivation in memory: ``design(cfg)``
   for a new parameter set each repetition (``J`` perturbed, explicit ``Pv``/``Pp``
   from the example so no gain tuning runs); and the raw printed evaluator
   ``Derivation.evaluate(numbers)`` + ``Derivation.evaluate_outer(Np, Dp, Dr)``.
3. *disk hit* -- in a fresh Python process, memory cache empty and disk cache warm:
   ``derive()`` from disk, then one ``design(cfg)`` (which also compiles the printed
   evaluator).
4. *twin* -- ``symdesign.twin.design.numeric_design(cfg)`` for the same parameter sets.

All times are ``time.perf_counter`` wall times; medians over repetitions, a warm-up
run excluded.  BLAS thread pools are pinned to one thread by default (``--blas-threads``)
because every matrix here is tiny and an oversubscribed OpenBLAS pool adds stalls of
milliseconds to single LAPACK calls.  Nothing here asserts anything about times:
numbers vary by machine.
"""

from __future__ import annotations

import argparse
import datetime as _dt
import json
import os
import platform
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from machine import cpu_model  # noqa: E402  (benchmarks/machine.py; run as a script)

ROOT = Path(__file__).resolve().parent.parent
LOOPS = {
    "velocity": ROOT / "examples" / "velocity_settling.toml",
    "position": ROOT / "examples" / "position_settling.toml",
}
#: Relative perturbations of J span +-JITTER around the example's value.
JITTER = 0.10
#: Environment variables that set the BLAS/OpenMP thread pools (read at numpy/scipy import).
BLAS_VARS = ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS")


# =============================================================================== worker
# A worker is this same file run with ``--worker MODE``.  It prints one JSON line.

def _worker(mode: str, config_path: str | None) -> None:
    t = time.perf_counter
    t_all = t()
    if str(ROOT) not in sys.path:
        sys.path.insert(0, str(ROOT))
    if mode == "imports":
        # Incremental import times, in this order (a later entry excludes what an
        # earlier one already imported).
        imports: dict[str, float] = {}
        for name in ("numpy", "sympy", "scipy.signal", "symdesign", "symdesign.twin.design"):
            t0 = t()
            __import__(name)
            imports[name] = t() - t0
        imports["total"] = t() - t_all
        print(json.dumps({"mode": mode, "imports": imports}))
        return
    t0 = t()
    import importlib

    import symdesign  # noqa: F401  (what a user of the API imports)
    from symdesign import config as sconfig
    from symdesign.symbolic import cache as sderivation
    sdesign = importlib.import_module("symdesign.designs.evaluate")
    import_time = t() - t0
    loaded = [m for m in ("sympy", "scipy.signal", "control") if m in sys.modules]

    cfg = sconfig.load_config(config_path)
    structure = cfg.structure()
    sderivation.clear_memory_cache()
    before = sderivation.DERIVATIONS_RUN["count"]
    out: dict[str, object] = {"mode": mode, "import": import_time, "loaded": loaded,
                              "cache_dir": str(sderivation.cache_dir())}
    t0 = t()
    der = sderivation.derive(structure)
    out["derive"] = t() - t0
    out["sympy_derivations_run"] = sderivation.DERIVATIONS_RUN["count"] - before
    if mode == "disk":
        t0 = t()
        sdesign.design(cfg, derivation=der)
        out["first_design"] = t() - t0
    print(json.dumps(out))


def _run_worker(mode: str, loop: str | None, cache: Path) -> dict:
    env = dict(os.environ, SYMDESIGN_CACHE_DIR=str(cache))
    cmd = [sys.executable, str(Path(__file__).resolve()), "--worker", mode]
    if loop is not None:
        cmd += ["--config", str(LOOPS[loop])]
    t0 = time.perf_counter()
    proc = subprocess.run(cmd, env=env, cwd=ROOT, capture_output=True, text=True)
    wall = time.perf_counter() - t0
    if proc.returncode != 0:
        raise RuntimeError(f"worker {mode}/{loop} failed:\n{proc.stderr}")
    data = json.loads(proc.stdout.strip().splitlines()[-1])
    data["process_wall"] = wall
    return data


# ============================================================================ measuring

def _loadavg() -> str:
    try:
        return " ".join(f"{x:.2f}" for x in os.getloadavg())
    except (AttributeError, OSError):
        return "unknown"


def machine_info() -> dict:
    import control
    import numpy
    import scipy
    import sympy
    cpu = cpu_model()
    try:
        usable = len(os.sched_getaffinity(0))
    except AttributeError:
        usable = os.cpu_count()
    return {
        "python": platform.python_version(), "implementation": platform.python_implementation(),
        "numpy": numpy.__version__, "sympy": sympy.__version__, "scipy": scipy.__version__,
        "control": control.__version__, "platform": platform.platform(), "cpu": cpu,
        "cpu_count": os.cpu_count(), "nproc": usable,
    }


def measure_fresh_processes(loop: str, cold_repeat: int) -> dict:
    """Cold derive and disk-hit, each in fresh processes; first pair is a warm-up."""
    cold, disk = [], []
    for i in range(cold_repeat + 1):
        cache = Path(tempfile.mkdtemp(prefix=f"symdesign-bench-{loop}-"))
        try:
            c = _run_worker("cold", loop, cache)          # empty disk cache
            d = _run_worker("disk", loop, cache)          # same folder, now warm
        finally:
            shutil.rmtree(cache, ignore_errors=True)
        if c["sympy_derivations_run"] != 1 or d["sympy_derivations_run"] != 0:
            print(f"  note: {loop} run {i}: cold ran {c['sympy_derivations_run']} SymPy "
                  f"derivations, disk hit ran {d['sympy_derivations_run']} (expected 1 and 0)",
                  file=sys.stderr)
        if i > 0:                                          # i == 0 is the warm-up
            cold.append(c)
            disk.append(d)
    return {"cold": cold, "disk": disk}


def measure_imports(repeat: int) -> list[dict]:
    """Incremental import breakdown in fresh processes; the first run is a warm-up."""
    cache = Path(tempfile.mkdtemp(prefix="symdesign-bench-imports-"))
    try:
        runs = [_run_worker("imports", None, cache) for _ in range(repeat + 1)]
    finally:
        shutil.rmtree(cache, ignore_errors=True)
    return runs[1:]


def _max_rel_diff(dsg, tw) -> float:
    """Largest relative difference between design() and the twin (a sanity check)."""
    import numpy as np
    worst = 0.0
    for key in ("K", "Np", "Dp", "Nr", "Dr", "N1", "Q1", "N2", "Dc"):
        a, b = getattr(dsg, key), tw[key]
        if a is None or b is None:
            continue
        if len(a) != len(b):
            return float("inf")
        a, b = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
        scale = max(1.0, float(np.max(np.abs(b))))
        worst = max(worst, float(np.max(np.abs(a - b))) / scale)
    return worst


def perturbed_configs(loop: str, n: int) -> tuple[object, list]:
    """The example config (warm-up) and ``n`` configs with J perturbed (new each time)."""
    from symdesign.config import config_from_dict, load_config
    base = load_config(LOOPS[loop])
    data = base.to_dict()
    if base.design.Pv is None or (loop == "position" and base.design.Pp is None):
        raise SystemExit(f"{LOOPS[loop]} must give Pv (and Pp) explicitly for this benchmark")
    J0 = base.plant.J
    cfgs = []
    for i in range(n):
        frac = -JITTER + 2 * JITTER * (i + 0.5) / n          # distinct J every repetition
        d = {k: dict(v) for k, v in data.items()}
        d["plant"]["J"] = J0 * (1.0 + frac)
        cfgs.append(config_from_dict(d))
    return base, cfgs


def measure_warm(loop: str, repeat: int, cache: Path) -> dict:
    """Cached design, raw evaluator and numeric twin, interleaved, new J each repetition."""
    import importlib
    os.environ["SYMDESIGN_CACHE_DIR"] = str(cache)
    from symdesign.designs import tuning
    from symdesign.symbolic import cache as sderivation
    from symdesign.twin import design as twin
    sdesign = importlib.import_module("symdesign.designs.evaluate")
    base, cfgs = perturbed_configs(loop, repeat)
    der = sderivation.derive(base.structure())
    # Warm-up (excluded): compiles the printed evaluator, fills lazy imports.
    sdesign.design(base)
    w = der.evaluate(base.numbers())
    der.evaluate_outer(w["Np"], w["Dp"], w["Dr"])
    twin.numeric_design(base)
    before = sderivation.DERIVATIONS_RUN["count"]
    t = time.perf_counter
    times = {"design": [], "evaluate": [], "evaluate_outer": [], "evaluator": [], "twin": [],
             "step_metrics": [], "coprime_checks": []}
    check = getattr(sdesign, "_check_coprime", None)
    diffs = []
    for cfg in cfgs:
        numbers = cfg.numbers()
        t0 = t(); dsg = sdesign.design(cfg); t1 = t()
        times["design"].append(t1 - t0)
        t0 = t(); out = der.evaluate(numbers); t1 = t()
        der.evaluate_outer(out["Np"], out["Dp"], out["Dr"]); t2 = t()
        times["evaluate"].append(t1 - t0)
        times["evaluate_outer"].append(t2 - t1)
        times["evaluator"].append(t2 - t0)
        t0 = t(); tw = twin.numeric_design(cfg); t1 = t()
        times["twin"].append(t1 - t0)
        # The step-response metrics design() reports as `achieved` (the twin has no
        # counterpart): the same calls design() makes, timed on their own.
        t0 = t()
        tuning.tf_step_metrics(der, numbers)
        if loop == "position":
            tuning.second_order_step_metrics(dsg.target[1], dsg.target[2])
        t1 = t()
        times["step_metrics"].append(t1 - t0)
        if check is not None and cfg.design.controller == "deadbeat":
            # design()'s coprimality checks (a private helper; skipped if it is gone).
            d = cfg.design
            t0 = t()
            check(dsg.Np, dsg.Dr, "Np N1 + Dr Q1 = 1", d.tracking_degrees)
            check(dsg.Np, dsg.Dp, "Np N2 + Dp Dc = 1", d.feedback_degrees)
            t1 = t()
            times["coprime_checks"].append(t1 - t0)
        diffs.append(_max_rel_diff(dsg, tw))
    times["max_rel_diff_design_vs_twin"] = max(diffs)
    times["sympy_derivations_run"] = sderivation.DERIVATIONS_RUN["count"] - before
    times["J"] = [c.plant.J for c in cfgs]
    return times


# ============================================================================ reporting

def _fmt(seconds: float) -> str:
    if seconds >= 1.0:
        return f"{seconds:8.3f} s "
    if seconds >= 1e-3:
        return f"{seconds * 1e3:8.3f} ms"
    return f"{seconds * 1e6:8.1f} us"


def _stats(xs: list[float]) -> dict:
    return {"n": len(xs), "median": statistics.median(xs), "min": min(xs), "max": max(xs)}


def summarize(fresh: dict, warm: dict) -> dict:
    rows: dict[str, list[tuple[str, dict]]] = {}
    ratios: dict[str, dict[str, float]] = {}
    for loop in LOOPS:
        f, w = fresh[loop], warm[loop]
        r = [
            ("import symdesign (fresh process)",
             _stats([x["import"] for x in f["cold"] + f["disk"]])),
            ("cold derive() [SymPy, empty disk cache, fresh process]",
             _stats([x["derive"] for x in f["cold"]])),
            ("disk-hit derive() [fresh process, disk warm]",
             _stats([x["derive"] for x in f["disk"]])),
            ("disk-hit first design() [incl. evaluator compile]",
             _stats([x["first_design"] for x in f["disk"]])),
            ("disk-hit derive() + first design()",
             _stats([x["derive"] + x["first_design"] for x in f["disk"]])),
            ("disk-hit whole process [python start to exit]",
             _stats([x["process_wall"] for x in f["disk"]])),
            ("cached design() [new J each rep]", _stats(w["design"])),
            ("  of which achieved step metrics (timed apart)", _stats(w["step_metrics"])),
        ]
        if w["coprime_checks"]:
            r.append(("  of which coprime/Sylvester checks (timed apart)",
                      _stats(w["coprime_checks"])))
        r += [
            ("cached evaluate() + evaluate_outer()", _stats(w["evaluator"])),
            ("  of which evaluate()", _stats(w["evaluate"])),
            ("  of which evaluate_outer()", _stats(w["evaluate_outer"])),
            ("twin numeric_design() [same J values]", _stats(w["twin"])),
        ]
        rows[loop] = r
        med = {name: s["median"] for name, s in r}
        design_m = med["cached design() [new J each rep]"]
        eval_m = med["cached evaluate() + evaluate_outer()"]
        twin_m = med["twin numeric_design() [same J values]"]
        cold_m = med["cold derive() [SymPy, empty disk cache, fresh process]"]
        disk_m = med["disk-hit derive() + first design()"]
        ratios[loop] = {
            "twin / cached design": twin_m / design_m,
            "twin / cached evaluate+evaluate_outer": twin_m / eval_m,
            "cold derive / cached design": cold_m / design_m,
            "disk-hit derive+first design / cached design": disk_m / design_m,
            "cold derive / twin": cold_m / twin_m,
        }
    return {"rows": rows, "ratios": ratios}


def print_report(info: dict, summary: dict, warm: dict, fresh: dict, imports: list[dict],
                 args, command: str) -> None:
    print("symdesign benchmark: cold derivation vs cached closed forms vs numeric twin")
    print(f"date: {_dt.datetime.now().astimezone().isoformat(timespec='seconds')}")
    print(f"command: {command}")
    print(f"machine: Python {info['python']} ({info['implementation']}), numpy {info['numpy']}, "
          f"sympy {info['sympy']}, scipy {info['scipy']}, control {info['control']}")
    print(f"         {info['platform']}; CPU: {info['cpu'] or 'unknown'}; "
          f"nproc {info['nproc']} (cpu_count {info['cpu_count']})")
    print(f"repetitions: warm {args.repeat} (J within +-{JITTER:.0%} of the example), "
          f"fresh-process {args.cold_repeat}; one warm-up run excluded from each")
    blas = ", ".join(f"{v}={os.environ.get(v, '(unset)')}" for v in BLAS_VARS)
    print(f"BLAS threads: {blas}")
    print(f"load average before / after: {info['load_before']} / {info['load_after']}")
    print("NOTE: wall times; numbers vary by machine, load and library versions. "
          "Compare ratios, not absolute times.")
    width = max(len(name) for r in summary["rows"].values() for name, _ in r)
    for loop, r in summary["rows"].items():
        design_m = dict((n, s["median"]) for n, s in r)["cached design() [new J each rep]"]
        print()
        print(f"== {loop} loop ({LOOPS[loop].relative_to(ROOT)}) ==")
        print(f"{'operation':<{width}}  {'n':>3}  {'median':>11}  {'min':>11}  {'max':>11}"
              f"  {'x cached design':>15}")
        for name, s in r:
            print(f"{name:<{width}}  {s['n']:>3}  {_fmt(s['median'])}  {_fmt(s['min'])}  "
                  f"{_fmt(s['max'])}  {s['median'] / design_m:>15.3g}")
        print("ratios (medians):")
        for k, v in summary["ratios"][loop].items():
            print(f"  {k:<46} {v:10.3g}")
        ran_warm = warm[loop]["sympy_derivations_run"]
        ran_disk = sum(x["sympy_derivations_run"] for x in fresh[loop]["disk"])
        ran_cold = sum(x["sympy_derivations_run"] for x in fresh[loop]["cold"])
        print(f"  SymPy derivations run: cold processes {ran_cold} (expect {len(fresh[loop]['cold'])}), "
              f"disk-hit processes {ran_disk} (expect 0), warm timing {ran_warm} (expect 0)")
        print(f"  sanity (untimed): max relative difference design() vs twin over K, Np, Dp, Nr, "
              f"Dr, N1, Q1, N2, Dc: {warm[loop]['max_rel_diff_design_vs_twin']:.2g}")
    loaded = sorted({m for loop in LOOPS for x in fresh[loop]["cold"] for m in x["loaded"]})
    print()
    print(f"'import symdesign' loads: {', '.join(loaded)} (python-control only with symdesign.twin.design)")
    print(f"Import breakdown ({len(imports)} fresh processes, medians, incremental in this order):")
    parts = [f"{k} {_fmt(statistics.median(x['imports'][k] for x in imports)).strip()}"
             for k in ("numpy", "sympy", "scipy.signal", "symdesign", "symdesign.twin.design")]
    print("  " + ", ".join(parts))
    print(f"  total {_fmt(statistics.median(x['imports']['total'] for x in imports)).strip()}"
          " (symdesign.twin.design adds python-control)")
    print()
    print("'x cached design' = row median / median of cached design() for that loop.")
    print("'twin / cached design' > 1 means the cached closed forms are that many times faster "
          "than the numeric twin; < 1 means the twin is faster.")


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0],
                                formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--repeat", type=int, default=50,
                   help="repetitions of the in-process (warm) measurements (default 50)")
    p.add_argument("--cold-repeat", type=int, default=3,
                   help="fresh-process repetitions of cold derive and disk hit (default 3)")
    p.add_argument("--blas-threads", type=int, default=1, metavar="N",
                   help="set OPENBLAS/OMP/MKL_NUM_THREADS=N for all measurements (default 1: "
                        "the matrices are tiny and a busy BLAS thread pool adds stalls); "
                        "0 leaves the environment as it is")
    p.add_argument("--json", metavar="FILE", help="also write all raw samples and results as JSON")
    p.add_argument("--worker", choices=("cold", "disk", "imports"), help=argparse.SUPPRESS)
    p.add_argument("--config", help=argparse.SUPPRESS)
    args = p.parse_args(argv)
    if args.worker:
        _worker(args.worker, args.config)
        return 0
    if args.repeat < 1 or args.cold_repeat < 1:
        p.error("--repeat and --cold-repeat must be >= 1")
    if args.blas_threads < 0:
        p.error("--blas-threads must be >= 0")
    if "numpy" in sys.modules:
        print("note: numpy already imported; --blas-threads may not take effect here",
              file=sys.stderr)
    if args.blas_threads:
        # Before numpy/scipy are imported here; subprocesses inherit it.
        for var in BLAS_VARS:
            os.environ[var] = str(args.blas_threads)
    command = " ".join([os.path.relpath(sys.executable, ROOT),
                        os.path.relpath(Path(sys.argv[0]).resolve(), ROOT)] + sys.argv[1:])
    if str(ROOT) not in sys.path:
        sys.path.insert(0, str(ROOT))

    load_before = _loadavg()
    print(f"import breakdown: {args.cold_repeat} fresh processes + 1 warm-up ...",
          file=sys.stderr, flush=True)
    imports = measure_imports(args.cold_repeat)
    fresh: dict[str, dict] = {}
    for loop in LOOPS:
        print(f"[{loop}] fresh processes: cold derive + disk hit, "
              f"{args.cold_repeat} + 1 warm-up ...", file=sys.stderr, flush=True)
        fresh[loop] = measure_fresh_processes(loop, args.cold_repeat)

    warm_cache = Path(tempfile.mkdtemp(prefix="symdesign-bench-warm-"))
    try:
        warm: dict[str, dict] = {}
        for loop in LOOPS:
            print(f"[{loop}] in-process: design / evaluator / twin, {args.repeat} reps ...",
                  file=sys.stderr, flush=True)
            warm[loop] = measure_warm(loop, args.repeat, warm_cache)
    finally:
        shutil.rmtree(warm_cache, ignore_errors=True)

    info = machine_info()
    info["load_before"], info["load_after"] = load_before, _loadavg()
    info["blas_env"] = {v: os.environ.get(v) for v in BLAS_VARS}
    summary = summarize(fresh, warm)
    print_report(info, summary, warm, fresh, imports, args, command)
    if args.json:
        payload = {
            "date": _dt.datetime.now().astimezone().isoformat(timespec="seconds"),
            "command": command, "machine": info,
            "repeat": args.repeat, "cold_repeat": args.cold_repeat, "jitter": JITTER,
            "rows": {loop: [{"operation": n, **s} for n, s in r]
                     for loop, r in summary["rows"].items()},
            "ratios": summary["ratios"],
            "raw": {"imports": imports, "fresh": fresh, "warm": warm},
        }
        Path(args.json).write_text(json.dumps(payload, indent=1), encoding="utf-8")
        print(f"\nwrote {args.json}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
