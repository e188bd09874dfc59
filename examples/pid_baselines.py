"""Measure the PID baselines against the four cases on 3 sin(2t) (docs/baselines.md).

Run:  .venv/bin/python examples/pid_baselines.py

True Coulomb plant with stick-slip, no disturbance, 2 s.  The four cases run the
generated controllers with the continuous inner loop; pid and pid_ff run at the
inner rate Ti on the force u.  `reversal_error` is the largest |e| within +-0.1 s of
the velocity reversals of the reference motion: the zero crossings of r in the velocity
loop, the reversals of r in the position loop.
"""
from symdesign import load_config
from symdesign.designs.pid import pid_controller
from symdesign.sim.exact import Scenario, simulate
from symdesign.sim.loader import generated_controller
from symdesign.sim.metrics import metrics
from symdesign.studies.cases import CASES, case_config

sc = Scenario(duration=2.0)
for example in ("velocity_settling", "position_settling"):
    base = load_config(f"examples/{example}.toml", ["reference.kind=sine", "reference.amplitude=3"])
    runs = {f"case {c}": simulate(case_config(base, c), generated_controller(case_config(base, c)), sc)
            for c in CASES}
    for kind in ("pid", "pid_ff"):
        runs[kind] = simulate(base, pid_controller(base, kind), Scenario(duration=2.0, inner="digital"))
    print(f"{base.design.loop} loop, 3 sin(2t), 2 s")
    print(f"  {'run':<8} {'reversal_error':>15} {'iae':>9} {'stick_time':>11} {'peak_force':>11}")
    for name, tr in runs.items():
        m = metrics(tr, reference_kind="sine")
        print(f"  {name:<8} {m['reversal_error']:>15.4g} {m['iae']:>9.4g} {m['stick_time']:>11.4g} "
              f"{m['peak_force']:>11.4g}")
