"""Measure the PID baselines against the four cases on 3 sin(2t) (README "PID baselines").

Run:  .venv/bin/python examples/pid_baselines.py

True Coulomb plant with stick-slip, no disturbance, 2 s.  The four cases run the
generated controllers with the continuous inner loop; pid and pid_ff run at the
inner rate Ti on the force u.  Besides the metrics of `symdesign compare`, prints the
largest |e| within +-0.1 s of the reversals of the plant's *velocity*: the zero
crossings of r in the velocity loop (where `reversal_error`, which looks at
reversals of r itself, does not look), the reversals of r in the position loop.
"""
import math

import numpy as np

from symdesign import load_config
from symdesign.cases import CASES, case_config
from symdesign.metrics import metrics
from symdesign.pid import pid_controller
from symdesign.runtime import generated_controller
from symdesign.simulator import Scenario, simulate


def velocity_reversal_error(tr, loop, window=0.1):
    times = np.arange(1, 8) * math.pi / 2          # 3 sin(2t): zeros at k pi/2 ...
    if loop == "position":
        times = times - math.pi / 4                # ... its slope's zeros at pi/4 + k pi/2
    e, t = np.abs(tr.r - tr.y), tr.t
    inside = [e[(t >= x - window) & (t <= x + window)] for x in times if 0 < x < t[-1]]
    return max(float(v.max()) for v in inside if v.size)


sc = Scenario(duration=2.0)
for example in ("velocity_settling", "position_settling"):
    base = load_config(f"examples/{example}.toml", ["reference.kind=sine", "reference.amplitude=3"])
    runs = {f"case {c}": simulate(case_config(base, c), generated_controller(case_config(base, c)), sc)
            for c in CASES}
    for kind in ("pid", "pid_ff"):
        runs[kind] = simulate(base, pid_controller(base, kind), Scenario(duration=2.0, inner="digital"))
    print(f"{base.design.loop} loop, 3 sin(2t), 2 s")
    print(f"  {'run':<8} {'reversal_error':>15} {'e at v reversals':>17} {'iae':>9} {'stick_time':>11} "
          f"{'peak_force':>11}")
    for name, tr in runs.items():
        m = metrics(tr, reference_kind="sine")
        print(f"  {name:<8} {m['reversal_error']:>15.4g} {velocity_reversal_error(tr, base.design.loop):>17.4g} "
              f"{m['iae']:>9.4g} {m['stick_time']:>11.4g} {m['peak_force']:>11.4g}")
