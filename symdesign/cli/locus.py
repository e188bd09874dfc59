"""``locus``: the root locus of a loop gain, from its closed forms (docs/locus.md)."""

from __future__ import annotations

import json

from symdesign.cli.common import EXIT_OK, add_config_args, load_config
from symdesign.jsonsafe import json_safe

__all__ = ["add_parsers", "COMMANDS"]

#: The gains ``--gain`` takes (as :data:`symdesign.symbolic.locus_cache.LOCUS_GAINS`).
GAINS = ("Pv", "Pp")


def add_parsers(sub) -> None:
    """The ``locus`` subcommand."""
    lc = sub.add_parser("locus", help="the root locus of a loop gain: characteristic polynomial, "
                        "breakaway points, asymptotes, the design's poles")
    add_config_args(lc)
    lc.add_argument("--gain", choices=GAINS, default=None,
                    help="the gain that varies: Pv or Pp (default Pv for the velocity loop, Pp for "
                         "the position loop); the other gain stays at the design's value")
    lc.add_argument("--range", dest="gain_range", metavar="LO:HI", default=None,
                    help="the gains drawn, 0 <= LO < HI (default 0 to twice the largest of the "
                         "breakaway gains and the marked gains)")
    lc.add_argument("--json", action="store_true", help="print gain, polynomial, breakaway and chosen as JSON")
    lc.add_argument("--plot", metavar="FILE.png", help="draw the locus and the spec region (.png, .pdf or .svg)")


def _c(z: complex) -> str:
    return f"{z.real:.6g}" + (f" {'+' if z.imag >= 0 else '-'} {abs(z.imag):.6g}j" if z.imag else "")


def _cmd_locus(args) -> int:
    from symdesign.designs.locus import parse_range, root_locus
    cfg = load_config(args.config, args.overrides)
    gain_range = None if args.gain_range is None else parse_range(args.gain_range)
    if args.plot is not None:                  # a bad --plot fails before the locus is computed
        from symdesign.sim.plots import check_plot_path
        check_plot_path(args.plot)
    from symdesign.studies.root_loci import plot_locus, thesis_marks
    gain = args.gain or ("Pp" if cfg.design.loop == "position" else "Pv")
    rl = root_locus(cfg, args.gain, gain_range=gain_range,
                    marks=thesis_marks(cfg, gain) if gain in GAINS else None)
    if args.plot is not None:
        plot_locus(rl, args.plot)
    if args.json:
        print(json.dumps(json_safe(rl.to_dict()), indent=2, sort_keys=True))
        return EXIT_OK
    others = ", ".join(f"{k} = {v:g}" for k, v in rl.other.items())
    print(f"{cfg.design.loop} loop, locus of {rl.gain}" + (f" ({others})" if others else ""))
    print(f"characteristic polynomial: {rl.polynomial_text()}")
    print(f"poles at {rl.gain} = 0: " + ", ".join(_c(p) for p in rl.open_loop_poles)
          + ("; zeros: " + ", ".join(_c(z) for z in rl.zeros) if rl.zeros else "; no zeros"))
    a = rl.asymptotes
    print(f"asymptotes: {a['count']}, from s = {a['centroid']:.6g} at "
          + ", ".join(f"{180 * t / 3.141592653589793:g}" for t in a["angles"]) + " degrees")
    how = "closed form" if rl.closed_form_breakaway else "numeric roots of the closed-form discriminant"
    if rl.breakaway:
        for k, p in rl.breakaway:
            print(f"branches meet at {rl.gain} = {k:.6g}, s = {_c(p)} ({how})")
    else:
        print(f"branches meet at no positive {rl.gain} ({how})")
    for m in [rl.chosen] + ([rl.tuned] if rl.tuned is not None else []) + list(rl.marks):
        print(f"{m.label}: {rl.gain} = {m.gain:.6g}, poles " + ", ".join(_c(p) for p in m.poles))
    if rl.tuned is None:
        print(rl.tuning_note)
    if args.plot is not None:
        print(f"wrote {args.plot}")
    return EXIT_OK


COMMANDS = {"locus": _cmd_locus}
