"""Plain-text formatting shared by the commands: polynomials, metric tables, plant labels."""

from __future__ import annotations

from typing import Any

__all__ = ["fmt_poly", "metrics_table", "plant_label", "margins_block", "compensator_line"]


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


#: Row labels of :func:`margins_block`, with their units.
_MARGIN_ROWS = (("gain_margin", "gain margin", ""), ("gain_margin_frequency", "  at", " rad/s"),
                ("phase_margin", "phase margin", " deg"), ("phase_margin_frequency", "  at", " rad/s"),
                ("modulus_margin", "modulus margin 1/Ms", ""),
                ("modulus_margin_frequency", "  at", " rad/s"), ("delay_margin", "delay margin", " s"),
                ("peak_sensitivity", "peak |S| (Ms)", ""),
                ("peak_complementary_sensitivity", "peak |T| (Mt)", ""),
                ("bandwidth", "bandwidth (-3 dB of T)", " rad/s"))
_MARGIN_LOOPS = (("outer", "outer (at c)"), ("inner", "inner (at u)"), ("inner_digital", "digital inner"))


def margins_block(margins: dict[str, dict[str, Any]]) -> str:
    """The margins of every loop in one block: one column per loop, ``-`` where none exists.

    Examples
    --------
    >>> row = dict.fromkeys(k for k, _, _ in _MARGIN_ROWS)
    >>> print(margins_block({"outer": {**row, "gain_margin": 2.0}, "inner": row}).splitlines()[1])
      gain margin                              2             -
    """
    loops = [(k, label) for k, label in _MARGIN_LOOPS if k in margins]
    lines = ["  margins" + " " * 23 + "".join(f"{label:>14}" for _, label in loops)]
    for key, label, unit in _MARGIN_ROWS:
        cells = []
        for k, _ in loops:
            v = margins[k][key]
            cells.append(f"{'-' if v is None else format(v, '.5g'):>14}")
        lines.append(f"  {(label + unit):<28}" + "".join(cells))
    return "\n".join(lines)


def compensator_line(data: dict[str, Any]) -> str:
    """One line on the compensator ``1/Dc``: its poles in ``z`` and whether it is stable.

    Examples
    --------
    >>> compensator_line({"controller_poles": [[-0.191597, 0.0]], "controller_stable": True})
    '  compensator 1/Dc: stable, poles z = -0.1916'
    >>> compensator_line({"controller_poles": [], "controller_stable": True})
    '  compensator: none (pole placement, c = r)'
    """
    poles = data["controller_poles"]
    if not poles:
        return "  compensator: none (pole placement, c = r)"
    text = ", ".join(f"{re:.4g}" + (f"{im:+.4g}j" if abs(im) > 1e-12 else "") for re, im in poles)
    if data["controller_stable"]:
        return f"  compensator 1/Dc: stable, poles z = {text}"
    return (f"  compensator 1/Dc: UNSTABLE, poles z = {text} (outside the unit circle): it diverges when "
            "the loop opens or saturates; see docs/margins.md")
