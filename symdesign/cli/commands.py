"""The ``symdesign`` command line.

``symdesign design CONFIG.toml [--set table.key=value ...] [--json]``
    The evaluated design.
``symdesign derive CONFIG.toml [--set ...] [--json | --latex]``
    The closed forms (strings :func:`sympy.sympify` parses back, or LaTeX).
``symdesign check CONFIG.toml [--set ...] [--tol 1e-9] [--json]``
    Symbolic design against the numeric twin; exit status 1 above the tolerance.
``symdesign generate CONFIG.toml [--set ...] [--out DIR] [--lang python,c] [--name NAME]``
    Emit the standalone controller (Python module, C header and source).
``symdesign regenerate [--out generated] [--plan examples/generated.toml]``
    Regenerate every controller committed in ``generated/``.
``symdesign simulate CONFIG.toml [--disturbance none|step|sine] [--duration S]``
``[--inner continuous|digital] [--json] [--trace FILE.csv] [--plot FILE.png]``
    Simulate the generated controller on the true plant (exact stick-slip); metrics.
    With ``[compensation]`` configured, ``--inner`` defaults to ``digital`` (the compensation
    lives in the generated digital inner loop) and ``--inner continuous`` is an error.
``symdesign compare CONFIG.toml [...same scenario flags...] [--plot FILE.png] [--json] [--baselines]``
    The four cases of DESIGN.md section 7 in one figure and one metrics table
    (``--baselines``: and the PID baselines; ``simulate --controller pid|pid_ff`` runs one).
``symdesign report [--out report] [--root .] [--quiet]``
    The thesis's chapter 3 (48 runs) as ``report.html`` with figures, ``report.json``.
``symdesign validate CONFIG.toml [--controller FILE.py] [--duration S] [--tol 1e-8] [--json]``
    Generated controller against the numeric twin's law; exit status 1 above the tolerance.
``symdesign effort CONFIG.toml [--set ...] [--json] [--true-plant S]``
    Effort-limited deadbeat: settling samples and peaks of each tracking degree.
``symdesign sweep CONFIG.toml --vary NAME=±P% [...] --samples N [--seed S] [--out FILE]``
``[...scenario flags...] [--workers N | --scheduler ADDRESS] [--json] [--plot FILE.png]``
    Robustness sweep: the nominal design on perturbed true plants; resumable table.

Bad input prints one line ``symdesign: error: ...`` and exits with status 2.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
from collections.abc import Sequence
from typing import Any

from symdesign.errors import SymdesignError
from symdesign.jsonsafe import json_safe

__all__ = ["main", "build_parser"]

EXIT_OK, EXIT_CHECK_FAILED, EXIT_BAD_INPUT = 0, 1, 2


class _Parser(argparse.ArgumentParser):
    """An argument parser whose errors are one line and exit status 2."""

    def error(self, message: str):  # noqa: D401  (argparse API)
        raise _UsageError(f"{message} (see '{self.prog} --help')")


class _UsageError(Exception):
    pass


def load_config(path: str, overrides: Sequence[str] = ()):
    """:func:`symdesign.config.load_config`, imported when a command runs: every import is
    inside the command that needs it, so ``--help`` loads argparse and little else.

    Examples
    --------
    >>> load_config("examples/velocity_settling.toml", ["plant.J=0.003"]).plant.J
    0.003
    """
    from symdesign.config import load_config as load
    return load(path, overrides)


def build_parser() -> argparse.ArgumentParser:
    """The argument parser of the ``symdesign`` command."""
    p = _Parser(prog="symdesign", description="Symbolic-first design of friction-compensating "
                "motion controllers.")
    sub = p.add_subparsers(dest="command", required=True, parser_class=_Parser)

    def common(sp_: argparse.ArgumentParser) -> None:
        sp_.add_argument("config", help="TOML configuration file")
        sp_.add_argument("--set", dest="overrides", action="append", default=[],
                         metavar="TABLE.KEY=VALUE", help="override one key (repeatable)")

    d = sub.add_parser("design", help="evaluate a design")
    common(d)
    d.add_argument("--json", action="store_true", help="print JSON")
    r = sub.add_parser("derive", help="print the closed forms")
    common(r)
    fmt = r.add_mutually_exclusive_group()
    fmt.add_argument("--json", action="store_true", help="print JSON (sympify-able strings)")
    fmt.add_argument("--latex", action="store_true", help="print LaTeX")
    c = sub.add_parser("check", help="compare the symbolic design with the numeric twin")
    common(c)
    c.add_argument("--tol", type=float, default=1e-9, help="relative tolerance (default 1e-9)")
    c.add_argument("--json", action="store_true", help="print JSON")
    g = sub.add_parser("generate", help="emit a standalone controller (Python and C)")
    common(g)
    g.add_argument("--out", default="generated", help="output folder (must exist; default generated)")
    g.add_argument("--lang", default="python,c", help="languages, comma-separated (default python,c)")
    g.add_argument("--name", default=None,
                   help="controller name, a valid identifier (default: the config file's stem)")
    def scenario_flags(sp_: argparse.ArgumentParser) -> None:
        sp_.add_argument("--disturbance", default="none", choices=("none", "step", "sine"),
                         help="disturbance added to u: none, step (d = -1) or sine "
                              "(0.5 sin(2 pi 0.5 t)); default none")
        sp_.add_argument("--duration", type=float, default=1.0, help="seconds (default 1.0)")
        sp_.add_argument("--inner", default=None, choices=("continuous", "digital"),
                         help="inner loop: continuous (as in the thesis) or the generated "
                              "digital one; default continuous, or digital when [compensation] "
                              "is configured (the compensation runs in the digital inner loop)")

    sm = sub.add_parser("simulate", help="simulate the generated controller on the true plant")
    common(sm)
    scenario_flags(sm)
    sm.add_argument("--json", action="store_true", help="print the metrics as JSON")
    sm.add_argument("--trace", metavar="FILE.csv", help="write t,r,y,c,u,q,v at each sample kT")
    sm.add_argument("--plot", metavar="FILE.png", help="plot response and error")
    cp = sub.add_parser("compare", help="the four cases of the thesis in one figure and table")
    common(cp)
    scenario_flags(cp)
    cp.add_argument("--json", action="store_true", help="print the metrics as JSON")
    cp.add_argument("--plot", metavar="FILE.png", help="overlay the four cases")
    va = sub.add_parser("validate", help="generated controller against the numeric twin's law")
    common(va)
    va.add_argument("--controller", metavar="FILE.py",
                    help="a generated Python controller (default: generate one for CONFIG)")
    va.add_argument("--duration", type=float, default=0.5, help="seconds per scenario (default 0.5)")
    va.add_argument("--tol", type=float, default=1e-8, help="relative tolerance (default 1e-8)")
    va.add_argument("--json", action="store_true", help="print JSON")
    rp = sub.add_parser("report", help="the thesis's chapter 3 as one self-contained HTML page")
    rp.add_argument("--out", default="report", help="output folder, created if missing (default report)")
    rp.add_argument("--root", default=None,
                    help="folder holding examples/ to read the base configurations from "
                         "(default: the configurations shipped with symdesign)")
    rp.add_argument("--quiet", action="store_true", help="no progress bar")
    rg = sub.add_parser("regenerate", help="regenerate everything in generated/ from examples/")
    rg.add_argument("--out", default="generated", help="output folder (default generated)")
    rg.add_argument("--plan", default="examples/generated.toml",
                    help="the list of controllers (default examples/generated.toml)")
    _effort_parser(sub, common)
    _baseline_flags(sm, cp)
    _add_sweep_parser(sub, common=common, scenario_flags=scenario_flags)
    return p


# ---------------------------------------------------------------- PID baselines (issue 7)

def _baseline_flags(simulate_parser, compare_parser) -> None:
    simulate_parser.add_argument(
        "--controller", default="generated", choices=("generated", "pid", "pid_ff"),
        help="generated (the design's generated controller, default), pid (the high-gain PID "
             "baseline) or pid_ff (PID + Coulomb friction feedforward); the PIDs run at the inner "
             "rate Ti on the force u, so --inner does not apply to them")
    compare_parser.add_argument("--baselines", action="store_true",
                                help="add the PID baselines pid and pid_ff beside the four cases")


def _baseline_runs(cfg, sc, kinds: tuple[str, ...] = ("pid", "pid_ff")) -> dict[str, Any]:
    """Trajectories of the PID baselines ``kinds`` on ``cfg`` (digital slot, at ``Ti``)."""
    from dataclasses import replace

    from symdesign.designs.pid import pid_controller
    from symdesign.sim.exact import simulate
    return {kind: simulate(cfg, pid_controller(cfg, kind), replace(sc, inner="digital"))
            for kind in kinds}

# ---------------------------------------------------------------- end of PID baselines


# ---------------------------------------------------------------- friction compensation (issue 7)

def _inner_loop(args, cfg) -> str:
    """``--inner``, defaulting to ``digital`` when ``[compensation]`` is configured (the
    compensation lives in the generated digital inner loop; the continuous one is the
    thesis's, uncompensated), else to ``continuous``."""
    if not cfg.compensation.enabled:
        return args.inner or "continuous"
    if args.inner == "continuous":
        raise SymdesignError("--inner continuous simulates the thesis's uncompensated continuous "
                             "inner loop, but [compensation] is configured; the compensation runs "
                             "in the generated digital inner loop: use --inner digital (the default "
                             "with compensation)")
    return "digital"


# ---------------------------------------------------------------- end of friction compensation


# ---------------------------------------------------------------- effort-limited deadbeat (issue 7)

def _effort_parser(sub, common) -> None:
    ef = sub.add_parser("effort", help="effort-limited deadbeat: settling samples and peak command/force "
                        "of each tracking degree")
    common(ef)
    ef.add_argument("--json", action="store_true", help="print JSON")
    ef.add_argument("--true-plant", metavar="S", type=float, default=None,
                    help="also simulate each degree's generated controller for S seconds on the true "
                         "Coulomb plant (continuous inner loop) and report its settling time and peaks")


def _cmd_effort(args) -> int:
    from symdesign.designs.effort import chosen_row, table_of, true_plant
    cfg = load_config(args.config, args.overrides)
    tab = table_of(cfg)
    if tab.peak_command_limit is not None or tab.peak_force_limit is not None:
        chosen_row(tab)                        # no degree meets the limit: the one-line error
    sims = None
    if args.true_plant is not None:
        if not (args.true_plant > 0 and math.isfinite(args.true_plant)):
            raise SymdesignError(f"--true-plant {args.true_plant!r} must be a positive number of seconds")
        sims = true_plant(cfg, tab, duration=args.true_plant)
    if args.json:
        data = tab.to_dict()
        if sims is not None:
            for row, sim in zip(data["rows"], sims):
                row["true_plant"] = sim
        print(json.dumps(json_safe(data), indent=2, sort_keys=True))
        return EXIT_OK
    limits = [f"{k} <= {v:g}" for k, v in (("peak command", tab.peak_command_limit),
                                          ("peak force", tab.peak_force_limit)) if v is not None]
    print(f"{cfg.design.loop} loop, {cfg.reference.kind} reference: minimise the {tab.objective}"
          + (f" (limit {', '.join(limits)})" if limits else " (no limit set)")
          + f" over {tab.horizon} samples")
    head = (f"{'extra':>5} {'deg N1, Q1':>11} {'settling samples':>17} {'peak command':>13} "
            f"{'peak force':>11} {'meets limit':>12}")
    if sims is not None:
        head += f" | true plant: {'settling [s]':>12} {'peak command':>13} {'peak force':>11}"
    print(head)
    for i, r in enumerate(tab.rows):
        meets = "-" if r.meets_limit is None else ("yes" if r.meets_limit else "no")
        line = (f"{r.extra_degree:>5} {str(list(r.tracking_degrees)):>11} {r.settling_samples:>17} "
                f"{r.peak_command:>13.5g} {r.peak_force:>11.5g} {meets:>12}")
        if sims is not None:
            sim = sims[i]
            line += (f" | {'':>11} {sim['settling_time']:>12.4g} {sim['peak_command']:>13.5g} "
                     f"{sim['peak_force']:>11.5g}")
        print(line)
    if tab.chosen is not None:
        print(f"chosen: extra degree {tab.chosen.extra_degree} (deg N1, deg Q1 = "
              f"{list(tab.chosen.tracking_degrees)}); design and generate use it")
    print("settling samples and peaks: the linear model of Tf, continuous inner loop (force at "
          f"{cfg.design.inner_ratio} points per sample)"
          + ("; true plant: exact Coulomb stick-slip, continuous inner loop" if sims is not None else ""))
    return EXIT_OK

# ---------------------------------------------------------------- end of effort-limited deadbeat


def _fmt_poly(c: list[float] | None) -> str:
    return "-" if c is None else "[" + ", ".join(f"{x:.8g}" for x in c) + "]"


def _cmd_design(args) -> int:
    from symdesign.designs.evaluate import design
    cfg = load_config(args.config, args.overrides)
    d = design(cfg)
    if args.json:
        print(json.dumps(json_safe(d.to_dict()), indent=2, sort_keys=True))
        return EXIT_OK
    out = d.to_dict()
    print(f"{out['loop']} loop, design model {out['friction']}, {out['method']}, "
          f"{out['controller']} (Tf from the {out['deadbeat_model']} model), {out['reference']} reference")
    zeta = "-" if out["zeta"] is None else f"{out['zeta']:.6g}"
    print(f"  zeta = {zeta}   wn = {out['wn']:.6g} rad/s   K = {_fmt_poly(out['K'])}")
    gains = f"  Pv = {out['Pv']:.6g}" + ("" if out["Pp"] is None else f"   Pp = {out['Pp']:.6g}")
    if out["tuning"]:
        gains += f"   (chose {', '.join(out['tuning']['tuned'])}: {out['tuning']['criterion']})"
    print(gains)
    print(f"  Tf(s) = {_fmt_poly(out['Tf']['num'])} / {_fmt_poly(out['Tf']['den'])}   (descending s)")
    for key in ("Np", "Dp", "Nr", "Dr", "N1", "Q1", "N2", "Dc"):
        print(f"  {key:<3}= {_fmt_poly(out[key])}   (ascending q)")
    a = out["achieved"]
    print(f"  achieved: Tf settles (2 %) in {a['settling_time']:.4g} s with {a['overshoot']:.3g} % "
          f"overshoot; pole placement alone {a['placement_settling_time']:.4g} s")
    print(f"  controllable: {out['controllable']}   observable: {out['observable']}")
    return EXIT_OK


def _cmd_derive(args) -> int:
    import sympy as sp

    from symdesign.symbolic.derivation import derive
    from symdesign.symbolic.expfuncs import to_elementary
    cfg = load_config(args.config, args.overrides)
    der = derive(cfg.structure())
    data = der.to_json()
    data["Pv"] = "Pv"
    data["Pp"] = "Pp" if cfg.design.loop == "position" else None
    facts = der.facts
    data["controllable"] = str(sp.Ne(facts["controllability"]["determinant"], 0, evaluate=False))
    data["observable"] = str(sp.Ne(facts["observability"]["determinant"], 0, evaluate=False))
    if args.json:
        # Not sorted: "definitions" keeps its dependency order (each uses earlier ones).
        print(json.dumps(data, indent=2))
        return EXIT_OK
    if args.latex:
        for name, expr in der.definitions:
            print(f"{sp.latex(sp.Symbol(name))} = {sp.latex(expr)}")
        for key in ("zeta", "wn", "K", "Tf", "Np", "Dp", "Nr", "Dr", "N1", "Q1", "N2", "Dc"):
            val = der.quantity(key)
            if val is None:
                continue
            if key == "Tf":
                s = sp.Symbol("s")
                num = sum(c * s ** (len(val["num"]) - 1 - i) for i, c in enumerate(val["num"]))
                den = sum(c * s ** (len(val["den"]) - 1 - i) for i, c in enumerate(val["den"]))
                print(f"T_f(s) = {sp.latex(num / den)}")
            elif isinstance(val, list):
                q = sp.Symbol("q")
                print(f"{sp.latex(sp.Symbol(key))}(q) = {sp.latex(sum(c * q**i for i, c in enumerate(val)))}")
            else:
                print(f"{sp.latex(sp.Symbol(key))} = {sp.latex(val)}")
        return EXIT_OK
    print(f"closed forms of {cfg.structure().key()} (free symbols: primary symbols and the definitions)")
    for name, expr in der.definitions:
        print(f"  {name} = {to_elementary(expr)}")
    for key in ("zeta", "wn", "K", "Tf", "Np", "Dp", "Nr", "Dr", "N1", "Q1", "N2", "Dc"):
        print(f"  {key} = {data[key]}")
    return EXIT_OK


def _cmd_check(args) -> int:
    from symdesign.verify.check import compare
    if not (args.tol > 0 and math.isfinite(args.tol)):
        raise SymdesignError(f"--tol {args.tol!r} must be a positive number")
    cfg = load_config(args.config, args.overrides)
    rep = compare(cfg, tol=args.tol)
    if args.json:
        print(json.dumps(json_safe(rep.to_dict()), indent=2, sort_keys=True))
    else:
        print(f"{'quantity':<12} {'rel. difference':>16} {'tolerance':>10}")
        for d in rep.differences:
            print(f"{d.quantity:<12} {d.difference:>16.3e} {d.tolerance:>10.1e}  {'ok' if d.ok else 'FAIL'}")
        print(("agree" if rep.ok else "DISAGREE") + f": largest relative difference {rep.worst:.3e}")
    return EXIT_OK if rep.ok else EXIT_CHECK_FAILED


def _cmd_generate(args) -> int:
    from pathlib import Path

    from symdesign.codegen.generate import generate, parse_languages
    langs = parse_languages(args.lang)
    cfg = load_config(args.config, args.overrides)
    name = args.name if args.name is not None else Path(args.config).stem
    for path in generate(cfg, name=name, out_dir=args.out, languages=langs,
                         source={"config": str(args.config), "set": list(args.overrides)}):
        print(path)
    return EXIT_OK


def _cmd_regenerate(args) -> int:
    from symdesign.codegen.generate import regenerate
    paths = regenerate(args.out, plan_path=args.plan)
    print(f"regenerated {len(paths)} files in {args.out}")
    return EXIT_OK


def _scenario(args, cfg):
    from symdesign.sim.exact import Scenario
    return Scenario(disturbance=args.disturbance, duration=args.duration, inner=_inner_loop(args, cfg))


def _metrics_table(rows: dict[str, dict[str, Any]]) -> str:
    from symdesign.sim.metrics import METRIC_KEYS
    names = list(rows)
    width = max(12, *(len(n) for n in names))
    lines = [f"{'metric':<20}" + "".join(f"{n:>{width + 2}}" for n in names)]
    for key in METRIC_KEYS:
        cells = []
        for n in names:
            v = rows[n][key]
            cells.append(f"{'-' if v is None else format(v, '.5g'):>{width + 2}}")
        lines.append(f"{key:<20}" + "".join(cells))
    return "\n".join(lines)


def _cmd_simulate(args) -> int:
    from symdesign.sim.exact import simulate
    from symdesign.sim.loader import generated_controller
    from symdesign.sim.metrics import metrics
    cfg = load_config(args.config, args.overrides)
    sc = _scenario(args, cfg)
    if args.controller == "generated":
        tr = simulate(cfg, generated_controller(cfg), sc)
    else:
        tr = _baseline_runs(cfg, sc, (args.controller,))[args.controller]
    m = metrics(tr, reference_kind=cfg.reference.kind)
    if args.trace:
        _write_trace(args.trace, tr)
    if args.plot:
        from symdesign.sim.plots import plot_response
        what = (f"{cfg.design.friction}, {cfg.design.controller}" if args.controller == "generated"
                else args.controller)
        plot_response(tr, args.plot, title=f"{cfg.design.loop} loop, {what}, "
                      f"{cfg.reference.kind}, disturbance {sc.disturbance}" + _plant_label(cfg))
    if args.json:
        print(json.dumps(json_safe(m), indent=2, sort_keys=True))
    else:
        print(_metrics_table({"value": m}))
    return EXIT_OK


def _plant_label(cfg) -> str:
    """``", lugre plant"`` for a dynamic-friction true plant; nothing for Coulomb."""
    return "" if cfg.plant.model == "coulomb" else f", {cfg.plant.model} plant"


def _write_trace(path: str, tr) -> None:
    import csv
    import io
    from pathlib import Path

    from symdesign.codegen.render import write_atomic
    from symdesign.sim.trajectory import TRACE_HEADER
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(TRACE_HEADER)
    for row in tr.trace_rows():
        w.writerow([repr(x) for x in row])
    p = Path(path)
    if not p.parent.is_dir():
        raise SymdesignError(f"cannot write the trace {path!r}: the folder {str(p.parent)!r} "
                             "does not exist")
    try:
        write_atomic(p, buf.getvalue())
    except OSError as exc:
        raise SymdesignError(f"cannot write the trace {path!r}: {exc.strerror or exc}") from None


def _cmd_compare(args) -> int:
    from symdesign.sim.exact import simulate
    from symdesign.sim.loader import generated_controller
    from symdesign.sim.metrics import metrics
    from symdesign.studies.cases import CASES, case_config
    base = load_config(args.config, args.overrides)
    sc = _scenario(args, base)
    trajs, rows = {}, {}
    for case in CASES:
        cfg = case_config(base, case)
        tr = simulate(cfg, generated_controller(cfg), sc)
        trajs[f"case {case}"] = tr
        rows[f"case {case}"] = metrics(tr, reference_kind=cfg.reference.kind)
    if args.baselines:
        for kind, tr in _baseline_runs(base, sc).items():
            trajs[kind] = tr
            rows[kind] = metrics(tr, reference_kind=base.reference.kind)
    if args.plot:
        from symdesign.sim.plots import plot_compare
        plot_compare(trajs, args.plot, title=f"{base.design.loop} loop, {base.reference.kind}, "
                     f"disturbance {sc.disturbance}" + _plant_label(base))
    if args.json:
        print(json.dumps(json_safe(rows), indent=2, sort_keys=True))
    else:
        print(_metrics_table(rows))
    return EXIT_OK


def _cmd_validate(args) -> int:
    from symdesign.sim.loader import generated_controller, load_module
    from symdesign.studies.cases import validate
    if not (args.tol > 0 and math.isfinite(args.tol)):
        raise SymdesignError(f"--tol {args.tol!r} must be a positive number")
    cfg = load_config(args.config, args.overrides)
    if args.controller:
        try:
            ctl = load_module(args.controller).Controller()
        except (OSError, ImportError, AttributeError, SyntaxError) as exc:
            raise SymdesignError(f"cannot load a generated controller from {args.controller!r}: "
                                 f"{exc}") from None
    else:
        ctl = generated_controller(cfg)
    rep = validate(cfg, ctl, duration=args.duration, tol=args.tol)
    if args.json:
        print(json.dumps(json_safe(rep.to_dict()), indent=2, sort_keys=True))
    else:
        for name, diff in rep.differences.items():
            print(f"{name:<24} {diff:.3e}")
        print(("agree" if rep.ok else "DISAGREE") + f": largest relative difference {rep.worst:.3e} "
              f"(tolerance {rep.tolerance:g})")
    return EXIT_OK if rep.ok else EXIT_CHECK_FAILED


def _cmd_report(args) -> int:
    from symdesign.studies.report import build_report, check_examples, prepare_out_dir, write_report
    check_examples(args.root)                  # bad input fails before the 48 runs
    prepare_out_dir(args.out)
    rep = build_report(args.root, progress=not args.quiet)
    paths = write_report(rep, args.out)
    summary = rep.context["claims_summary"]
    print(f"wrote {len(paths)} files into {args.out} ({len(rep.scenarios)} scenarios, "
          f"{sum(len(r) for r in rep.results.values())} runs); thesis figures reproduced: "
          f"{summary['reproduced']} of {summary['total']}")
    print(f"open {args.out.rstrip('/')}/report.html")
    return EXIT_OK


_COMMANDS = {"design": _cmd_design, "derive": _cmd_derive, "check": _cmd_check,
             "generate": _cmd_generate, "regenerate": _cmd_regenerate,
             "simulate": _cmd_simulate, "compare": _cmd_compare, "validate": _cmd_validate,
             "report": _cmd_report, "effort": _cmd_effort}


def main(argv: Sequence[str] | None = None) -> int:
    """Run the command line; returns the exit status."""
    try:
        args = build_parser().parse_args(argv)
        return _COMMANDS[args.command](args)
    except (_UsageError, SymdesignError) as exc:
        print(f"symdesign: error: {exc}", file=sys.stderr)
        return EXIT_BAD_INPUT
    except BrokenPipeError:
        return EXIT_OK


# ------------------------------------------------------------------------------ sweep

def _add_sweep_parser(sub, *, common, scenario_flags) -> None:
    """The ``sweep`` subcommand (symdesign/sweep.py)."""
    sw = sub.add_parser("sweep", help="robustness sweep: the nominal controller on perturbed plants")
    common(sw)
    scenario_flags(sw)
    sw.add_argument("--vary", action="append", default=[], metavar="NAME=±P%",
                    help="perturb a plant parameter (J, Fc, Fv): NAME=±P%%, NAME=+-P%% or "
                         "NAME=LO:HI, uniform (repeatable)")
    sw.add_argument("--samples", type=int, required=True, metavar="N", help="number of samples (>= 1)")
    sw.add_argument("--seed", type=int, default=0, help="seed of numpy.random.default_rng (default 0)")
    sw.add_argument("--out", metavar="FILE", help="the table, .csv or .parquet; an interrupted "
                    "sweep resumes from it")
    sw.add_argument("--workers", type=int, default=None,
                    help="local processes (default: the number of CPUs; 1: this process)")
    sw.add_argument("--chunk-size", type=int, default=None, metavar="N",
                    help="samples per task (default: about 4 tasks per worker, at most 64)")
    sw.add_argument("--scheduler", metavar="ADDRESS", help="run on this dask.distributed scheduler")
    sw.add_argument("--settling-spec", type=float, default=None, metavar="S",
                    help="seconds (default: design.settling_time)")
    sw.add_argument("--overshoot-spec", type=float, default=None, metavar="P",
                    help="percent (default: design.overshoot)")
    sw.add_argument("--worst", type=int, default=5, metavar="K", help="worst cases listed per metric")
    sw.add_argument("--json", action="store_true", help="print the summary as JSON")
    sw.add_argument("--plot", metavar="FILE.png", help="histograms and metrics against parameters")
    sw.add_argument("--no-progress", action="store_true", help="no progress bar")


def _cmd_sweep(args) -> int:
    from pathlib import Path

    from symdesign.sweep.run import SweepSpec, parse_vary, run_sweep
    from symdesign.sweep.summary import format_summary, plot_sweep, summarize
    cfg = load_config(args.config, args.overrides)
    spec = SweepSpec(cfg, tuple(parse_vary(t, cfg) for t in args.vary), samples=args.samples,
                     seed=args.seed, scenario=_scenario(args, cfg), settling_spec=args.settling_spec,
                     overshoot_spec=args.overshoot_spec)
    if args.worst < 0:
        raise SymdesignError(f"--worst {args.worst!r} must be >= 0")
    if args.plot and not Path(args.plot).parent.is_dir():
        raise SymdesignError(f"cannot write the plot {args.plot!r}: the folder "
                             f"{str(Path(args.plot).parent)!r} does not exist")
    try:
        result = run_sweep(spec, out=args.out, workers=args.workers, chunk_size=args.chunk_size,
                           scheduler=args.scheduler, progress=False if args.no_progress else None)
    except KeyboardInterrupt:
        where = f"; rerun the same command to resume from {args.out}" if args.out else ""
        print(f"symdesign: interrupted{where}", file=sys.stderr)
        return 130
    summary = summarize(result, worst=args.worst)
    if args.plot:
        plot_sweep(result, args.plot)
    if args.json:
        print(json.dumps(json_safe(summary), indent=2, sort_keys=True))
    else:
        print(format_summary(summary))
    return EXIT_OK


_COMMANDS["sweep"] = _cmd_sweep


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
