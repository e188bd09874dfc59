"""Tracking error at velocity reversals with the true Coulomb friction off by ±20 %.

Run from the repository root::

    .venv/bin/python examples/reversal_errors.py

It simulates the thesis's sinusoid tracking scenarios (both loops, 3 sin(2t), 4 s, no
disturbance, digital inner loop) for the four cases, cases 1 and 3 with friction
feedforward, a disturbance observer and an adaptive Coulomb estimate, case 3 with the
trajectory feedforward (alone, adaptive, with the observer), and the PID baselines, each
on the true plant with Fc equal to the design's, -20 % and +20 % (the design keeps the
nominal Fc), and prints ``reversal_error`` as a Markdown table.  The 90 simulations run
in two processes.
"""

from __future__ import annotations

import sys
import time

from symdesign.studies.reversals import reversal_study


def main() -> int:
    t0 = time.perf_counter()
    study = reversal_study(workers=2,
                           progress=lambda r: print(".", end="", file=sys.stderr, flush=True))
    print(file=sys.stderr)
    print(study.markdown())
    print(f"\n{len(study.runs)} runs in {time.perf_counter() - t0:.1f} s", file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main())
