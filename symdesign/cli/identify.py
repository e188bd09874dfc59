"""``identify``: plant parameters (``J``, ``Fc``, ``Fv``, ...) from a measured trace."""

from __future__ import annotations

import json

from symdesign.cli.common import EXIT_OK
from symdesign.jsonsafe import json_safe

__all__ = ["add_parsers", "COMMANDS"]


def add_parsers(sub) -> None:
    """The ``identify`` subcommand."""
    ip = sub.add_parser("identify", help="estimate J, Fc, Fv (and the friction curve) from a trace")
    ip.add_argument("trace", metavar="TRACE.csv",
                    help="CSV with a header: t, u (held between samples) and q and/or v")
    ip.add_argument("--model", default="coulomb", choices=("coulomb", "stribeck", "lugre"),
                    help="friction model fitted (default coulomb)")
    ip.add_argument("--json", action="store_true",
                    help='print {"model", "J", "Fc", "Fv", ..., "ci95", "residual_rms", "samples"}')
    ip.add_argument("--out", metavar="PLANT.toml", help="write the estimate as a [plant] table")
    ip.add_argument("--plot", metavar="FILE.png",
                    help="measured and refitted response, friction curve with its band")


def _cmd_identify(args) -> int:
    from symdesign.fileio import check_target, write_text
    from symdesign.identify.estimate import identify
    from symdesign.identify.trace import read_trace
    if args.out is not None:
        if args.model == "lugre":
            from symdesign.errors import ConfigError
            raise ConfigError("--out with --model lugre: a sampled trace resolves the LuGre model's "
                              "steady sliding curve (J, Fc, Fs, vs, Fv) but not its bristle sigma0, "
                              "sigma1; write --model stribeck's table and add sigma0, sigma1 from a "
                              "presliding experiment")
        check_target(args.out, what="plant table")
    if args.plot is not None:
        from symdesign.sim.plots import check_plot_path
        check_plot_path(args.plot)
    tr = read_trace(args.trace)
    est = identify(tr, args.model)
    if args.out is not None:
        write_text(args.out, est.plant_toml(), what="plant table")
    if args.plot is not None:
        from symdesign.identify.plot import plot_identification
        plot_identification(tr, est, args.plot)
    if args.json:
        print(json.dumps(json_safe(est.to_json()), indent=2, sort_keys=True))
    else:
        print(f"model {est.model}: {est.method}")
        for k, v in est.params.items():
            lo, hi = est.ci95[k]
            print(f"{k:<8} {v:.6g}   95 % interval [{lo:.6g}, {hi:.6g}]")
        print(f"residual_rms ({est.channel}) {est.residual_rms:.4g} over {est.fitted_samples} of "
              f"{est.samples} samples (slip phases)")
        for n in est.notes:
            print("note: " + n)
    return EXIT_OK


COMMANDS = {"identify": _cmd_identify}
