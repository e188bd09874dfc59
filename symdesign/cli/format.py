"""Plain-text formatting shared by the commands: polynomials, metric tables, plant labels."""

from __future__ import annotations

from typing import Any

__all__ = ["fmt_poly", "metrics_table", "plant_label"]


def fmt_poly(c: list[float] | None) -> str:
    """Coefficients as ``[a, b, ...]`` (8 significant digits), ``-`` for none.

    Examples
    --------
    >>> fmt_poly([1.0, -0.5501517912]), fmt_poly(None)
    ('[1, -0.55015179]', '-')
    """
    return "-" if c is None else "[" + ", ".join(f"{x:.8g}" for x in c) + "]"


def metrics_table(rows: dict[str, dict[str, Any]]) -> str:
    """One column per run (``rows``: name -> metrics), one line per metric."""
    from symdesign.sim.metrics import METRIC_KEYS
    names = list(rows)
    width = max(12, *(len(n) for n in names))
    lines = [f"{'metric':<20}" + "".join(f"{n:>{width + 2}}" for n in names)]
    for key in METRIC_KEYS:
        cells = []
        for n in names:
            v = rows[n][key]
            cells.append(f"{'-' if v is None else format(v, '.5g'):>{width + 2}}")
        lines.append(f"{key:<20}" + "".join(cells))
    return "\n".join(lines)


def plant_label(cfg) -> str:
    """``", lugre plant"`` for a dynamic-friction true plant; nothing for Coulomb; with a
    ``[true_plant]``, the keys it sets apart from the design's ``[plant]``."""
    plant = cfg.simulated_plant
    law = plant.friction_law
    out = "" if law == "coulomb" else f", {law} plant"
    if cfg.true_plant is not None:
        diff = [f"{k}={getattr(plant, k):g}" for k in ("J", "Fc", "Fv", "Fs", "vs", "sigma0", "sigma1")
                if getattr(plant, k) is not None and getattr(plant, k) != getattr(cfg.plant, k)]
        out += ", true plant " + (" ".join(diff) if diff else "= design's")
    return out
