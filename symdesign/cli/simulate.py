"""``simulate``, ``compare`` and ``validate``: generated controllers on the true plant, the four
cases side by side, and the generated law against the numeric twin's; the PID baselines."""

from __future__ import annotations

import json
import math
from typing import Any

from symdesign.cli.common import (
    EXIT_CHECK_FAILED,
    EXIT_OK,
    add_config_args,
    add_scenario_flags,
    load_config,
)
from symdesign.cli.format import metrics_table, plant_label
from symdesign.errors import SymdesignError
from symdesign.jsonsafe import json_safe

__all__ = ["add_parsers", "COMMANDS", "scenario_of", "check_outputs", "true_plant_of"]


def add_parsers(sub) -> None:
    """The ``simulate``, ``compare`` and ``validate`` subcommands."""
    sm = sub.add_parser("simulate", help="simulate the generated controller on the true plant")
    add_config_args(sm)
    add_scenario_flags(sm)
    sm.add_argument("--json", action="store_true", help="print the metrics as JSON")
    sm.add_argument("--trace", metavar="FILE.csv", help="write t,r,y,c,u,q,v at each sample kT")
    sm.add_argument("--trace-every", choices=("outer", "inner"), default="outer",
                    help="trace rows at each outer sample kT (default) or at each inner sample "
                         "jTi, where a digital inner loop's u is held (what 'symdesign identify' "
                         "assumes)")
    sm.add_argument("--plot", metavar="FILE.png", help="plot response and error (.png, .pdf or .svg)")
    cp = sub.add_parser("compare", help="the four cases of the thesis in one figure and table")
    add_config_args(cp)
    add_scenario_flags(cp)
    cp.add_argument("--json", action="store_true", help="print the metrics as JSON")
    cp.add_argument("--plot", metavar="FILE.png", help="overlay the four cases (.png, .pdf or .svg)")
    va = sub.add_parser("validate", help="generated controller against the numeric twin's law")
    add_config_args(va)
    va.add_argument("--controller", metavar="FILE.py",
                    help="a generated Python controller (default: generate one for CONFIG)")
    va.add_argument("--duration", type=float, default=0.5, help="seconds per scenario (default 0.5)")
    va.add_argument("--tol", type=float, default=1e-8, help="relative tolerance (default 1e-8)")
    va.add_argument("--json", action="store_true", help="print JSON")
    _baseline_flags(sm, cp)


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


def _scenario(args, cfg):
    from symdesign.sim.exact import Scenario
    from symdesign.sim.sampling import check_work
    # An empty or unbounded run fails here, before any controller is generated.
    check_work(cfg.design.sample_time, cfg.design.inner_ratio, args.duration, what="--duration")
    return Scenario(disturbance=args.disturbance, duration=args.duration, inner=_inner_loop(args, cfg))


def _cmd_simulate(args) -> int:
    from symdesign.sim.exact import simulate
    from symdesign.sim.loader import generated_controller
    from symdesign.sim.metrics import metrics
    cfg = load_config(args.config, args.overrides, any_structure=True)
    sc = _scenario(args, cfg)
    _check_outputs(args)                       # a bad --trace or --plot fails before the run
    if args.controller == "generated":
        tr = simulate(cfg, generated_controller(cfg), sc)
    else:
        tr = _baseline_runs(cfg, sc, (args.controller,))[args.controller]
    m = metrics(tr, reference_kind=cfg.reference.kind)
    if cfg.true_plant is not None:
        # Which true plant ran: only with [true_plant], so default outputs are unchanged.
        m = {**m, "true_plant": true_plant_of(cfg)}
    if args.trace is not None:
        _write_trace(args.trace, tr, cfg, every=args.trace_every)
    if args.plot is not None:
        from symdesign.sim.plots import plot_response
        what = (f"{cfg.design.design_model}, {cfg.design.controller}" if args.controller == "generated"
                else args.controller)
        plot_response(tr, args.plot, title=f"{cfg.design.loop} loop, {what}, "
                      f"{cfg.reference.kind}, disturbance {sc.disturbance}" + plant_label(cfg))
    if args.json:
        print(json.dumps(json_safe(m), indent=2, sort_keys=True))
    else:
        print(metrics_table({"value": m}))
        if cfg.true_plant is not None:
            print(f"{'true_plant':<20}" + " ".join(f"{k}={v}" for k, v in m["true_plant"].items()))
    return EXIT_OK


def _check_outputs(args) -> None:
    """Refuse a ``--trace`` or ``--plot`` that cannot be written (empty, a device, a FIFO,
    a folder, a missing folder, an unknown figure format) before anything runs."""
    from symdesign.fileio import check_target
    if getattr(args, "trace", None) is not None:
        check_target(args.trace, what="trace")
    if getattr(args, "plot", None) is not None:
        from symdesign.sim.plots import check_plot_path
        check_plot_path(args.plot)


def true_plant_of(cfg) -> dict[str, Any]:
    """The simulated plant's keys (``[plant]`` overridden by ``[true_plant]``), ``None`` left
    out, a structure's parameters by name."""
    from dataclasses import asdict
    plant = cfg.simulated_plant
    out = {k: v for k, v in asdict(plant).items() if v is not None and k != "parameter_values"}
    return {**out, **dict(plant.parameter_values or ())}


def _write_trace(path: str, tr, cfg=None, *, every: str = "outer") -> None:
    import csv
    import io

    from symdesign.fileio import write_text
    buf = io.StringIO()
    if cfg is not None and cfg.true_plant is not None:
        # A comment line before the header: which true plant ran (only with [true_plant]).
        buf.write("# true_plant: " + " ".join(f"{k}={v}" for k, v in true_plant_of(cfg).items())
                  + "\n")
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(tr.trace_header)
    rows = tr.trace_rows() if every == "outer" else tr.inner_trace_rows(cfg.design.inner_ratio)
    for row in rows:
        w.writerow([repr(x) for x in row])
    write_text(path, buf.getvalue(), what="trace")


def _cmd_compare(args) -> int:
    from symdesign.sim.exact import simulate
    from symdesign.sim.loader import generated_controller
    from symdesign.sim.metrics import metrics
    from symdesign.studies.cases import CASES, case_config
    base = load_config(args.config, args.overrides)
    sc = _scenario(args, base)
    _check_outputs(args)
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
    if args.plot is not None:
        from symdesign.sim.plots import plot_compare
        plot_compare(trajs, args.plot, title=f"{base.design.loop} loop, {base.reference.kind}, "
                     f"disturbance {sc.disturbance}" + plant_label(base))
    if args.json:
        print(json.dumps(json_safe(rows), indent=2, sort_keys=True))
    else:
        print(metrics_table(rows))
    return EXIT_OK


def _cmd_validate(args) -> int:
    from symdesign.sim.loader import generated_controller, load_module
    from symdesign.sim.sampling import check_work
    from symdesign.verify.validate import VALIDATE_MIN_SAMPLES, validate
    if not (args.tol > 0 and math.isfinite(args.tol)):
        raise SymdesignError(f"--tol {args.tol!r} must be a positive number")
    cfg = load_config(args.config, args.overrides, any_structure=True)
    check_work(cfg.design.sample_time, cfg.design.inner_ratio, args.duration,
               min_samples=VALIDATE_MIN_SAMPLES, what="--duration")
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


#: The names the sweep command shares.
scenario_of, check_outputs = _scenario, _check_outputs

COMMANDS = {"simulate": _cmd_simulate, "compare": _cmd_compare, "validate": _cmd_validate}
