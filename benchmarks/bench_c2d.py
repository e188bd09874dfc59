"""Benchmark: ``symdesign.c2d_zoh`` against scipy's ``cont2discrete`` and python-control's
``sample_system``: accuracy and speed, side by side, at short and ordinary sample times.

Run from the repository root::

    .venv/bin/python benchmarks/bench_c2d.py [--n N] [--seed S] [--json FILE] [--accuracy] [--high-orders]

What is measured (see benchmarks/README.md):

* ``N`` random systems per band (seeded): 2nd and 3rd order ``b0 / den(s)`` with unit DC
  gain, poles real (log-uniform in ``[0.1, 100]`` rad/s) or a complex pair (damping in
  ``[0.1, 1]``) beside a real pole, and ``T / tau`` (``tau = 1 / max |Re p|``, the
  fastest time constant) log-uniform in each band ``[1e-6, 1e-3]``, ``[1e-3, 1e-1]``,
  ``[1e-1, 10]``.
* accuracy: normwise relative error (``max |x - ref| / max |ref|``) of ``Np`` and of
  ``Dp`` against a 60-digit mpmath reference (``expm`` of the augmented matrix,
  Faddeev-LeVerrier, Markov parameters); the table gives the median and the largest
  error of the worse of the two, per method and band.
* speed: the wall time (``time.perf_counter``) of discretizing all ``N`` systems of a
  band one call at a time (median of 3 runs), and for ``c2d_zoh`` also as one call on
  arrays.  The ratios in the last column are against ``c2d_zoh`` one at a time.

With ``--accuracy`` it also measures, against mpmath, (a) ``expdd4`` at 252 random
probes near ``w = 0`` (``Delta = 0``) and (b) 150 random systems whose spread of the
poles' real parts times ``T`` is log-uniform in ``[1, 1e12]`` (the worst normwise
error per decade, references from the poles of the float coefficients by residues).

With ``--high-orders`` it also measures orders 4 to 6: the same bands and peers on
``N`` systems per band (orders 4, 5, 6 in turn; poles real or with a complex pair as
above; half with unit-DC-gain ``b0``, half with a random numerator of degree below
``n``, through ``c2d_zoh_tf``), and the worst normwise error per order of 100 random
systems per order from ``tests/symbolic/zoh_reference.random_system`` (double, triple,
nearly double poles, double and nearly equal complex pairs, ``T max |p|`` in
``[1e-4, 20]``) against an 80-digit expm.

Nothing asserts anything; numbers vary by machine and load.  The derivation cache is a
fresh temporary folder (``SYMDESIGN_CACHE_DIR``), deleted afterwards.
"""

from __future__ import annotations

import argparse
import json
import os
import shutil
import statistics
import sys
import tempfile
import time

BANDS = [(-6.0, -3.0), (-3.0, -1.0), (-1.0, 1.0)]


def _systems(rng, n: int, band: tuple[float, float]):
    import numpy as np
    out = []
    for i in range(n):
        order = 2 + (i % 2)
        if rng.random() < 0.5:
            poles = -(10.0 ** rng.uniform(-1, 2, size=order))
        else:
            wn, zeta = 10.0 ** rng.uniform(-1, 2), rng.uniform(0.1, 1.0)
            pair = [complex(-zeta * wn, wn * (1 - zeta * zeta) ** 0.5),
                    complex(-zeta * wn, -wn * (1 - zeta * zeta) ** 0.5)]
            poles = np.array(pair + ([-(10.0 ** rng.uniform(-1, 2))] if order == 3 else []))
        den = np.real(np.poly(poles))
        tau = 1.0 / float(np.max(np.abs(np.real(poles))))
        T = tau * 10.0 ** rng.uniform(*band)
        out.append((float(den[-1]), [float(x) for x in den[1:]], T))
    return out


