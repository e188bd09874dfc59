"""``report``: the thesis's chapter 3 as one self-contained HTML page."""

from __future__ import annotations

from symdesign.cli.common import (
    EXIT_OK,
)

__all__ = ["add_parsers", "COMMANDS"]


def add_parsers(sub) -> None:
    """The ``report`` subcommand."""
    rp = sub.add_parser("report", help="the thesis's chapter 3 as one self-contained HTML page")
    rp.add_argument("--out", default="report", help="output folder, created if missing (default report)")
    rp.add_argument("--root", default=None,
                    help="folder holding examples/ to read the base configurations from "
                         "(default: the configurations shipped with symdesign)")
    rp.add_argument("--quiet", action="store_true", help="no progress bar")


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


COMMANDS = {"report": _cmd_report}
