"""Direct vs delta form in float32: pole displacement and tracking against the double design.

For the thesis's deadbeat examples and fast position loops, generates each controller in
``double``/``direct`` (the design as today), ``float``/``direct`` and ``float``/``delta``,
and prints, per variant:

- the quantization report's largest closed-loop pole displacement and largest |z|
  (:mod:`symdesign.codegen.quantization`, the coefficients as stored);
- the simulated tracking error (true Coulomb plant, the generated digital inner loop,
  1 s): the largest |y_k - y_double,k| at the outer samples against the double design's run, and the RMS of
  ``r - y`` of the variant itself;
- the largest |c - c_double| of the outer commands.

Run from the repository root (docs/embedded.md quotes its output)::

    .venv/bin/python examples/float32_study.py
"""

from __future__ import annotations

import warnings

import numpy as np

from symdesign.codegen.generate import QuantizationWarning
from symdesign.codegen.quantization import quantization_report
from symdesign.codegen.spec import controller_spec
from symdesign.config import load_config
from symdesign.designs.evaluate import design
from symdesign.sim.exact import simulate
from symdesign.sim.loader import generated_controller
from symdesign.sim.scenario import Scenario

CASES = {
    "vel case 3 (T = 10 ms)": ("examples/velocity_settling.toml", ["design.friction=omit"]),
    "vel case 4 (T = 10 ms)": ("examples/velocity_settling.toml", []),
    "pos case 3 (T = 10 ms)": ("examples/position_settling.toml", ["design.friction=omit"]),
    "pos case 4 (T = 10 ms)": ("examples/position_settling.toml", []),
    "pos 1 kHz (Ts = 0.1 s)": ("examples/position_settling.toml",
                               ["design.friction=omit", "design.sample_time=0.001", "design.settling_time=0.1"]),
}
VARIANTS = (("double", "direct"), ("float", "direct"), ("float", "delta"))


def run(path: str, sets: list[str], precision: str, realization: str):
    cfg = load_config(path, sets + [f"codegen.precision={precision}", f"codegen.realization={realization}"])
    d = design(cfg)
    rep = quantization_report(controller_spec(d, name="study"), Np=d.Np, Dp=d.Dp)
    traj = simulate(cfg, generated_controller(cfg, name="study", design=d),
                    Scenario(inner="digital", duration=1.0))
    return rep, traj


def main() -> None:
    warnings.simplefilter("ignore", QuantizationWarning)
    print("| loop | variant | max pole displacement | max abs(z) | max abs(y_k - y_double,k) "
          "| max abs(c - c_double) | RMS(r - y) |")
    print("|---|---|---|---|---|---|---|")
    for label, (path, sets) in CASES.items():
        ref = None
        for precision, realization in VARIANTS:
            rep, traj = run(path, sets, precision, realization)
            if ref is None:
                ref = traj
            dy = float(np.max(np.abs(traj.yk - ref.yk)))
            dc = float(np.max(np.abs(traj.ck - ref.ck)))
            rms = float(np.sqrt(np.mean((traj.r - traj.y) ** 2)))
            print(f"| {label} | {precision}, {realization} | {rep['max_pole_displacement']:.3g} "
                  f"| {rep['max_pole_radius']:.3g} | {dy:.3g} | {dc:.3g} | {rms:.6g} |")


if __name__ == "__main__":
    main()
