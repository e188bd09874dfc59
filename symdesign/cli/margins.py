"""``margins``: the robustness margins of a design's loops and its compensator's stability,
with a figure (Bode diagrams, ``|S|`` and ``|T|``, the outer loop's Nyquist plot)."""

from __future__ import annotations

import json

from symdesign.cli.common import EXIT_OK, add_config_args, load_config
from symdesign.jsonsafe import json_safe

__all__ = ["add_parsers", "COMMANDS"]


def add_parsers(sub) -> None:
    """The ``margins`` subcommand."""
    m = sub.add_parser("margins", help="gain, phase, modulus and delay margins of the design's loops")
    add_config_args(m)
    m.add_argument("--json", action="store_true", help="print JSON")
    m.add_argument("--plot", metavar="FILE.png",
                   help="Bode diagrams, |S| and |T|, Nyquist plot of the outer loop (.png, .pdf or .svg)")


def _cmd_margins(args) -> int:
    from symdesign.cli.format import compensator_line, margins_block
    from symdesign.designs.evaluate import design
    from symdesign.designs.margins import robustness
    if args.plot is not None:
        from symdesign.sim.plots import check_plot_path
        check_plot_path(args.plot)              # a bad --plot fails before the design
    cfg = load_config(args.config, args.overrides, any_structure=True)
    d = design(cfg)
    data = robustness(d)
    if args.plot is not None:
        from symdesign.sim.margin_plots import plot_margins
        plot_margins(d, args.plot, title=f"{cfg.design.loop} loop, {cfg.design.friction}, "
                                         f"{cfg.design.controller}: margins")
    if args.json:
        print(json.dumps(json_safe(data), indent=2, sort_keys=True))
        return EXIT_OK
    print(f"{cfg.design.loop} loop, design model {cfg.design.friction}, {cfg.design.controller}")
    print(margins_block(data["margins"]))
    print(compensator_line(data))
    if args.plot is not None:
        print(f"wrote {args.plot}")
    return EXIT_OK


COMMANDS = {"margins": _cmd_margins}
