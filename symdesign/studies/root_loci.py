"""The root-locus figures of the thesis's chapter 3, and the locus figure itself (docs/locus.md).

The thesis picked its loop gains by eye on three root-locus diagrams (5 % overshoot and the
shortest settling time it could reach):

==========  =========================================  =======================  ==========
figure      loop and method                            configuration            gain
==========  =========================================  =======================  ==========
3.1         velocity loop (pole placement)             ``velocity_settling``    Pv 50.975
3.27        position loop, settling time + overshoot   ``position_settling``    Pp 1500
3.30        position loop, ITAE                        ``position_settling``,   Pp 5000
                                                       ``method = "itae"``
==========  =========================================  =======================  ==========

:data:`THESIS_LOCI` holds them with the thesis's statements about them;
:func:`thesis_marks` gives the hand-picked gain to mark when a configuration is the
thesis's; :func:`locus_figure` draws a :class:`~symdesign.designs.locus.RootLocus` with the
spec region, and :func:`plot_locus` writes it (atomically, deterministic bytes).

Examples
--------
>>> from symdesign.config import load_config
>>> thesis_marks(load_config("examples/velocity_settling.toml"), "Pv")
{'thesis, Figure 3.1': 50.975}
>>> thesis_marks(load_config("examples/velocity_settling.toml", ["plant.J=0.003"]), "Pv")
{}
"""

from __future__ import annotations

import math
import os
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING

from symdesign.config import Config
from symdesign.designs.locus import SETTLING_RULES, RootLocus, spec_region

if TYPE_CHECKING:
    from matplotlib.figure import Figure

__all__ = ["ThesisLocus", "THESIS_LOCI", "thesis_marks", "is_thesis_config", "locus_figure", "plot_locus",
           "different_rules"]


@dataclass(frozen=True)
class ThesisLocus:
    """One of the thesis's root-locus figures: which design, which gain, what it says."""

    key: str
    figure: str
    title: str
    loop: str
    method: str
    gain: str
    value: float
    #: ``--set`` overrides of the loop's base configuration that make this design.
    overrides: tuple[str, ...]
    statement: str


THESIS_LOCI = (
    ThesisLocus("locus-velocity", "3.1", "velocity loop", "velocity", "settling", "Pv", 50.975, (),
                "The integrator moves the closed loop's poles to the right. The design asks for 5 % "
                "overshoot and the shortest settling time reachable, stated as 0.03 s; the gain "
                "that meets both is Pv = 50.975."),
    ThesisLocus("locus-position-settling", "3.27", "position loop, settling time and overshoot",
                "position", "settling", "Pp", 1500.0, (),
                "No further integrator is added for the position loop. For 5 % overshoot and a "
                "shortest settling time stated as 0.03 s, the gain is Pp = 1500."),
    ThesisLocus("locus-position-itae", "3.30", "position loop, ITAE", "position", "itae", "Pp", 5000.0,
                ("design.method=itae", "design.Pp=5000"),
                "With the ITAE placement, for 5 % overshoot and a shortest settling time stated "
                "as 0.01 s, the gain is Pp = 5000."),
)

# The thesis's axis and specs (docs/method.md, conventions).
_THESIS_NUMBERS = {"J": 0.0023, "Fc": 0.28, "Fv": 0.0176, "lam": 2.0, "Ts": 0.01, "PO": 0.05}
_THESIS_PV = 50.975


def is_thesis_config(cfg: Config) -> bool:
    """Whether ``cfg`` designs on the thesis's axis with its specs (``tanh``, ``lam = 2``,
    5 % overshoot, ``Ts = 0.01``) and, for the position loop, its ``Pv``.

    Examples
    --------
    >>> from symdesign.config import load_config
    >>> is_thesis_config(load_config("examples/position_settling.toml", ["design.Pv=60"]))
    False
    """
    n = cfg.numbers()
    same = all(math.isclose(float(n[k]), v, rel_tol=1e-12) for k, v in _THESIS_NUMBERS.items())
    if cfg.design.friction != "tanh" or not same:
        return False
    return cfg.design.loop == "velocity" or (cfg.design.Pv is not None
                                             and math.isclose(cfg.design.Pv, _THESIS_PV, rel_tol=1e-12))


def thesis_marks(cfg: Config, gain: str) -> dict[str, float]:
    """``{label: gain}`` of the thesis's hand-picked value of ``gain`` for ``cfg``'s loop and
    method when ``cfg`` is the thesis's (:func:`is_thesis_config`), else ``{}``."""
    if not is_thesis_config(cfg):
        return {}
    method = cfg.design.method if cfg.design.loop == "position" else "settling"
    for t in THESIS_LOCI:
        if t.loop == cfg.design.loop and t.method == method and t.gain == gain:
            return {f"thesis, Figure {t.figure}": t.value}
    if gain == "Pv" and cfg.design.loop == "position":
        return {"thesis, Figure 3.1": _THESIS_PV}
    return {}


def different_rules(po: float, ts: float, rules: tuple[str, ...] = SETTLING_RULES) -> list[dict]:
    """The spec regions of ``rules`` whose settling verticals differ (by more than 0.1 %).

    Examples
    --------
    >>> [round(r["sigma"], 1) for r in different_rules(0.05, 0.01)]
    [331.9, 413.7]
    """
    out: list[dict] = []
    for rule in rules:
        region = spec_region(po, ts, rule)
        if all(abs(region["sigma"] - r["sigma"]) > 1e-3 * r["sigma"] for r in out):
            out.append(region)
    return out


_MARK_STYLE = {"design": ("o", "tab:red"), "automatic tuning": ("s", "tab:green"), "thesis": ("D", "tab:purple")}


