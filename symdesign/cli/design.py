"""``design``, ``derive`` and ``check``: the evaluated design, its closed forms, and the
symbolic design against the numeric twin."""

from __future__ import annotations

import json
import math

from symdesign.cli.common import (
    EXIT_CHECK_FAILED,
    EXIT_OK,
    add_config_args,
    load_config,
)
from symdesign.cli.format import compensator_line, fmt_poly, margins_block
from symdesign.errors import SymdesignError
from symdesign.jsonsafe import json_safe

__all__ = ["add_parsers", "COMMANDS"]


def add_parsers(sub) -> None:
    """The ``design``, ``derive`` and ``check`` subcommands."""
    d = sub.add_parser("design", help="evaluate a design")
    add_config_args(d)
    d.add_argument("--json", action="store_true", help="print JSON")
    r = sub.add_parser("derive", help="print the closed forms")
    add_config_args(r)
    fmt = r.add_mutually_exclusive_group()
    fmt.add_argument("--json", action="store_true", help="print JSON (sympify-able strings)")
    fmt.add_argument("--latex", action="store_true", help="print LaTeX")
    c = sub.add_parser("check", help="compare the symbolic design with the numeric twin")
    add_config_args(c)
    c.add_argument("--tol", type=float, default=1e-9, help="relative tolerance (default 1e-9)")
    c.add_argument("--json", action="store_true", help="print JSON")


def _cmd_design(args) -> int:
    from symdesign.designs.evaluate import design
    from symdesign.designs.margins import robustness
    cfg = load_config(args.config, args.overrides, any_structure=True)
    d = design(cfg)
    # The margins and the compensator's poles (docs/margins.md) join the design's own keys.
    out = {**d.to_dict(), **robustness(d)}
    if args.json:
        print(json.dumps(json_safe(out), indent=2, sort_keys=True))
        return EXIT_OK
    print(f"{out['loop']} loop, design model {out['friction']}, {out['method']}, "
          f"{out['controller']} (Tf from the {out['deadbeat_model']} model), {out['reference']} reference")
    zeta = "-" if out["zeta"] is None else f"{out['zeta']:.6g}"
    print(f"  zeta = {zeta}   wn = {out['wn']:.6g} rad/s   K = {fmt_poly(out['K'])}"
          + (f"   (on {', '.join(out['states'])})" if "states" in out else ""))
    rule = ("exact (the placed poles settle, 2 % band, at the settling time)"
            if out["settling_rule"] == "exact" else "thesis (the thesis's envelope formula, band = overshoot)")
    print(f"  settling rule: {rule}")
    gains = f"  Pv = {out['Pv']:.6g}" + ("" if out["Pp"] is None else f"   Pp = {out['Pp']:.6g}")
    if out["tuning"]:
        gains += f"   (chose {', '.join(out['tuning']['tuned'])}: {out['tuning']['criterion']})"
    print(gains)
    print(f"  Tf(s) = {fmt_poly(out['Tf']['num'])} / {fmt_poly(out['Tf']['den'])}   (descending s)")
    for key in ("Np", "Dp", "Nr", "Dr", "N1", "Q1", "N2", "Dc"):
        print(f"  {key:<3}= {fmt_poly(out[key])}   (ascending q)")
    a = out["achieved"]
    if math.isfinite(a["settling_time"]):
        print(f"  achieved: Tf settles (2 %) in {a['settling_time']:.4g} s with {a['overshoot']:.3g} % "
              f"overshoot; pole placement alone {a['placement_settling_time']:.4g} s")
    else:
        print("  achieved: Tf does not settle (2 %) within its step-response horizon (an unstable "
              "or numerically degenerate loop: check the gains and the times); pole placement "
              f"alone {a['placement_settling_time']:.4g} s")
    print(f"  controllable: {out['controllable']}   observable: {out['observable']}")
    print(margins_block(out["margins"]))
    print(compensator_line(out))
    return EXIT_OK


def _cmd_derive(args) -> int:
    import sympy as sp

    from symdesign.symbolic.cache import derive
    from symdesign.symbolic.expfuncs import to_elementary
    cfg = load_config(args.config, args.overrides, any_structure=True)
    if not cfg.plant.is_rigid:
        return _derive_plant(cfg, args)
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


