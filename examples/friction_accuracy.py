"""Measure the dynamic-friction simulator (docs/simulation.md, "Dynamic friction models").

Run:  .venv/bin/python examples/friction_accuracy.py

1. Stribeck with Fs = Fc against the exact Coulomb simulator, over both loops, both
   inner loops and the three disturbances (step and 3 sin(2t) references, case 3):
   the largest sampled difference of y, c, u relative to its peak, and the run times
   of the two simulators measured side by side.
2. LuGre (Fs = Fc, critically damped bristles sigma1 = 2 sqrt(sigma0 J)) and Dahl
   against the Coulomb plant as sigma0 grows (velocity loop, case 3, unit step,
   0.3 s): the largest sampled difference of v relative to its peak.
3. The velocity loop's four cases on the thesis plant and on a LuGre plant with
   static friction (examples/velocity_lugre.toml): 2 % settling time and overshoot.
"""
import math
import time
from dataclasses import replace

import numpy as np

from symdesign import load_config
from symdesign.sim.exact import DISTURBANCES, Scenario, simulate
from symdesign.sim.loader import generated_controller
from symdesign.sim.metrics import metrics
from symdesign.studies.cases import CASES, case_config
from symdesign.verify.validate import trajectory_difference


def run(cfg, sc):
    ctl = generated_controller(cfg)
    t0 = time.perf_counter()
    tr = simulate(cfg, ctl, sc)
    return tr, time.perf_counter() - t0


print("1. Stribeck (Fs = Fc) against the exact Coulomb simulator, 1 s")
worst, t_exact, t_ode = 0.0, 0.0, 0.0
for example in ("velocity_settling", "position_settling"):
    for ref in ([], ["reference.kind=sine", "reference.amplitude=3.0"]):
        coulomb = load_config(f"examples/{example}.toml", ["design.friction=omit", *ref])
        stribeck = replace(coulomb, plant=replace(coulomb.plant, model="stribeck", Fs=coulomb.plant.Fc,
                                                  vs=0.01))
        for inner in ("continuous", "digital"):
            for dist in DISTURBANCES:
                sc = Scenario(duration=1.0, inner=inner, disturbance=dist)
                a, ta = run(coulomb, sc)
                b, tb = run(stribeck, sc)
                diff = trajectory_difference(b, a)
                worst, t_exact, t_ode = max(worst, diff), t_exact + ta, t_ode + tb
                print(f"  {example:<18} {'sine' if ref else 'step':<5} {inner:<10} {dist:<5} "
                      f"difference {diff:.2e}   exact {ta:.2f} s  solve_ivp {tb:.2f} s")
print(f"  largest difference {worst:.2e}; total time exact {t_exact:.1f} s, solve_ivp {t_ode:.1f} s "
      f"(ratio {t_ode / t_exact:.1f})")

print("2. LuGre and Dahl against Coulomb + viscous as sigma0 grows (Fs = Fc)")
base = load_config("examples/velocity_settling.toml", ["design.friction=omit"])
sc = Scenario(duration=0.3)
exact, _ = run(base, sc)
J = base.plant.J
for sigma0 in (1e3, 1e4, 1e5, 1e6):
    row = []
    for model in ("lugre", "dahl"):
        extra = ({"Fs": base.plant.Fc, "vs": 0.01, "sigma1": 2 * math.sqrt(sigma0 * J)}
                 if model == "lugre" else {})
        cfg = replace(base, plant=replace(base.plant, model=model, sigma0=sigma0, **extra))
        tr, el = run(cfg, sc)
        d = float(np.max(np.abs(tr.yk - exact.yk)) / np.max(np.abs(exact.yk)))
        row.append(f"{model} {d:.2e} ({el:.2f} s)")
    print(f"  sigma0 = {sigma0:8.0e}: " + "   ".join(row))

print("3. Velocity loop, unit step: thesis plant against LuGre with Fs = 0.35, vs = 0.01")
for path in ("examples/velocity_settling.toml", "examples/velocity_lugre.toml"):
    cfg0 = load_config(path)
    row = []
    for c in CASES:
        cfg = case_config(cfg0, c)
        tr, _ = run(cfg, Scenario(duration=0.5))
        m = metrics(tr, reference_kind="step")
        row.append(f"case {c}: ts={m['settling_time']:.4f} s PO={m['overshoot']:.1f}%")
    print(f"  {cfg0.plant.model:<8} " + "; ".join(row))
