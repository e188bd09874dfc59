"""Benchmark: the generated controllers' per-sample cost, and regeneration time.

Run from the repository root::

    .venv/bin/python benchmarks/bench_codegen.py [--n N] [--repeat R]
                                                 [--cold-repeat M] [--json FILE]

What is measured, in one run (see benchmarks/README.md for every row):

1. *Per call*, for a few generated controllers (deadbeat velocity loop, deadbeat
   position loop with a sine reference, the same with limits):

   * the generated Python module's ``Controller.outer_step`` and ``inner_step``;
   * the generated C functions in a C loop (a small driver compiled with ``gcc -O2``
     next to the generated ``.c``, timing itself with ``clock_gettime``);
   * the same C functions called one at a time through ``ctypes``;
   * ``scipy.signal.lfilter`` called one sample at a time with its state ``zi``
     carried, computing the same outer difference equation
     ``Dc c = N1 r - N2 y`` (two calls per sample: ``N1/Dc`` on ``r`` and ``N2/Dc``
     on ``y``; and a single call, ``N2/Dc`` on ``y`` alone, as a lower bound).

   Ratios are against the two-call ``lfilter`` per sample.
2. *Regeneration* -- ``symdesign.codegen.generate.generate()`` after a parameter change with
   the closed forms in memory (this process), in a fresh process with the disk cache
   warm (plus the whole ``symdesign generate`` command), and a cold derivation: a
   fresh process with an empty ``SYMDESIGN_CACHE_DIR``.

All Python-side times are ``time.perf_counter`` wall times; each row is the median
(min, max) over ``--repeat`` repetitions of ``--n`` calls, one warm-up excluded.
Nothing is asserted about times: numbers vary by machine and load.
"""

from __future__ import annotations

import argparse
import datetime as _dt
import importlib.util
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
if str(ROOT) not in sys.path:
    sys.path.insert(0, str(ROOT))
GENERATED = ROOT / "generated"
EXAMPLES = ROOT / "examples"
BLAS_VARS = ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS")
#: (label, name in generated/ or None, config, overrides); None: generated into a temp dir.
CONTROLLERS = [
    ("velocity deadbeat, step", "vel_case4_step", "velocity_settling.toml", []),
    ("position deadbeat, sine", "pos_case4_sine", "position_settling.toml",
     ["reference.kind=sine", "reference.amplitude=3.0", "reference.omega=2.0"]),
    ("position deadbeat, sine, limits", None, "position_settling.toml",
     ["reference.kind=sine", "reference.amplitude=3.0", "reference.omega=2.0",
      "limits.u_max=0.5", "limits.c_max=0.8"]),
]
REGEN = [("velocity", "velocity_settling.toml"), ("position", "position_settling.toml")]
CFLAGS = ["-std=c99", "-Wall", "-Wextra", "-Werror", "-pedantic"]

C_DRIVER = r"""
#define _POSIX_C_SOURCE 199309L
#include <stdio.h>
#include <stdlib.h>
#include <time.h>
#include "@NAME@.h"

static double now(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

static unsigned long long rng_state = 88172645463325252ULL;
static double uniform(void)   /* xorshift64, in [-1, 1) */
{
    rng_state ^= rng_state << 13;
    rng_state ^= rng_state >> 7;
    rng_state ^= rng_state << 17;
    return (double)(rng_state >> 11) / 4503599627370496.0 - 1.0;
}

int main(int argc, char **argv)
{
    long n = argc > 1 ? atol(argv[1]) : 100000;
    int reps = argc > 2 ? atoi(argv[2]) : 5;
    double *r = malloc(sizeof(double) * (size_t)n), *y = malloc(sizeof(double) * (size_t)n);
    double *q = malloc(sizeof(double) * (size_t)n), *v = malloc(sizeof(double) * (size_t)n);
    double *t_outer = malloc(sizeof(double) * (size_t)(reps + 1));
    double *t_inner = malloc(sizeof(double) * (size_t)(reps + 1));
    volatile double sink = 0.0;
    @NAME@_state s;
    long i;
    int k;
    if (!r || !y || !q || !v || !t_outer || !t_inner) return 1;
    for (i = 0; i < n; i++) {
        r[i] = 2.0 * uniform(); y[i] = 2.0 * uniform();
        q[i] = 1e-3 * uniform(); v[i] = 0.5 * uniform();
    }
    for (k = 0; k <= reps; k++) {          /* k == 0 is the warm-up */
        double t0, acc = 0.0;
        @NAME@_init(&s);
        t0 = now();
        for (i = 0; i < n; i++) acc += @NAME@_outer_step(&s, r[i], y[i]);
        t_outer[k] = (now() - t0) / (double)n;
        t0 = now();
        for (i = 0; i < n; i++) acc += @NAME@_inner_step(&s, r[i], q[i], v[i]);
        t_inner[k] = (now() - t0) / (double)n;
        sink += acc;
    }
    printf("{\"outer\": [");
    for (k = 1; k <= reps; k++) printf("%s%.6e", k > 1 ? ", " : "", t_outer[k]);
    printf("], \"inner\": [");
    for (k = 1; k <= reps; k++) printf("%s%.6e", k > 1 ? ", " : "", t_inner[k]);
    printf("], \"sink_finite\": %d}\n", sink == sink);
    free(r); free(y); free(q); free(v); free(t_outer); free(t_inner);
    return 0;
}
"""


