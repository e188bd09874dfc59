"""The robustness margins of the thesis's four example designs, for the report and the notebook.

The four designs are ``examples/velocity_settling.toml``, ``velocity_itae.toml``,
``position_settling.toml`` and ``position_itae.toml``; they are written here as the two base
configurations shipped with symdesign (:data:`symdesign.studies.chapter3.BASE_CONFIGS`) with
the overrides that make the ITAE ones, so the table needs no file beside the package.
:func:`margin_rows` evaluates each design and its margins (docs/margins.md).

Examples
--------
>>> rows = margin_rows()
>>> [(r["name"], r["controller_stable"]) for r in rows]
[('velocity_settling', True), ('velocity_itae', True), ('position_settling', True), ('position_itae', False)]
>>> round(rows[2]["margins"]["inner"]["phase_margin"], 2)
34.18
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

from symdesign.studies.chapter3 import base_config

__all__ = ["EXAMPLE_DESIGNS", "example_config", "margin_rows"]

#: The thesis's four example designs: each name maps to the loop of its base configuration
#: and the ``--set`` assignments that make it.
EXAMPLE_DESIGNS: dict[str, tuple[str, tuple[str, ...]]] = {
    "velocity_settling": ("velocity", ()),
    "velocity_itae": ("velocity", ("design.method=itae",)),
    "position_settling": ("position", ()),
    "position_itae": ("position", ("design.method=itae", "design.Pp=5000")),
}


def example_config(name: str, root: str | Path | None = None):
    """The configuration of the example design ``name`` (a key of :data:`EXAMPLE_DESIGNS`)."""
    from symdesign.config import load_config
    loop, overrides = EXAMPLE_DESIGNS[name]
    return load_config(base_config(loop, root), list(overrides))


def margin_rows(root: str | Path | None = None) -> list[dict[str, Any]]:
    """One row per example design: its name, loop, method, the command that prints the same
    (``symdesign margins ... --json``), ``margins`` per loop, ``controller_poles`` and
    ``controller_stable``."""
    from symdesign.designs.evaluate import design
    from symdesign.designs.margins import robustness
    rows = []
    for name, (loop, overrides) in EXAMPLE_DESIGNS.items():
        cfg = example_config(name, root)
        sets = "".join(f" --set {o}" for o in overrides)
        rows.append({"name": name, "loop": loop, "method": cfg.design.method,
                     "command": f"symdesign margins {base_config(loop, root)}{sets} --json",
                     **robustness(design(cfg))})
    return rows
