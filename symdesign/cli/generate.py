"""``generate`` and ``regenerate``: standalone controllers written into a folder."""

from __future__ import annotations

from symdesign.cli.common import (
    EXIT_OK,
    add_config_args,
    load_config,
)

__all__ = ["add_parsers", "COMMANDS", "WARNING_PREFIX"]

#: How every warning line on stderr starts (errors start ``symdesign: error: ``).
WARNING_PREFIX = "symdesign: warning: "


def add_parsers(sub) -> None:
    """The ``generate`` and ``regenerate`` subcommands."""
    g = sub.add_parser("generate", help="emit a standalone controller (Python and C)")
    add_config_args(g)
    g.add_argument("--out", default="generated",
                   help="output folder, created if missing (default generated)")
    g.add_argument("--lang", default="python,c",
                   help="languages, comma-separated: python, c, fmu (an FMI 2.0 co-simulation FMU, "
                        "compiled with gcc) (default python,c)")
    g.add_argument("--name", default=None,
                   help="controller name, a valid identifier (default: the config file's stem)")
    rg = sub.add_parser("regenerate", help="regenerate everything in generated/ from examples/")
    rg.add_argument("--out", default="generated", help="output folder (default generated)")
    rg.add_argument("--plan", default="examples/generated.toml",
                    help="the list of controllers (default examples/generated.toml)")


def _quantization_lines():
    """``on_report`` for generate/regenerate: the quantization report, one line on stderr
    per controller (stdout keeps only the written paths)."""
    import sys

    from symdesign.codegen.generate import quantization_line

    def report(name, rep):
        print(f"quantization {quantization_line(name, rep)}", file=sys.stderr)
    return report


def _one_line_warnings(caught) -> None:
    """Each caught warning as one line on stderr, ``symdesign: warning: ...`` (as errors are
    ``symdesign: error: ...``; docs/reliability.md); a warning that is not symdesign's own
    names its category."""
    import sys

    from symdesign.codegen.generate import QuantizationWarning
    for w in caught:
        text = " ".join(str(w.message).split())
        if not issubclass(w.category, QuantizationWarning):
            text = f"{w.category.__name__}: {text}"
        print(f"{WARNING_PREFIX}{text}", file=sys.stderr)


def _cmd_generate(args) -> int:
    import warnings
    from pathlib import Path

    from symdesign.codegen.generate import generate, parse_languages
    langs = parse_languages(args.lang)
    cfg = load_config(args.config, args.overrides, any_structure=True)
    name = args.name if args.name is not None else Path(args.config).stem
    _warn_unstable_compensator(cfg)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        paths = generate(cfg, name=name, out_dir=args.out, languages=langs,
                         source={"config": str(args.config), "set": list(args.overrides)},
                         on_report=_quantization_lines())
    _one_line_warnings(caught)
    for path in paths:
        print(path)
    return EXIT_OK


def _warn_unstable_compensator(cfg) -> None:
    """One warning line on stderr when the compensator ``1/Dc`` of ``cfg``'s design is unstable."""
    import sys

    from symdesign.codegen.spec import unstable_compensator_note
    from symdesign.designs.evaluate import design
    note = unstable_compensator_note(design(cfg))
    if note is not None:
        print(f"{WARNING_PREFIX}{note}", file=sys.stderr)


def _cmd_regenerate(args) -> int:
    import warnings

    from symdesign.codegen.generate import regenerate
    kept = []
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        paths = regenerate(args.out, plan_path=args.plan,
                           on_kept=lambda path, why: kept.append((path, why)))
    _one_line_warnings(caught)
    print(f"regenerated {len(paths)} files in {args.out}")
    for path, why in kept:
        print(f"kept {path}, which the plan no longer produces: {why}; delete it if it is not wanted")
    return EXIT_OK


COMMANDS = {"generate": _cmd_generate, "regenerate": _cmd_regenerate}