def _derive_plant(cfg, args) -> int:
    """``derive`` of a plant described by its equations: what is derived of it so far."""
    import sympy as sp

    from symdesign.symbolic.plants.description import parse_description
    from symdesign.symbolic.plants.linearization import controllability, linearize_system, observability
    desc = cfg.plant.description
    system = parse_description(desc, cfg.design.friction)
    ss = linearize_system(system)

    def rank(r) -> dict:
        return {"determinant": sp.sstr(r.determinant), "condition": sp.sstr(r.condition), "rank": r.rank}

    def matrix(m) -> list:
        return [[sp.sstr(e) for e in m.row(i)] for i in range(m.shape[0])]

    data = {
        "plant": cfg.plant.structure, "summary": desc.summary, "design_model": cfg.design.friction,
        "states": list(ss.states), "input": ss.input, "outputs": list(ss.outputs),
        "parameters": {name: str(sym.assumptions0.get("positive") and "positive"
                                 or sym.assumptions0.get("nonnegative") and "nonnegative" or "real")
                       for name, sym in system.parameters.items()},
        "values": cfg.plant.parameters,
        "f": {st: sp.sstr(e) for st, e in zip(system.states, system.f, strict=True)},
        "A": matrix(ss.A), "B": matrix(ss.B), "C": matrix(ss.C), "D": matrix(ss.D),
        "controllability": rank(controllability(ss)),
        "observability": {out: rank(observability(ss.output(out))) for out in ss.outputs},
        "loop_design": "symdesign design CONFIG evaluates it (check, generate, simulate: not yet)",
    }
    if args.json:
        print(json.dumps(data, indent=2))
        return EXIT_OK
    if args.latex:
        for key in ("A", "B", "C"):
            print(f"{key} = {sp.latex(getattr(ss, key))}")
        return EXIT_OK
    print(f"plant {data['plant']}" + (f" ({desc.summary})" if desc.summary else "")
          + f", friction(v) = design model {data['design_model']}")
    print(f"  states: {', '.join(ss.states)}   input: {ss.input}   outputs: {', '.join(ss.outputs)}")
    print(f"  parameters: {', '.join(f'{n} ({s})' for n, s in data['parameters'].items())}")
    print("  equations of motion, first order:")
    for st, e in data["f"].items():
        print(f"    {st}' = {e}")
    print("  linearized at rest: x' = A x + B u, y = C x + D u")
    for key in ("A", "B", "C"):
        print(f"    {key} = {sp.sstr(getattr(ss, key))}")
    c = data["controllability"]
    print(f"  controllable iff {c['condition']}   (det = {c['determinant']}, generic rank {c['rank']})")
    for out, o in data["observability"].items():
        print(f"  observable from {out} iff {o['condition']}   (generic rank {o['rank']})")
    print(f"  loop design: {data['loop_design']}")
    return EXIT_OK


def _cmd_check(args) -> int:
    from symdesign.verify.check import compare
    if not (args.tol > 0 and math.isfinite(args.tol)):
        raise SymdesignError(f"--tol {args.tol!r} must be a positive number")
    # Any structure: the comparison is the same for every plant (a described plant's symbolic
    # design refuses it with one line until its loop design is derived).
    cfg = load_config(args.config, args.overrides, any_structure=True)
    rep = compare(cfg, tol=args.tol)
    if args.json:
        print(json.dumps(json_safe(rep.to_dict()), indent=2, sort_keys=True))
    else:
        print(f"{'quantity':<12} {'rel. difference':>16} {'tolerance':>10}")
        for d in rep.differences:
            print(f"{d.quantity:<12} {d.difference:>16.3e} {d.tolerance:>10.1e}  {'ok' if d.ok else 'FAIL'}")
        print(("agree" if rep.ok else "DISAGREE") + f": largest relative difference {rep.worst:.3e}")
    return EXIT_OK if rep.ok else EXIT_CHECK_FAILED


COMMANDS = {"design": _cmd_design, "derive": _cmd_derive, "check": _cmd_check}