# =============================================================================== worker
def _worker(config: str, overrides: list[str], out: str) -> None:
    """One fresh process: import, then time ``generate()`` (prints one JSON line)."""
    t0 = time.perf_counter()
    import symdesign.codegen.generate as cg
    from symdesign import load_config
    from symdesign.symbolic import cache as derivation
    imported = time.perf_counter() - t0
    cfg = load_config(config, overrides)
    before = derivation.DERIVATIONS_RUN["count"]
    t0 = time.perf_counter()
    cg.generate(cfg, name="bench", out_dir=out)
    gen = time.perf_counter() - t0
    print(json.dumps({"import": imported, "generate": gen,
                      "derivations": derivation.DERIVATIONS_RUN["count"] - before}))


def _run(cmd: list[str], env: dict) -> tuple[float, str]:
    t0 = time.perf_counter()
    proc = subprocess.run(cmd, cwd=ROOT, env=env, capture_output=True, text=True, check=False)
    wall = time.perf_counter() - t0
    if proc.returncode != 0:
        raise RuntimeError(f"{' '.join(cmd)} failed:\n{proc.stdout}{proc.stderr}")
    return wall, proc.stdout


# =========================================================================== helpers
def _stats(samples: list[float]) -> dict:
    return {"n": len(samples), "median": statistics.median(samples), "min": min(samples),
            "max": max(samples), "samples": samples}


def _fmt_time(sec: float) -> str:
    if sec >= 1.0:
        return f"{sec:.3f} s "
    if sec >= 1e-3:
        return f"{sec * 1e3:.3f} ms"
    if sec >= 1e-6:
        return f"{sec * 1e6:.3f} us"
    return f"{sec * 1e9:.1f} ns"


def _import_module(path: Path, tag: str):
    spec = importlib.util.spec_from_file_location(f"_bench_{tag}_{path.stem}", path)
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def _per_call(loop, n: int, repeat: int) -> list[float]:
    """``loop()`` makes ``n`` calls; seconds per call for ``repeat`` runs (warm-up dropped)."""
    out = []
    for k in range(repeat + 1):
        t0 = time.perf_counter()
        loop()
        dt = (time.perf_counter() - t0) / n
        if k:
            out.append(dt)
    return out


def _gcc() -> str | None:
    return shutil.which("gcc") or shutil.which("cc")


def _state_len(header: Path, name: str) -> int:
    import re
    text = header.read_text()
    m = re.search(r"typedef struct \{([^}]*)\}\s*" + re.escape(name) + r"_state\s*;", text)
    return len(re.findall(r"\bdouble\s+\w+\s*;", m.group(1)))


class CtypesController:
    def __init__(self, lib: Path, name: str, nstate: int):
        import ctypes
        self.lib = ctypes.CDLL(str(lib))
        dp, d = ctypes.POINTER(ctypes.c_double), ctypes.c_double
        self.buf = (ctypes.c_double * nstate)()
        for sym, res, args in (("init", None, [dp]), ("reset", None, [dp]),
                               ("outer_step", d, [dp, d, d]), ("inner_step", d, [dp, d, d, d])):
            f = getattr(self.lib, f"{name}_{sym}")
            f.restype, f.argtypes = res, args
            setattr(self, "_" + sym, f)
        self._init(self.buf)

    def reset(self):
        self._reset(self.buf)


