"""The figure of a design's robustness margins (``symdesign margins --plot``).

Four axes on an Agg canvas: the Bode magnitude and phase of each loop transfer
(outer loop broken at ``c``, continuous and digital inner loops broken at ``u``, from
:mod:`symdesign.designs.margins`), with the gain and phase crossovers marked; the
magnitudes of ``S`` and ``T`` of each loop with their peaks and the bandwidth marked;
and the Nyquist plot of the outer loop with the unit circle, the point ``-1`` and the
point nearest to it (the modulus margin).  Written atomically by
:func:`symdesign.sim.plots.save_figure`.

Examples
--------
>>> import os, tempfile
>>> from symdesign.config import load_config
>>> from symdesign.designs.evaluate import design
>>> d = design(load_config("examples/velocity_settling.toml"))
>>> with tempfile.TemporaryDirectory() as folder:
...     path = plot_margins(d, os.path.join(folder, "margins.png"))
...     path.read_bytes()[:4] == b"\\x89PNG"
True
"""

from __future__ import annotations

import os
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from symdesign.sim.plots import check_plot_path, save_figure

if TYPE_CHECKING:
    from matplotlib.figure import Figure

__all__ = ["margins_figure", "plot_margins"]

_LABELS = {"outer": "outer loop (at c)", "inner": "inner loop (at u)",
           "inner_digital": "digital inner loop (at u)"}


def _frequencies(loops) -> np.ndarray:
    """One log grid that covers every loop: up to the outer Nyquist frequency and past the inner poles."""
    top = []
    for L in loops.values():
        if L is None:
            continue
        if L.dt is not None:
            top.append(np.pi / L.dt)
        else:
            r = np.abs(np.roots(np.trim_zeros(np.asarray(L.den, float), "f")))
            top.append(10 * max(r.max(initial=0.0), 1.0))
    hi = max(top)
    return np.logspace(np.log10(hi) - 5, np.log10(hi), 2000)


def margins_figure(design, *, title: str | None = None) -> Figure:
    """The Bode diagram of each loop, ``|S|`` and ``|T|``, and the outer loop's Nyquist plot."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    from symdesign.designs.margins import design_loops, loop_margins

    loops = design_loops(design)
    w_all = _frequencies(loops)
    fig = Figure(figsize=(11.0, 8.0), layout="constrained")
    FigureCanvasAgg(fig)
    (ax_m, ax_s), (ax_p, ax_n) = fig.subplots(2, 2)
    for key, L in loops.items():
        if L is None:
            continue
        m = loop_margins(L)
        w = w_all if L.dt is None else w_all[w_all <= np.pi / L.dt]
        Lw = L.response(w)
        (line,) = ax_m.semilogx(w, 20 * np.log10(np.abs(Lw)), label=_LABELS[key])
        color = line.get_color()
        ax_p.semilogx(w, np.degrees(np.unwrap(np.angle(Lw))), color=color, label=_LABELS[key])
        if m.phase_margin_frequency is not None:
            ax_m.plot(m.phase_margin_frequency, 0.0, "o", color=color, markerfacecolor="none")
            ax_p.plot(m.phase_margin_frequency, _near(w, Lw, m.phase_margin_frequency), "o",
                      color=color, markerfacecolor="none")
        if m.gain_margin_frequency is not None and m.gain_margin_frequency > 0:
            ax_m.plot(m.gain_margin_frequency, -20 * np.log10(m.gain_margin), "s", color=color,
                      markerfacecolor="none")
        S = 1.0 / (1.0 + Lw)
        T = Lw / (1.0 + Lw)
        ax_s.semilogx(w, 20 * np.log10(np.abs(S)), color=color, label=f"|S|, {_LABELS[key]}")
        ax_s.semilogx(w, 20 * np.log10(np.abs(T)), "--", color=color, label=f"|T|, {_LABELS[key]}")
        if m.modulus_margin_frequency is not None and m.modulus_margin_frequency > 0:
            ax_s.plot(m.modulus_margin_frequency, 20 * np.log10(m.peak_sensitivity), "^", color=color)
        if m.bandwidth is not None:
            ax_s.plot(m.bandwidth, 20 * np.log10(abs(T[0])) - 3.0, "v", color=color)
    ax_m.axhline(0.0, color="k", linewidth=0.6)
    ax_p.axhline(-180.0, color="k", linewidth=0.6)
    ax_m.set_ylabel("|L| [dB]")
    ax_p.set_ylabel("arg L [deg]")
    ax_p.set_xlabel("frequency [rad/s]")
    ax_s.set_ylabel("|S|, |T| [dB]")
    ax_s.set_xlabel("frequency [rad/s]")
    ax_m.set_title("loop transfers (o gain crossover, □ phase crossover)", fontsize="small")
    ax_s.set_title("sensitivities (▲ peak |S|, ▼ bandwidth of T)", fontsize="small")
    _nyquist(ax_n, loops["outer"])
    for ax in (ax_m, ax_p, ax_s, ax_n):
        ax.grid(True, linewidth=0.5, alpha=0.5)
    ax_m.legend(loc="best", fontsize="x-small")
    ax_s.legend(loc="best", fontsize="x-small")
    if title:
        fig.suptitle(title)
    return fig


def _near(w, Lw, wc: float) -> float:
    """The unwrapped phase at ``wc`` (the plotted curve's branch)."""
    unwrapped = np.degrees(np.unwrap(np.angle(Lw)))
    return float(np.interp(wc, w, unwrapped))


def _nyquist(ax, L) -> None:
    ax.set_title("Nyquist plot of the outer loop", fontsize="small")
    ax.set_xlabel("Re L")
    ax.set_ylabel("Im L")
    t = np.linspace(0.0, 2 * np.pi, 400)
    ax.plot(np.cos(t), np.sin(t), ":", color="0.5", linewidth=0.8, label="|L| = 1")
    ax.plot(-1.0, 0.0, "k+", markersize=10, label="-1")
    if L is None:
        ax.text(0.5, 0.5, "pole placement: no outer feedback loop", ha="center", transform=ax.transAxes)
        return
    from symdesign.designs.margins import loop_margins
    m = loop_margins(L)
    w = np.linspace(0.0, np.pi / L.dt, 2000)
    Lw = L.response(w)
    ax.plot(Lw.real, Lw.imag, label="L(e^{jwT}), 0 <= w <= pi/T")
    ax.plot(Lw.real, -Lw.imag, "--", linewidth=0.8, label="mirror (negative frequencies)")
    if m.modulus_margin_frequency is not None:
        p = complex(L.response(m.modulus_margin_frequency))
        ax.plot([-1.0, p.real], [0.0, p.imag], "r-", linewidth=1.0,
                label=f"modulus margin {m.modulus_margin:.3g}")
    ax.set_aspect("equal", adjustable="datalim")
    ax.legend(loc="upper right", fontsize="x-small")


def plot_margins(design, path: str | os.PathLike[str], *, title: str | None = None) -> Path:
    """Draw :func:`margins_figure` of ``design`` into ``path`` (PNG, PDF or SVG); return the path."""
    target, fmt = check_plot_path(path)
    return save_figure(margins_figure(design, title=title), target, format=fmt)