def _style(label: str) -> tuple[str, str]:
    for key, style in _MARK_STYLE.items():
        if label.startswith(key):
            return style
    return ("^", "tab:orange")


def locus_figure(rl: RootLocus, *, rules: tuple[str, ...] = SETTLING_RULES, title: str | None = None) -> Figure:
    """The locus ``rl`` on an Agg figure: branches, open-loop poles (x) and zeros (o),
    breakaway points, the spec region (the overshoot's damping lines and the settling
    verticals of each rule in ``rules`` whose vertical differs) and the poles at the
    design's, the automatic tuning's and any marked gain, each labelled with its value.

    Examples
    --------
    >>> from symdesign.config import load_config
    >>> from symdesign.designs.locus import root_locus
    >>> fig = locus_figure(root_locus(load_config("examples/velocity_settling.toml")))
    >>> fig.axes[0].get_xlabel()
    'Re s [1/s]'
    """
    import numpy as np
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    fig = Figure(figsize=(7.0, 5.5), layout="constrained")
    FigureCanvasAgg(fig)
    ax = fig.subplots()
    br = rl.branches
    for col in range(br.shape[1]):
        ax.plot(br[:, col].real, br[:, col].imag, color="tab:blue", linewidth=1.3,
                label=f"branches, {rl.gain} in [{rl.gain_range[0]:g}, {rl.gain_range[1]:g}]" if col == 0 else None)
    ax.plot([p.real for p in rl.open_loop_poles], [p.imag for p in rl.open_loop_poles], "x", color="k",
            markersize=8, label=f"poles at {rl.gain} = 0")
    if rl.zeros:
        ax.plot([z.real for z in rl.zeros], [z.imag for z in rl.zeros], "o", color="k", markerfacecolor="none",
                markersize=8, label="zeros: s = " + ", ".join(f"{z.real:.5g}" for z in rl.zeros))
    for k, p in rl.breakaway:
        if rl.gain_range[0] <= k <= rl.gain_range[1]:
            ax.plot([p.real], [p.imag], "*", color="tab:orange", markersize=11,
                    label=f"branches meet: {rl.gain} = {k:.5g}, s = {p.real:.5g}")
    marks = [rl.chosen] + ([rl.tuned] if rl.tuned is not None else []) + list(rl.marks)
    for i, m in enumerate(marks):
        marker, color = _style(m.label)
        ax.plot([p.real for p in m.poles], [p.imag for p in m.poles], marker, color=color,
                markerfacecolor="none" if i else color, markersize=8 + 2 * (len(marks) - 1 - i),
                markeredgewidth=1.5, linestyle="none", label=f"{m.label}: {rl.gain} = {m.gain:.5g}")
    # The view: everything drawn, then the spec region across it.
    pts = np.concatenate([br.ravel(), np.array([p for m in marks for p in m.poles], dtype=complex)])
    pts = pts[np.isfinite(pts)]
    re_lo, re_hi = float(min(pts.real.min(), 0.0)), float(max(pts.real.max(), 0.0))
    im_hi = float(max(abs(pts.imag).max(), 0.25 * (re_hi - re_lo), 1.0))
    pad = 0.08 * (re_hi - re_lo or 1.0)
    n = rl.config.numbers()
    regions = different_rules(float(n["PO"]), float(n["Ts"]), tuple(rules))
    x_lo = min(re_lo - pad, *(-1.15 * r["sigma"] for r in regions)) if regions else re_lo - pad
    zeta = regions[0]["zeta"] if regions else None
    if zeta is not None:
        reach = max(-x_lo, im_hi) * 2.0
        for sign in (1.0, -1.0):
            ax.plot([0.0, -zeta * reach], [0.0, sign * math.sqrt(1.0 - zeta * zeta) * reach], "--",
                    color="tab:gray", linewidth=1.0,
                    label=f"damping {zeta:.3f} ({100 * float(n['PO']):g} % overshoot)" if sign > 0 else None)
    for r, ls in zip(regions, ("-.", ":")):
        ax.axvline(-r["sigma"], color="tab:gray", linestyle=ls, linewidth=1.0,
                   label=f"settling {float(n['Ts']):g} s, {r['rule']} rule: Re s = {-r['sigma']:.4g}")
    ax.axhline(0.0, color="k", linewidth=0.5)
    ax.axvline(0.0, color="k", linewidth=0.5)
    ax.set_xlim(x_lo, re_hi + pad)
    ax.set_ylim(-1.1 * im_hi, 1.1 * im_hi)
    ax.set_xlabel("Re s [1/s]")
    ax.set_ylabel("Im s [1/s]")
    ax.grid(True, linewidth=0.5, alpha=0.5)
    ax.legend(loc="best", fontsize="x-small")
    ax.set_title(title or f"root locus of {rl.gain}, {rl.config.design.loop} loop")
    return fig


def plot_locus(rl: RootLocus, path: str | os.PathLike[str], *, rules: tuple[str, ...] = SETTLING_RULES,
               title: str | None = None) -> Path:
    """Draw :func:`locus_figure` into ``path`` (PNG, PDF or SVG by its extension).

    Examples
    --------
    >>> import tempfile
    >>> from symdesign.config import load_config
    >>> from symdesign.designs.locus import root_locus
    >>> rl = root_locus(load_config("examples/velocity_settling.toml"))
    >>> with tempfile.TemporaryDirectory() as folder:
    ...     plot_locus(rl, os.path.join(folder, "locus.svg")).read_bytes()[:5]
    b'<?xml'
    """
    from symdesign.sim.plots import check_plot_path, save_figure
    target, fmt = check_plot_path(path)
    return save_figure(locus_figure(rl, rules=rules, title=title), target, format=fmt)