# ===================================================================== per-call costs
def bench_controller(label: str, folder: Path, name: str, cfg, n: int, repeat: int,
                     build: Path) -> dict:
    import numpy as np
    from scipy.signal import lfilter

    import symdesign

    d = symdesign.design(cfg)
    rng = np.random.default_rng(20261213)
    r = (2.0 * rng.uniform(-1, 1, n)).tolist()
    y = (2.0 * rng.uniform(-1, 1, n)).tolist()
    q = (1e-3 * rng.uniform(-1, 1, n)).tolist()
    v = (0.5 * rng.uniform(-1, 1, n)).tolist()
    ry = list(zip(r, y))
    cqv = list(zip(r, q, v))
    rows: dict[str, dict] = {}

    # --- no-op baseline: the Python loop and one Python call, doing nothing
    def noop2(a, b):
        return 0.0

    def noop3(a, b, c):
        return 0.0

    def loop_noop():
        f = noop2
        for a, b in ry:
            f(a, b)
    rows["Python loop + no-op call (baseline)"] = _stats(_per_call(loop_noop, n, repeat))

    # --- generated Python
    mod = _import_module(folder / f"{name}.py", "gen")
    ctrl = mod.Controller()

    def py_outer():
        f = ctrl.outer_step
        for a, b in ry:
            f(a, b)

    def py_inner():
        f = ctrl.inner_step
        for a, b, c in cqv:
            f(a, b, c)
    ctrl.reset()
    rows["Python outer_step"] = _stats(_per_call(py_outer, n, repeat))
    ctrl.reset()
    rows["Python inner_step"] = _stats(_per_call(py_inner, n, repeat))

    # --- the twin law (pure Python reference, for context)
    from symdesign.twin.design import numeric_design
    from symdesign.twin.law import twin_law
    tw = twin_law(cfg, numeric_design(cfg.with_gains(Pv=d.Pv, Pp=d.Pp)))

    def tw_outer():
        f = tw.outer_step
        for a, b in ry:
            f(a, b)

    def tw_inner():
        f = tw.inner_step
        for a, b, c in cqv:
            f(a, b, c)
    rows["twin law outer_step (reference)"] = _stats(_per_call(tw_outer, n, repeat))
    rows["twin law inner_step (reference)"] = _stats(_per_call(tw_inner, n, repeat))

    # --- lfilter, one sample at a time, zi carried
    N1 = np.asarray(d.N1 if d.N1 is not None else [1.0], dtype=float)
    N2 = np.asarray(d.N2 if d.N2 is not None else [0.0], dtype=float)
    Dc = np.asarray(d.Dc if d.Dc is not None else [1.0], dtype=float)
    nz = max(len(Dc), len(N1), len(N2)) - 1
    r1 = [np.array([a]) for a in r]
    y1 = [np.array([b]) for b in y]
    pairs = list(zip(r1, y1))

    def lf_two():
        z1, z2 = np.zeros(nz), np.zeros(nz)
        out = []
        for a, b in pairs:
            c1, z1 = lfilter(N1, Dc, a, zi=z1)
            c2, z2 = lfilter(N2, Dc, b, zi=z2)
            out.append(c1[0] - c2[0])
        return out

    def lf_one():
        z = np.zeros(max(len(Dc), len(N2)) - 1)
        for b in y1:
            _, z = lfilter(N2, Dc, b, zi=z)
    rows["lfilter x2 per sample (same outer law)"] = _stats(_per_call(lf_two, n, repeat))
    rows["lfilter x1 per sample (N2/Dc on y only)"] = _stats(_per_call(lf_one, n, repeat))

    # sanity (untimed): lfilter's outer law equals the generated controller's (no limits)
    sanity = None
    if cfg.limits.c_max is None:
        m = min(n, 2000)
        ctrl.reset()
        gen_c = np.array([ctrl.outer_step(a, b) for a, b in ry[:m]])
        z1, z2, lf_c = np.zeros(nz), np.zeros(nz), []
        for a, b in pairs[:m]:
            c1, z1 = lfilter(N1, Dc, a, zi=z1)
            c2, z2 = lfilter(N2, Dc, b, zi=z2)
            lf_c.append(c1[0] - c2[0])
        sanity = float(np.max(np.abs(gen_c - np.array(lf_c)) / np.maximum(1, np.abs(gen_c))))

    # --- C: ctypes and C loop
    gcc = _gcc()
    c_info = None
    if gcc:
        nstate = _state_len(folder / f"{name}.h", name)
        lib = build / f"lib{name}.so"
        subprocess.run([gcc, *CFLAGS, "-O2", "-shared", "-fPIC", "-I", str(folder), "-o",
                        str(lib), str(folder / f"{name}.c")], check=True)
        cc = CtypesController(lib, name, nstate)

        def ct_outer():
            f, s = cc._outer_step, cc.buf
            for a, b in ry:
                f(s, a, b)

        def ct_inner():
            f, s = cc._inner_step, cc.buf
            for a, b, c in cqv:
                f(s, a, b, c)
        cc.reset()
        rows["ctypes outer_step"] = _stats(_per_call(ct_outer, n, repeat))
        cc.reset()
        rows["ctypes inner_step"] = _stats(_per_call(ct_inner, n, repeat))

        drv = build / f"driver_{name}.c"
        drv.write_text(C_DRIVER.replace("@NAME@", name))
        exe = build / f"driver_{name}"
        subprocess.run([gcc, *CFLAGS, "-O2", "-I", str(folder), "-o", str(exe), str(drv),
                        str(folder / f"{name}.c")], check=True)
        c_n = max(n * 20, 200000)
        res = subprocess.run([str(exe), str(c_n), str(repeat)], check=True,
                             capture_output=True, text=True)
        c_info = json.loads(res.stdout)
        rows["C loop outer_step (gcc -O2)"] = _stats(c_info["outer"])
        rows["C loop inner_step (gcc -O2)"] = _stats(c_info["inner"])
        c_info["n"] = c_n

    ratio = cfg.design.inner_ratio
    per_T = {}
    for lang, o, i in (("Python", "Python outer_step", "Python inner_step"),
                       ("ctypes", "ctypes outer_step", "ctypes inner_step"),
                       ("C loop", "C loop outer_step (gcc -O2)", "C loop inner_step (gcc -O2)")):
        if o in rows:
            per_T[lang] = rows[o]["median"] + ratio * rows[i]["median"]
    return {"label": label, "name": name, "rows": rows, "inner_ratio": ratio,
            "per_T": per_T, "lfilter_sanity": sanity, "c_loop_calls": c_info and c_info["n"],
            "orders": {"N1": len(N1), "N2": len(N2), "Dc": len(Dc)}}


