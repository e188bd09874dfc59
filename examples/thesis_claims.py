"""Measure the thesis's chapter-3 claims (DESIGN.md section 7) with the simulator.

Run:  .venv/bin/python examples/thesis_claims.py

Velocity loop, true Coulomb friction with stick-slip, continuous inner loop, the
generated outer controllers of the four cases; prints the 2 % settling time and
overshoot of the unit step without and with the step disturbance (d = -1), and the
lag of the pole-placement cases behind 3 sin(2t) (least-squares phase over 1-4 s).
"""
import numpy as np

from symdesign import load_config
from symdesign.cases import CASES, case_config
from symdesign.metrics import metrics
from symdesign.runtime import generated_controller
from symdesign.simulator import Scenario, simulate

base = load_config("examples/velocity_settling.toml")
for dist in ("none", "step"):
    row = []
    for c in CASES:
        cfg = case_config(base, c)
        tr = simulate(cfg, generated_controller(cfg), Scenario(duration=0.5, disturbance=dist))
        m = metrics(tr, reference_kind="step")
        row.append(f"case {c}: ts={m['settling_time']:.4f} s PO={m['overshoot']:.1f}%")
    print("velocity step, disturbance", dist, "|", "; ".join(row))
sine = load_config("examples/velocity_settling.toml", ["reference.kind=sine", "reference.amplitude=3.0"])
for c in (1, 2):
    cfg = case_config(sine, c)
    tr = simulate(cfg, generated_controller(cfg), Scenario(duration=4.0))
    # lag: least-squares fit of y(t) = a sin(2t) + b cos(2t) over t in [1, 4]
    m = tr.t >= 1.0
    X = np.c_[np.sin(2 * tr.t[m]), np.cos(2 * tr.t[m])]
    a, b = np.linalg.lstsq(X, tr.y[m], rcond=None)[0]
    lag = -np.arctan2(b, a) / 2.0
    mm = metrics(tr, reference_kind="sine")
    print(f"sine 3 sin(2t), case {c}: lag {lag:.4f} s, amplitude {np.hypot(a, b):.4f}, "
          f"reversal error {mm['reversal_error']:.4f}")