def _high_systems(rng, n: int, band: tuple[float, float]):
    """Orders 4, 5, 6 in turn, poles as :func:`_systems`; odd ones with a random numerator."""
    import numpy as np
    out = []
    for i in range(n):
        order = 4 + (i % 3)
        poles = list(-(10.0 ** rng.uniform(-1, 2, size=order)))
        if rng.random() < 0.5:
            wn, zeta = 10.0 ** rng.uniform(-1, 2), rng.uniform(0.1, 1.0)
            poles[:2] = [complex(-zeta * wn, wn * (1 - zeta * zeta) ** 0.5),
                         complex(-zeta * wn, -wn * (1 - zeta * zeta) ** 0.5)]
        den = np.real(np.poly(poles))
        tau = 1.0 / float(np.max(np.abs(np.real(poles))))
        T = tau * 10.0 ** rng.uniform(*band)
        zeros = (i // 3) % 2 == 1
        num = [float(x) for x in rng.normal(size=int(rng.integers(1, order + 1)))] if zeros else [float(den[-1])]
        out.append((num, [float(x) for x in den[1:]], T))
    return out


def _reference(b0, den, T, dps=60, num=None):
    """The tests' mpmath ZOH reference (``tests/symbolic/zoh_reference.expm_reference``)."""
    sys.path.insert(0, os.path.join(os.path.dirname(__file__), "..", "tests", "symbolic"))
    from zoh_reference import expm_reference
    return expm_reference(b0, den, T, dps=dps, num=num)


def _dd_reference(nodes) -> float:
    import mpmath
    sys.path.insert(0, os.path.join(os.path.dirname(__file__), "..", "tests", "symbolic"))
    from zoh_reference import divided_difference_reference
    return float(mpmath.re(divided_difference_reference(nodes)))


def _accuracy() -> None:
    import math

    import mpmath
    import numpy as np

    import symdesign
    from symdesign.symbolic.numeric import NUMERIC
    sys.path.insert(0, os.path.join(os.path.dirname(__file__), "..", "tests", "symbolic"))
    from zoh_reference import poles_reference
    rng = np.random.default_rng(7)
    off, worst = 0, 0.0
    with mpmath.workdps(50):
        for _ in range(252):
            xa = rng.uniform(-60, 60)
            xb = xa + rng.choice([0.0, 1e-7, 0.5, 3.0, -10.0])
            w = float(rng.choice([0.0, 1e-30, -1e-30, 1e-20, -1e-12, 1e-8]))
            y = mpmath.sqrt(mpmath.mpf(w)) if w >= 0 else mpmath.sqrt(mpmath.mpc(w))
            ref = _dd_reference([mpmath.mpf(xa), mpmath.mpf(xb), y, -y])
            err = abs(float(NUMERIC["expdd4"](xa, xb, w)) - ref) / abs(ref)
            off += not err <= 1e-12
            worst = max(worst, err)
    print(f"expdd4 near w = 0: 252 probes, {off} off by more than 1e-12, worst {worst:.2e}")
    rng = np.random.default_rng(0)
    by_decade: dict[int, float] = {}
    ratio = 0.0
    for _ in range(150):
        order = int(rng.choice([2, 3]))
        slow = -10 ** rng.uniform(-2, 1)
        spread_T = 10 ** rng.uniform(0, 12)
        T = 10 ** rng.uniform(-1, 1) / abs(slow)
        fast = slow - spread_T / T
        kind = int(rng.integers(3))
        if order == 2:
            poles = [slow, fast]
        elif kind == 0:
            poles = [slow, fast, fast * rng.uniform(1.01, 3)]
        elif kind == 1:
            c = complex(slow, abs(slow) * rng.uniform(0.01, 2))
            poles = [c, c.conjugate(), fast]
        else:
            c = complex(fast, abs(fast) * rng.uniform(0.01, 2))
            poles = [c, c.conjugate(), slow]
        den = np.real(np.poly(poles))
        Np, Dp = symdesign.c2d_zoh(den[-1], list(den[1:]), T)
        rN, rD = poles_reference(den[-1], den[1:], T, dps=60 + 3 * int(math.log10(spread_T + 1)))
        err = max(_normwise(Np, rN), _normwise(Dp, rD))
        decade = int(math.log10(spread_T))
        by_decade[decade] = max(by_decade.get(decade, 0.0), err)
        ratio = max(ratio, err / (1e-16 * (1 + spread_T)))
    print("spread x T sweep, 150 systems: worst normwise error by decade of spread T:")
    print("  " + ", ".join(f"1e{d}: {e:.1e}" for d, e in sorted(by_decade.items())))
    print(f"  largest error / (1 + spread T) = {ratio * 1e-16:.2e}")


def _normwise(a, b) -> float:
    import numpy as np
    a, b = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
    return float(np.max(np.abs(a - b)) / np.max(np.abs(b)))


def _methods():
    import control
    import numpy as np
    import scipy.signal

    import symdesign

    def sym(b0, den, T):
        return symdesign.c2d_zoh(b0, den, T)

    def pad(num, n):
        num = np.ravel(num)
        return np.concatenate([np.zeros(n + 1 - len(num)), num])

    def scipy_c2d(b0, den, T):
        num, dd, _ = scipy.signal.cont2discrete(([b0], [1.0, *den]), T, method="zoh")
        return pad(num, len(den)) / dd[0], np.asarray(dd) / dd[0]

    def control_sample(b0, den, T):
        sysd = control.sample_system(control.tf([b0], [1.0, *den]), T, method="zoh")
        num, dd = sysd.num[0][0], sysd.den[0][0]
        return pad(num, len(den)) / dd[0], np.asarray(dd) / dd[0]

    return {"symdesign.c2d_zoh": sym, "scipy cont2discrete": scipy_c2d,
            "control.sample_system": control_sample}


def _high_methods():
    import control
    import numpy as np
    import scipy.signal

    import symdesign

    def pad(num, n):
        num = np.ravel(num)
        return np.concatenate([np.zeros(n + 1 - len(num)), num])

    def scipy_c2d(num, den, T):
        nd, dd, _ = scipy.signal.cont2discrete((num, [1.0, *den]), T, method="zoh")
        return pad(nd, len(den)) / dd[0], np.asarray(dd) / dd[0]

    def control_sample(num, den, T):
        sysd = control.sample_system(control.tf(num, [1.0, *den]), T, method="zoh")
        nd, dd = sysd.num[0][0], sysd.den[0][0]
        return pad(nd, len(den)) / dd[0], np.asarray(dd) / dd[0]

    return {"symdesign.c2d_zoh_tf": symdesign.c2d_zoh_tf, "scipy cont2discrete": scipy_c2d,
            "control.sample_system": control_sample}


def _high_orders(args) -> list[dict]:
    import math

    import numpy as np
    rng = np.random.default_rng(args.seed)
    methods = _high_methods()
    for order in (4, 5, 6):                           # derive and cache first
        for deg in range(order):
            methods["symdesign.c2d_zoh_tf"]([1.0] * (deg + 1), [1.0] * order, 0.1)
    rows = []
    for band in BANDS:
        systems = _high_systems(rng, args.n, band)
        refs = [_reference(0.0, d, T, dps=80, num=num) for num, d, T in systems]
        base = None
        for name, fn in methods.items():
            errs = []
            for s, (rN, rD) in zip(systems, refs):
                with np.errstate(all="ignore"):
                    Np, Dp = fn(*s)
                e = max(_normwise(Np, rN), _normwise(Dp, rD))
                errs.append(e if math.isfinite(e) else math.inf)
            t = _time(fn, systems)
            base = t if base is None else base
            rows.append({"band": f"T/tau in [1e{band[0]:g}, 1e{band[1]:g}]", "method": name,
                         "median_error": statistics.median(errs), "max_error": max(errs),
                         "seconds": t, "per_system_us": t / len(systems) * 1e6, "time_ratio": t / base})
    print(f"c2d ZOH, orders 4-6: {args.n} systems per band (seed {args.seed}), half with zeros, "
          "normwise error of the worse of Np, Dp against 80-digit mpmath")
    _print_rows(rows)
    sys.path.insert(0, os.path.join(os.path.dirname(__file__), "..", "tests", "symbolic"))
    from zoh_reference import random_system

    import symdesign
    rng = np.random.default_rng(args.seed)
    print("random pole structures (zoh_reference.random_system), 100 per order, against 80-digit expm:")
    for order in range(1, 7):
        worst, worst_stable, worst_ratio = 0.0, 0.0, 0.0
        for i in range(100):
            num, den, T = random_system(rng, order, numerator=bool(i % 2))
            Np, Dp = symdesign.c2d_zoh_tf(num, den, T)
            rN, rD = _reference(0.0, den, T, dps=80, num=num)
            e = max(_normwise(Np, rN), _normwise(Dp, rD))
            top = float(np.max(np.roots([1.0, *den]).real))
            growth = math.exp(order * max(top, 0.0) * T)
            worst = max(worst, e)
            worst_stable = max(worst_stable, e) if top < 0 else worst_stable
            worst_ratio = max(worst_ratio, e / (growth * 5.0**order * 1e-15))
        print(f"  order {order}: worst {worst:.1e} (stable systems: {worst_stable:.1e}), "
              f"worst / (e^(n max(Re p, 0) T) 5^n 1e-15) = {worst_ratio:.2f}")
    return rows


def _print_rows(rows) -> None:
    print(f"{'band':<26} {'method':<28} {'median err':>11} {'max err':>10} {'us/system':>10} "
          f"{'time ratio':>10}")
    for r in rows:
        print(f"{r['band']:<26} {r['method']:<28} {r['median_error']:>11.2e} {r['max_error']:>10.2e} "
              f"{r['per_system_us']:>10.1f} {r['time_ratio']:>10.2f}")


def _time(fn, systems, runs=3) -> float:
    times = []
    for _ in range(runs):
        t0 = time.perf_counter()
        for s in systems:
            fn(*s)
        times.append(time.perf_counter() - t0)
    return statistics.median(times)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--n", type=int, default=120, help="systems per band (default 120)")
    ap.add_argument("--seed", type=int, default=12)
    ap.add_argument("--json", help="also write the rows as JSON to this file")
    ap.add_argument("--accuracy", action="store_true",
                    help="also the near-Delta=0 probes and the spread sweep (module docstring)")
    ap.add_argument("--high-orders", action="store_true",
                    help="also orders 4 to 6 with numerators, and random pole structures of orders 1 to 6")
    args = ap.parse_args(argv)
    tmp = tempfile.mkdtemp(prefix="symdesign-bench-c2d-")
    os.environ["SYMDESIGN_CACHE_DIR"] = tmp
    try:
        import numpy as np

        import symdesign
        rng = np.random.default_rng(args.seed)
        methods = _methods()
        symdesign.c2d_zoh(1.0, [3.0, 2.0], 0.1)           # derive and cache both orders first
        symdesign.c2d_zoh(6.0, [6.0, 11.0, 6.0], 0.1)
        rows = []
        for band in BANDS:
            systems = _systems(rng, args.n, band)
            refs = [_reference(*s) for s in systems]
            base = None
            for name, fn in methods.items():
                errs = []
                for s, (rN, rD) in zip(systems, refs):
                    Np, Dp = fn(*s)
                    errs.append(max(_normwise(Np, rN), _normwise(Dp, rD)))
                t = _time(fn, systems)
                base = t if base is None else base
                rows.append({"band": f"T/tau in [1e{band[0]:g}, 1e{band[1]:g}]", "method": name,
                             "median_error": statistics.median(errs), "max_error": max(errs),
                             "seconds": t, "per_system_us": t / len(systems) * 1e6,
                             "time_ratio": t / base})
            # c2d_zoh on arrays: one call per order.
            t0 = time.perf_counter()
            for order in (2, 3):
                group = [s for s in systems if len(s[1]) == order]
                b0 = np.array([s[0] for s in group])
                den = [np.array([s[1][k] for s in group]) for k in range(order)]
                symdesign.c2d_zoh(b0, den, np.array([s[2] for s in group]))
            t = time.perf_counter() - t0
            rows.append({"band": rows[-1]["band"], "method": "symdesign.c2d_zoh (arrays)",
                         "median_error": rows[-3]["median_error"], "max_error": rows[-3]["max_error"],
                         "seconds": t, "per_system_us": t / len(systems) * 1e6, "time_ratio": t / base})
        print(f"c2d ZOH: {args.n} systems per band (seed {args.seed}), 2nd and 3rd order, "
              "normwise error of the worse of Np, Dp against 60-digit mpmath")
        _print_rows(rows)
        if args.accuracy:
            _accuracy()
        high = _high_orders(args) if args.high_orders else []
        if args.json:
            from symdesign.fileio import write_text
            doc = {"rows": rows, "n": args.n, "seed": args.seed}
            if high:
                doc["high_order_rows"] = high
            write_text(args.json, json.dumps(doc, indent=1))
    finally:
        shutil.rmtree(tmp, ignore_errors=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