# ===================================================================== regeneration
def bench_regeneration(repeat: int, cold_repeat: int, env: dict) -> dict:
    import symdesign.codegen.generate as cg
    from symdesign import load_config
    from symdesign.symbolic import cache as derivation
    out: dict[str, dict] = {}
    for loop, config in REGEN:
        path = EXAMPLES / config
        base = load_config(path)
        J0 = base.plant.J
        res: dict[str, object] = {}
        with tempfile.TemporaryDirectory(prefix="symdesign-bench-regen-") as tmp:
            cg.generate(base, name="bench", out_dir=tmp)        # warm-up, same structure
            count = derivation.DERIVATIONS_RUN["count"]
            warm = []
            for k in range(repeat + 1):
                cfg = load_config(path, [f"plant.J={J0 * (1 + 0.001 * (k + 1))!r}"])
                t0 = time.perf_counter()
                cg.generate(cfg, name="bench", out_dir=tmp)
                if k:
                    warm.append(time.perf_counter() - t0)
            res["warm"] = _stats(warm)
            res["warm_derivations"] = derivation.DERIVATIONS_RUN["count"] - count

            # fresh processes: disk cache warm / cold (empty cache folder)
            disk, disk_cli, cold, cold_wall, derivs = [], [], [], [], {"disk": 0, "cold": 0}
            for k in range(cold_repeat + 1):
                cache = tempfile.mkdtemp(prefix="symdesign-bench-cache-")
                try:
                    e = dict(env, SYMDESIGN_CACHE_DIR=cache)
                    worker = [sys.executable, str(Path(__file__).resolve()), "--worker",
                              str(path), tmp, f"plant.J={J0 * (1.5 + 0.01 * k)!r}"]
                    wall_c, so = _run(worker, e)                 # cold: runs SymPy
                    c = json.loads(so.strip().splitlines()[-1])
                    worker[-1] = f"plant.J={J0 * (1.7 + 0.01 * k)!r}"
                    _, so = _run(worker, e)                      # disk cache warm now
                    dd = json.loads(so.strip().splitlines()[-1])
                    cli = [sys.executable, "-m", "symdesign", "generate", str(path), "--set",
                           f"plant.J={J0 * (1.9 + 0.01 * k)!r}", "--out", tmp, "--name", "bench"]
                    wall_cli, _ = _run(cli, e)
                finally:
                    shutil.rmtree(cache, ignore_errors=True)
                if k:
                    cold.append(c["generate"])
                    cold_wall.append(wall_c)
                    disk.append(dd["generate"])
                    disk_cli.append(wall_cli)
                    derivs["cold"] += c["derivations"]
                    derivs["disk"] += dd["derivations"]
            res["cold"] = _stats(cold)
            res["cold_process"] = _stats(cold_wall)
            res["disk"] = _stats(disk)
            res["disk_cli"] = _stats(disk_cli)
            res["derivations"] = derivs
        out[loop] = res
    return out


