"""Benchmark: the deadbeat Diophantine equations as a straight-line program
(``symdesign.symbolic.deadbeat_program``) beside the expanded closed form
(``symdesign.symbolic.deadbeat.deadbeat_polynomials``) and the float Sylvester solve
(``symdesign.symbolic.diophantine.solve``).

Run from the repository root::

    .venv/bin/python benchmarks/bench_deadbeat_program.py [--max-n 6] [--expanded-max-n 3] [--n N] [--steps K]
                                                          [--json FILE]

What is measured (see benchmarks/README.md):

* derivation: the wall time (``time.perf_counter``, SymPy's cache cleared first) of
  ``deadbeat_program(n, dr_degree)`` for ``n = 1 .. max-n`` and ``dr_degree = 1, 2``,
  with its number of intermediates and its operation count (``sympy.count_ops`` summed
  over the intermediates and the coefficients); the same for ``deadbeat_polynomials``
  up to ``expanded-max-n`` (its operations counted on the expanded coefficients), and
  the ratio of the two times.
* accuracy: for ``N`` random designed loops per ``n`` (seeded; ``Dp`` with real roots
  of modulus in ``[1.05, 5]`` in ``q``, that is stable poles, ``Np`` random, ``Dr`` a
  step), the normwise relative error (``max |x - ref| / max |ref|``) of the program
  evaluated in floats and of ``diophantine.solve`` in floats (least squares with
  refinement) against the exact rational solution, median and worst of the feedback
  equation's ``N2, Dc``.

Nothing asserts anything; numbers vary by machine and load.
"""

from __future__ import annotations

import argparse
import json
import random
import statistics
import sys
import time
from fractions import Fraction
from pathlib import Path


def _compile(n: int, m: int):
    """The program as one plain-arithmetic Python function of (Np, Dp, Dr)."""
    import sympy as sp
    from sympy.printing.pycode import PythonCodePrinter

    from symdesign.symbolic.deadbeat_program import deadbeat_program
    defs, N1, Q1, N2, Dc, _ = deadbeat_program(n, m)
    pr = PythonCodePrinter()
    lines = ["def f(Np, Dp, Dr):"]
    lines += [f"    Np_{k} = Np[{k}]; Dp_{k} = Dp[{k}]" for k in range(1, n + 1)]
    lines += [f"    Dr_{k} = Dr[{k}]" for k in range(1, m + 1)]
    lines += [f"    {s.name} = {pr.doprint(e)}" for s, e in defs.items]
    lines.append("    return [" + ", ".join(pr.doprint(sp.sympify(c)) for c in N2 + Dc) + "]")
    scope: dict = {}
    exec("\n".join(lines), scope)  # noqa: S102 - our own generated code
    return scope["f"]


def derivation_rows(max_n: int, expanded_max_n: int) -> list[dict]:
    import sympy as sp

    from symdesign.symbolic import deadbeat
    from symdesign.symbolic.deadbeat_program import deadbeat_program
    rows = []
    for n in range(1, max_n + 1):
        for m in (1, 2):
            sp.core.cache.clear_cache()
            t0 = time.perf_counter()
            defs, N1, Q1, N2, Dc, _ = deadbeat_program(n, m)
            dt = time.perf_counter() - t0
            ops = (sum(sp.count_ops(e) for _, e in defs.items)
                   + sum(sp.count_ops(sp.sympify(c)) for c in N1 + Q1 + N2 + Dc))
            row = {"n": n, "dr_degree": m, "program_s": dt, "definitions": len(defs.items), "program_ops": ops}
            if n <= expanded_max_n:
                sp.core.cache.clear_cache()
                t0 = time.perf_counter()
                polys = deadbeat.deadbeat_polynomials(n, m)
                row["expanded_s"] = time.perf_counter() - t0
                row["expanded_ops"] = sum(sp.count_ops(c) for p in polys for c in p)
                row["expanded_over_program"] = row["expanded_s"] / dt
            rows.append(row)
            print(f"derived n={n} dr_degree={m}", file=sys.stderr)
    return rows


