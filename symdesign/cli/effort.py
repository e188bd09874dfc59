"""``effort``: the effort-limited deadbeat's table of tracking degrees."""

from __future__ import annotations

import json
import math

from symdesign.cli.common import (
    EXIT_OK,
    add_config_args,
    load_config,
)
from symdesign.errors import SymdesignError
from symdesign.jsonsafe import json_safe

__all__ = ["add_parsers", "COMMANDS"]


def add_parsers(sub) -> None:
    """The ``effort`` subcommand."""
    ef = sub.add_parser("effort", help="effort-limited deadbeat: settling samples and peak command/force "
                        "of each tracking degree")
    add_config_args(ef)
    ef.add_argument("--json", action="store_true", help="print JSON")
    ef.add_argument("--true-plant", metavar="S", type=float, default=None,
                    help="also simulate each degree's generated controller for S seconds on the true "
                         "Coulomb plant (continuous inner loop) and report its settling time and peaks")


def _cmd_effort(args) -> int:
    from symdesign.designs.effort import chosen_row, table_of
    from symdesign.sim.true_plant import true_plant
    cfg = load_config(args.config, args.overrides)
    if args.true_plant is not None:            # an empty or unbounded run fails before the table
        from symdesign.sim.sampling import check_work
        check_work(cfg.design.sample_time, cfg.design.inner_ratio, args.true_plant, what="--true-plant")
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


COMMANDS = {"effort": _cmd_effort}
