"""Benchmark: how fast the everyday commands answer (whole processes, start-up included).

Run from the repository root::

    .venv/bin/python benchmarks/bench_startup.py [--repeat N] [--json FILE]

Side by side, in one run, the wall time of each whole process (a fresh
``subprocess.run`` per measurement, from start to exit):

* ``python -c pass`` -- the interpreter alone;
* ``python -c "import numpy, jinja2"`` -- the two libraries a regeneration needs;
* ``symdesign --help``;
* ``symdesign generate examples/position_settling.toml --set plant.J=0.0031 --out TMP``
  with the derivation cache warm (a new number, the same structure);
* ``python -c "import symdesign"``.

The commands are interleaved (one of each per round, ``--repeat`` rounds after one
warm-up round), and each row is the median (min, max) of its rounds.  The targets
printed beside the ratios: a warm ``generate`` within 2x ``import numpy, jinja2``, and
``--help`` within 1.5x ``python -c pass`` + 0.1 s.  The derivation cache is a fresh
temporary folder (``SYMDESIGN_CACHE_DIR``), warmed once before timing (that cold run's
time is printed too) and deleted afterwards; so is the output folder.  An untimed run
of the same ``generate`` lists which heavy modules (SymPy, scipy, python-control,
matplotlib, dask, pandas) it loaded: expect none.  Nothing is asserted about times.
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
CONFIG = "examples/position_settling.toml"
CHANGE = "plant.J=0.0031"
HEAVY = ("sympy", "scipy", "scipy.signal", "control", "matplotlib", "dask", "pandas")


def _symdesign_cmd() -> list[str]:
    """The console script next to this interpreter, else ``python -m symdesign``."""
    script = Path(sys.executable).with_name("symdesign")
    return [str(script)] if script.is_file() else [sys.executable, "-m", "symdesign"]


def _commands(out: str) -> dict[str, list[str]]:
    py, sd = sys.executable, _symdesign_cmd()
    return {
        "python -c pass": [py, "-c", "pass"],
        "python -c 'import numpy, jinja2'": [py, "-c", "import numpy, jinja2"],
        "symdesign --help": [*sd, "--help"],
        "symdesign generate (warm cache)": [*sd, "generate", CONFIG, "--set", CHANGE, "--out", out],
        "python -c 'import symdesign'": [py, "-c", "import symdesign"],
    }


def _run(cmd: list[str], env: dict[str, str]) -> float:
    t0 = time.perf_counter()
    res = subprocess.run(cmd, cwd=ROOT, env=env, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE,
                         text=True, check=False)
    dt = time.perf_counter() - t0
    if res.returncode != 0:
        raise SystemExit(f"{' '.join(cmd)} failed ({res.returncode}): {res.stderr.strip()}")
    return dt


def _heavy_modules_of_generate(out: str, env: dict[str, str]) -> list[str]:
    code = ("import sys; from symdesign.cli import main; "
            f"status = main(['generate', {CONFIG!r}, '--set', {CHANGE!r}, '--out', {out!r}]); "
            f"print(sorted(m for m in {HEAVY!r} if m in sys.modules)); sys.exit(status)")
    res = subprocess.run([sys.executable, "-c", code], cwd=ROOT, env=env, capture_output=True,
                         text=True, check=True)
    return json.loads(res.stdout.strip().splitlines()[-1].replace("'", '"'))


def _fmt(t: float) -> str:
    return f"{t * 1e3:8.1f} ms"


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=15, help="timed rounds (default 15)")
    ap.add_argument("--json", metavar="FILE", help="also write the raw samples and the summary as JSON")
    args = ap.parse_args(argv)
    cache, out = tempfile.mkdtemp(prefix="symdesign-bench-cache-"), tempfile.mkdtemp(prefix="symdesign-out-")
    env = dict(os.environ, SYMDESIGN_CACHE_DIR=cache)
    try:
        cmds = _commands(out)
        print("warming the derivation cache (cold generate) ...", file=sys.stderr)
        cold = _run([*_symdesign_cmd(), "generate", CONFIG, "--out", out], env)
        heavy = _heavy_modules_of_generate(out, env)
        samples: dict[str, list[float]] = {k: [] for k in cmds}
        for r in range(args.repeat + 1):
            print(f"round {r}/{args.repeat}", file=sys.stderr)
            for label, cmd in cmds.items():
                t = _run(cmd, env)
                if r > 0:                         # round 0 is the warm-up
                    samples[label].append(t)
    finally:
        shutil.rmtree(cache, ignore_errors=True)
        shutil.rmtree(out, ignore_errors=True)
    med = {k: statistics.median(v) for k, v in samples.items()}
    load = os.getloadavg() if hasattr(os, "getloadavg") else None
    print(f"symdesign start-up, {_dt.date.today().isoformat()}: Python {platform.python_version()}, "
          f"{cpu_model()}, {os.cpu_count()} CPUs"
          + (f", load average {load[0]:.2f} {load[1]:.2f} {load[2]:.2f}" if load else "")
          + f", PYTHONDONTWRITEBYTECODE={os.environ.get('PYTHONDONTWRITEBYTECODE', '')!r}")
    print(f"whole-process wall time, median (min, max) of {args.repeat} fresh processes each")
    print()
    width = max(len(k) for k in samples)
    for label, v in samples.items():
        print(f"{label:<{width}}  {_fmt(med[label])}  ({_fmt(min(v)).strip()}, {_fmt(max(v)).strip()})")
    print()
    gen, np_j = med["symdesign generate (warm cache)"], med["python -c 'import numpy, jinja2'"]
    hlp, bare = med["symdesign --help"], med["python -c pass"]
    help_target = 1.5 * bare + 0.1
    rows = [("warm generate / import numpy, jinja2", gen / np_j, "(target <= 2)"),
            ("--help / (1.5 x python -c pass + 0.1 s)", hlp / help_target,
             f"(target <= 1: {_fmt(hlp).strip()} vs {_fmt(help_target).strip()})"),
            ("import symdesign / python -c pass", med["python -c 'import symdesign'"] / bare, "")]
    for label, ratio, note in rows:
        print(f"{label:<{len(rows[1][0])}}  {ratio:5.2f}  {note}".rstrip())
    print(f"cold generate (one SymPy derivation, warms the cache): {cold:.2f} s")
    print(f"heavy modules the warm generate loaded: {', '.join(heavy) if heavy else 'none'} "
          f"(checked: {', '.join(HEAVY)})")
    if args.json:
        Path(args.json).write_text(json.dumps({
            "samples": samples, "median": med, "cold_generate": cold, "heavy_modules": heavy,
            "python": platform.python_version(), "cpu": cpu_model(), "cpus": os.cpu_count(),
            "load": load}, indent=2))
    return 0


if __name__ == "__main__":
    sys.exit(main())
