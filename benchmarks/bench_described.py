"""Benchmark: the exact simulator on a two-mass true plant against an event-located
``solve_ivp`` reference: agreement and wall time, side by side.

Run from the repository root::

    .venv/bin/python benchmarks/bench_described.py [--duration S]

What is measured (see benchmarks/README.md): the generated ``pos_case1`` controller (a
rigid design) on ``[true_plant] structure = "two_mass"`` (``J_l = 0.0069``, ``k = 40``,
``c = 0.01``, ``Fv_l = 0``), for each inner loop and disturbance:

* agreement: the largest absolute difference over the samples of ``y, u, q, v, q_l,
  v_l`` between ``symdesign.sim.exact.simulate`` and the reference of
  ``tests/sim/two_mass_reference.py`` (DOP853, rtol 1e-11, the equations written by
  hand, sticking by terminal events), and the largest difference of the event times;
* the stiff limit: the largest difference of the sampled output from the rigid axis of
  inertia ``J + J_l`` (the continuous inner loop, no disturbance) at ``k = 1e4, 1e5,
  1e6`` with ``c = 0.6 sqrt(k J_l)`` (a damping ratio of 0.3);
* speed: the wall time (``time.perf_counter``, best of 3) of each, and their ratio.
  The simulator's first run in a process also derives the plant's matrices from its
  description (SymPy); it is timed apart as ``first``.

Nothing asserts anything; numbers vary by machine and load.
"""

from __future__ import annotations

import argparse
import math
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "tests" / "sim"))

from two_mass_reference import reference_run  # noqa: E402

from symdesign.config import config_from_dict, load_config  # noqa: E402
from symdesign.sim.exact import Scenario, simulate  # noqa: E402
from symdesign.sim.loader import load_module  # noqa: E402
from symdesign.sim.scenario import reference_function  # noqa: E402

TWO_MASS = {"structure": "two_mass", "J_l": 0.0069, "k": 40.0, "c": 0.01, "Fv_l": 0.0}


def best(f, n=3):
    out, times = None, []
    for _ in range(n):
        t0 = time.perf_counter()
        out = f()
        times.append(time.perf_counter() - t0)
    return out, min(times)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--duration", type=float, default=0.3)
    args = ap.parse_args()
    data = load_config(ROOT / "examples/position_settling.toml").to_dict()
    data["true_plant"] = TWO_MASS
    cfg = config_from_dict(data)
    mod = load_module(ROOT / "generated/pos_case1.py")
    p = cfg.simulated_plant.parameters
    t0 = time.perf_counter()
    simulate(cfg, mod.Controller(), Scenario(duration=args.duration))
    print(f"first run (with the description's matrices): {time.perf_counter() - t0:.3f} s")
    print(f"{'inner':<11}{'dist':<6}{'events':>7}{'max |diff|':>12}{'event dt':>10}"
          f"{'exact s':>9}{'ivp s':>8}{'ivp/exact':>10}")
    ctl = mod.Controller()
    for inner in ("continuous", "digital"):
        for dist in ("none", "step", "sine"):
            sc = Scenario(duration=args.duration, inner=inner, disturbance=dist)
            tr, t_exact = best(lambda sc=sc: simulate(cfg, mod.Controller(), sc))
            (ref, ev), t_ivp = best(lambda inner=inner, dist=dist: reference_run(
                p, mod.Controller(), loop="position", T=ctl.T, ratio=ctl.inner_ratio,
                duration=args.duration, inner=inner, disturbance=dist,
                r_of=reference_function(cfg), K=ctl.K, Pv=ctl.Pv, Pp=ctl.Pp, fb=("v", "q")), 1)
            S = np.column_stack([tr.yk, tr.uk, tr.qk, tr.vk, tr.statesk["q_l"], tr.statesk["v_l"]])
            same = [e[1:] for e in tr.events] == [e[1:] for e in ev]
            dt = max((abs(a[0] - b[0]) for a, b in zip(tr.events, ev)), default=0.0)
            print(f"{inner:<11}{dist:<6}{len(tr.events):>6}{'' if same else '!'} "
                  f"{float(np.abs(S - ref).max()):>11.2e}{dt:>10.1e}{t_exact:>9.3f}{t_ivp:>8.2f}"
                  f"{t_ivp / t_exact:>10.1f}")
    data["true_plant"] = {"J": cfg.plant.J + TWO_MASS["J_l"]}
    rigid = simulate(config_from_dict(data), mod.Controller(), Scenario(duration=args.duration))
    print(f"{'k':>8}{'max |y - y_rigid(J + J_l)|':>30}")
    for k in (1e4, 1e5, 1e6):
        data["true_plant"] = {**TWO_MASS, "k": k, "c": 0.6 * math.sqrt(k * TWO_MASS["J_l"])}
        tr = simulate(config_from_dict(data), mod.Controller(), Scenario(duration=args.duration))
        print(f"{k:>8.0e}{float(np.abs(tr.yk - rigid.yk).max()):>30.2e}")


if __name__ == "__main__":
    main()
