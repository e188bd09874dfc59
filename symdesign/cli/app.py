"""The ``symdesign`` command line.

``symdesign design CONFIG.toml [--set table.key=value ...] [--json]``
    The evaluated design.
``symdesign derive CONFIG.toml [--set ...] [--json | --latex]``
    The closed forms (strings :func:`sympy.sympify` parses back, or LaTeX).
``symdesign check CONFIG.toml [--set ...] [--tol 1e-9] [--json]``
    Symbolic design against the numeric twin; exit status 1 above the tolerance.
``symdesign margins CONFIG.toml [--set ...] [--json] [--plot FILE.png]``
    Gain, phase, modulus and delay margins of the outer and inner loops; the compensator's stability.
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
    The four cases of docs/method.md §7 in one figure and one metrics table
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
``symdesign locus CONFIG.toml [--set ...] [--gain Pv|Pp] [--range LO:HI] [--json] [--plot FILE.png]``
    The root locus of a loop gain: closed-form polynomial, breakaway points, asymptotes.

Bad input prints one line ``symdesign: error: ...`` and exits with status 2.
"""

from __future__ import annotations

import sys
from collections.abc import Sequence

from symdesign.cli import design, effort, generate, identify, locus, margins, report, simulate, sweep
from symdesign.cli.common import EXIT_BAD_INPUT, EXIT_INTERRUPTED, EXIT_OK, Parser, UsageError
from symdesign.errors import SymdesignError

__all__ = ["main", "build_parser", "FAMILIES"]

#: The command families, in the order ``--help`` lists their commands.
FAMILIES = (design, margins, generate, simulate, report, effort, sweep, locus, identify)


def build_parser() -> Parser:
    """The argument parser of the ``symdesign`` command."""
    p = Parser(prog="symdesign", description="Symbolic-first design of friction-compensating "
               "motion controllers.")
    sub = p.add_subparsers(dest="command", required=True, parser_class=Parser)
    for family in FAMILIES:
        family.add_parsers(sub)
    return p


def main(argv: Sequence[str] | None = None) -> int:
    """Run the command line; returns the exit status."""
    commands = {name: run for family in FAMILIES for name, run in family.COMMANDS.items()}
    try:
        args = build_parser().parse_args(argv)
        return commands[args.command](args)
    except (UsageError, SymdesignError) as exc:
        print(f"symdesign: error: {exc}", file=sys.stderr)
        return EXIT_BAD_INPUT
    except BrokenPipeError:
        return EXIT_OK
    except KeyboardInterrupt:
        print("symdesign: interrupted", file=sys.stderr)
        return EXIT_INTERRUPTED


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