def accuracy_rows(max_n: int, count: int, seed: int) -> list[dict]:
    import sympy as sp

    from symdesign.symbolic import diophantine
    rng = random.Random(seed)
    rows = []
    for n in range(1, max_n + 1):
        f = _compile(n, 1)
        errs_p, errs_s = [], []
        while len(errs_p) < count:
            Dp = [Fraction(1)]
            for _ in range(n):
                r = Fraction(rng.uniform(1.05, 5) * rng.choice([-1, 1])).limit_denominator(1000)
                Dp = [a - (Dp[i - 1] / r if i else 0) for i, a in enumerate(Dp + [Fraction(0)])]
            Np = [Fraction(0)] + [Fraction(rng.uniform(-2, 2)).limit_denominator(1000) for _ in range(n)]
            if Np[-1] == 0:
                continue
            try:
                X, Y = diophantine.solve([sp.Rational(v) for v in Np], [sp.Rational(v) for v in Dp], [1])
            except ArithmeticError:
                continue
            ref = [float(v) for v in X + Y]
            scale = max(abs(v) for v in ref)
            got = f([float(v) for v in Np], [float(v) for v in Dp], [1.0, -1.0])
            errs_p.append(max(abs(a - b) for a, b in zip(got, ref, strict=True)) / scale)
            try:
                Xs, Ys = diophantine.solve([float(v) for v in Np], [float(v) for v in Dp], [1.0], rtol=1.0)
                errs_s.append(max(abs(a - b) for a, b in zip(Xs + Ys, ref, strict=True)) / scale)
            except ArithmeticError:
                errs_s.append(float("nan"))
        rows.append({"n": n, "systems": count,
                     "program_median": statistics.median(errs_p), "program_worst": max(errs_p),
                     "solve_median": statistics.median(errs_s), "solve_worst": max(errs_s)})
        print(f"accuracy n={n}", file=sys.stderr)
    return rows


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--max-n", type=int, default=6, help="largest deg Np (default 6)")
    ap.add_argument("--expanded-max-n", type=int, default=3,
                    help="largest deg Np for deadbeat_polynomials (default 3; 4 takes minutes)")
    ap.add_argument("--n", type=int, default=50, help="random loops per n for the accuracy rows (default 50)")
    ap.add_argument("--seed", type=int, default=1, help="random seed (default 1)")
    ap.add_argument("--steps", type=int, default=None,
                    help="refinement steps of the program (default the module's REFINEMENT_STEPS)")
    ap.add_argument("--json", type=Path, help="also write the rows as JSON")
    args = ap.parse_args(argv)
    if args.steps is not None:
        from symdesign.symbolic import deadbeat_program
        deadbeat_program.REFINEMENT_STEPS = args.steps
    der = derivation_rows(args.max_n, args.expanded_max_n)
    acc = accuracy_rows(args.max_n, args.n, args.seed)
    print("| n | deg Dr | program: derive s | intermediates | ops | expanded: derive s | ops "
          "| expanded / program |")
    print("|---|---|---|---|---|---|---|---|")
    for r in der:
        exp = (f"{r['expanded_s']:.2f} | {r['expanded_ops']} | {r['expanded_over_program']:.1f}x"
               if "expanded_s" in r else "- | - | -")
        print(f"| {r['n']} | {r['dr_degree']} | {r['program_s']:.2f} | {r['definitions']} "
              f"| {r['program_ops']} | {exp} |")
    print()
    print("| n | loops | program median | program worst | solve (float) median | solve worst |")
    print("|---|---|---|---|---|---|")
    for r in acc:
        print(f"| {r['n']} | {r['systems']} | {r['program_median']:.1e} | {r['program_worst']:.1e} | "
              f"{r['solve_median']:.1e} | {r['solve_worst']:.1e} |")
    if args.json:
        from symdesign.fileio import write_text
        write_text(args.json, json.dumps({"derivation": der, "accuracy": acc}, indent=2) + "\n")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