# ============================================================================ report
def machine_info() -> dict:
    import numpy
    import scipy
    import sympy
    cpu = cpu_model()
    gcc = _gcc()
    gcc_v = "none"
    if gcc:
        gcc_v = subprocess.run([gcc, "--version"], capture_output=True, text=True,
                               check=False).stdout.splitlines()[0]
    return {"python": platform.python_version(), "numpy": numpy.__version__,
            "scipy": scipy.__version__, "sympy": sympy.__version__, "gcc": gcc_v,
            "platform": platform.platform(), "cpu": cpu, "nproc": os.cpu_count()}


def _loadavg() -> str:
    try:
        return " ".join(f"{x:.2f}" for x in os.getloadavg())
    except (AttributeError, OSError):
        return "unknown"


def report(results: dict, args, argv: list[str]) -> str:
    m = results["machine"]
    lines = ["symdesign benchmark: generated controllers per call, and regeneration",
             f"date: {results['date']}",
             "command: " + " ".join([".venv/bin/python", "benchmarks/bench_codegen.py", *argv]),
             (f"machine: Python {m['python']}, numpy {m['numpy']}, scipy {m['scipy']}, "
              f"sympy {m['sympy']}; {m['gcc']}"),
             f"         {m['platform']}; CPU: {m['cpu']}; nproc {m['nproc']}",
             (f"per-call rows: {args.repeat} repetitions of {args.n} calls (C loop: "
              f"{results['controllers'][0]['c_loop_calls']} calls), medians; one warm-up "
              "excluded"),
             f"load average before / after: {results['load_before']} / {results['load_after']}",
             "NOTE: wall times; compare ratios, not absolute times.", ""]
    head = (f"{'operation':<44} {'median':>10} {'min':>10} {'max':>10} {'row/lfilter':>12} "
            f"{'lfilter/row':>12}")
    for c in results["controllers"]:
        o = c["orders"]
        lines.append(f"== {c['label']} ({c['name']}; N1, N2, Dc of length {o['N1']}, "
                     f"{o['N2']}, {o['Dc']}; {c['inner_ratio']} inner steps per T) ==")
        lines.append(head)
        base = c["rows"]["lfilter x2 per sample (same outer law)"]["median"]
        for key, row in c["rows"].items():
            lines.append(f"{key:<44} {_fmt_time(row['median']):>10} {_fmt_time(row['min']):>10} "
                         f"{_fmt_time(row['max']):>10} {row['median'] / base:>12.3g} "
                         f"{base / row['median']:>12.3g}")
        lines.append(f"one outer sample T = outer_step + {c['inner_ratio']} x inner_step "
                     "(sum of medians):")
        for lang, t in c["per_T"].items():
            lines.append(f"  {lang:<10} {_fmt_time(t):>10}   ({t / base:.3g} x one 'lfilter x2' "
                         "sample, which computes the outer law only)")
        ratios = []
        rows = c["rows"]
        for a, b in (("lfilter x2 per sample (same outer law)", "Python outer_step"),
                     ("lfilter x2 per sample (same outer law)", "ctypes outer_step"),
                     ("lfilter x2 per sample (same outer law)", "C loop outer_step (gcc -O2)"),
                     ("ctypes outer_step", "Python outer_step"),
                     ("ctypes inner_step", "Python inner_step"),
                     ("Python outer_step", "C loop outer_step (gcc -O2)"),
                     ("Python inner_step", "C loop inner_step (gcc -O2)")):
            if a in rows and b in rows:
                ratios.append(f"  {a} / {b}: {rows[a]['median'] / rows[b]['median']:.3g}")
        lines.append("ratios (medians):")
        lines += ratios
        if c["lfilter_sanity"] is not None:
            lines.append(f"  sanity (untimed): lfilter's c vs the generated outer_step, max rel. "
                         f"difference {c['lfilter_sanity']:.1e}")
        lines.append("")
    lines.append("== regeneration after a parameter change (plant.J moved each time) ==")
    lines.append(f"{'operation':<62} {'n':>3} {'median':>10} {'min':>10} {'max':>10}")
    for loop, r in results["regeneration"].items():
        lines.append(f"-- {loop} loop (examples/{dict(REGEN)[loop]})")
        for key, label in (("warm", "generate() [closed forms in memory, this process]"),
                           ("disk", "generate() [fresh process, disk cache warm]"),
                           ("disk_cli", "'symdesign generate' whole process [disk warm]"),
                           ("cold", "generate() [fresh process, empty cache: SymPy]"),
                           ("cold_process", "  the same cold process, start to exit")):
            s = r[key]
            lines.append(f"{label:<62} {s['n']:>3} {_fmt_time(s['median']):>10} "
                         f"{_fmt_time(s['min']):>10} {_fmt_time(s['max']):>10}")
        lines.append(f"  cold / warm generate(): {r['cold']['median'] / r['warm']['median']:.3g}"
                     f"   cold / disk-warm generate(): {r['cold']['median'] / r['disk']['median']:.3g}")
        lines.append(f"  SymPy derivations run: warm {r['warm_derivations']} (expect 0), "
                     f"disk-warm {r['derivations']['disk']} (expect 0), cold "
                     f"{r['derivations']['cold']} (expect {r['cold']['n']})")
    lines.append("")
    lines.append("'row/lfilter' = row median / median of 'lfilter x2 per sample' (two "
                 "scipy.signal.lfilter calls per sample, N1/Dc on r and N2/Dc on y, zi carried); "
                 "'lfilter/row' is its inverse (how many times faster than lfilter).")
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    argv = sys.argv[1:] if argv is None else argv
    if argv[:1] == ["--worker"]:
        _worker(argv[1], argv[3:], argv[2])
        return 0
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--n", type=int, default=20000, help="calls per repetition (default 20000)")
    p.add_argument("--repeat", type=int, default=7, help="repetitions (default 7)")
    p.add_argument("--cold-repeat", type=int, default=3,
                   help="fresh-process repetitions for regeneration (default 3)")
    p.add_argument("--blas-threads", type=int, default=1,
                   help="pin OPENBLAS/OMP/MKL threads (default 1; 0 leaves the environment)")
    p.add_argument("--json", default=None, help="also write raw results as JSON")
    args = p.parse_args(argv)
    env = dict(os.environ)
    if args.blas_threads > 0:
        for var in BLAS_VARS:
            env[var] = os.environ[var] = str(args.blas_threads)

    import symdesign.codegen.generate as cg
    from symdesign import load_config
    results = {"date": _dt.datetime.now(_dt.UTC).replace(microsecond=0).isoformat(),
               "machine": machine_info(), "load_before": _loadavg(), "controllers": []}
    with tempfile.TemporaryDirectory(prefix="symdesign-bench-codegen-") as tmp:
        tmp = Path(tmp)
        build = tmp / "build"
        build.mkdir()
        for label, name, config, sets in CONTROLLERS:
            cfg = load_config(EXAMPLES / config, sets)
            if name is None:
                name = "bench_limited"
                cg.generate(cfg, name=name, out_dir=tmp)
                folder = tmp
            else:
                folder = GENERATED
            print(f"timing {label} ...", file=sys.stderr)
            results["controllers"].append(
                bench_controller(label, folder, name, cfg, args.n, args.repeat, build))
    print("timing regeneration ...", file=sys.stderr)
    results["regeneration"] = bench_regeneration(args.repeat, args.cold_repeat, env)
    results["load_after"] = _loadavg()
    print(report(results, args, argv))
    if args.json:
        Path(args.json).write_text(json.dumps(results, indent=1, default=float))
        print(f"\nwrote {args.json}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
