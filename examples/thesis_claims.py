"""Measure the thesis's chapter-3 claims (docs/method.md §7) with the simulator.

Run:  .venv/bin/python examples/thesis_claims.py

Simulates only the scenarios the claims are read from (symdesign.studies.claims.CLAIM_SCENARIOS)
with the generated controllers of the four cases on the true plant, and prints each
claim with the measured figure and the verdict.  `symdesign report` does the same as
part of the whole chapter-3 grid (its "statements" table equals this output).
"""
from symdesign.studies.chapter3 import run_grid, scenario_grid
from symdesign.studies.claims import CLAIM_SCENARIOS, evaluate_claims

specs = [s for s in scenario_grid() if s.key in CLAIM_SCENARIOS]
for c in evaluate_claims(run_grid(specs)):
    measured = "-" if c.measured is None else f"{c.measured:.4f}"
    note = f"  ({c.note})" if c.note else ""
    print(f"{c.loop:<8} case {c.case}: {c.statement} ~{c.thesis} {c.unit}: measured {measured} {c.unit}"
          f" -> {c.verdict}{note}")
