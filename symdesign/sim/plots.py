"""Figures of simulated runs, in the layout of the thesis's figures.

Two stacked axes sharing the time axis: the response (reference ``r`` and output
``y`` against ``t``; the sampled output ``y_k`` as markers) and, below, the tracking
error ``e = r - y``.  :func:`plot_compare` overlays several runs (the four cases of
docs/method.md §7) on the same two axes, with a legend.

matplotlib is imported inside the functions, so importing symdesign stays light; the
figures are drawn on an Agg canvas (no display, no pyplot global state).  Files (PNG,
PDF or SVG, by the extension) are written atomically by :mod:`symdesign.fileio` (a
temporary file in the target folder, then ``os.replace``; only over a regular file)
and without the matplotlib version or a date in their metadata, so the same run
gives the same bytes.

Examples
--------
>>> import os, tempfile
>>> import numpy as np
>>> from symdesign.sim.trajectory import Trajectory
>>> t = np.linspace(0.0, 0.1, 1001)
>>> y = 1.0 - np.exp(-t / 0.01)
>>> zero, one = np.zeros_like(t), np.ones_like(t)
>>> k = slice(None, None, 100)
>>> traj = Trajectory(loop="velocity", T=0.01, t=t, r=one, y=y, c=one, u=one, q=zero, v=y,
...                   d=zero, friction=zero, mode=np.ones(t.size, dtype=int),
...                   tk=t[k], rk=one[k], yk=y[k], ck=one[k], uk=one[k], qk=zero[k], vk=y[k])
>>> with tempfile.TemporaryDirectory() as folder:
...     path = plot_response(traj, os.path.join(folder, "step.png"), title="velocity step")
...     path.read_bytes()[:8] == b"\\x89PNG\\r\\n\\x1a\\n"
True
>>> [ax.get_ylabel() for ax in response_figure(traj).axes]
['velocity', 'error e = r - y']
"""

from __future__ import annotations

import contextlib
import os
from collections.abc import Mapping
from pathlib import Path
from typing import TYPE_CHECKING

from symdesign.errors import ConfigError
from symdesign.fileio import atomic_open, check_target
from symdesign.sim.trajectory import Trajectory

if TYPE_CHECKING:
    from matplotlib.figure import Figure

__all__ = ["response_figure", "compare_figure", "plot_response", "plot_compare", "save_png", "save_figure",
           "check_plot_path", "PLOT_FORMATS"]

#: The figure formats ``--plot`` writes, chosen by the file's extension.
PLOT_FORMATS = ("png", "pdf", "svg")
# No tool version nor date in the files: the same run gives the same bytes.
_METADATA = {"png": {"Software": None},
             "pdf": {"Creator": None, "Producer": None, "CreationDate": None},
             "svg": {"Creator": None, "Date": None}}

_FIGSIZE = (7.0, 5.0)
_DPI = 120
# More sample markers than this would hide the line they sit on.
_MAX_MARKERS = 150


def response_figure(traj: Trajectory, *, title: str | None = None) -> Figure:
    """The response and error axes of one run, as a matplotlib ``Figure``.

    Top axes: ``r`` (dashed) and the dense ``y``, with the samples ``(tk, yk)`` as
    markers (at most 150 of them: a long run marks 1 sample in n and says so in
    the legend).  Bottom axes: the dense error ``r - y``.
    """
    fig, (ax_y, ax_e) = _two_axes(traj.loop, title)
    ax_y.plot(traj.t, traj.r, "k--", linewidth=1.0, label="reference r")
    (line,) = ax_y.plot(traj.t, traj.y, linewidth=1.2, label="output y")
    every = max(1, -(-len(traj.tk) // _MAX_MARKERS))  # long runs: a marker every few samples
    label = "samples y(kT)" if every == 1 else f"samples y(kT), 1 in {every}"
    ax_y.plot(traj.tk, traj.yk, "o", markersize=3, markerfacecolor="none", markevery=every,
              color=line.get_color(), label=label)
    ax_e.plot(traj.t, traj.error, linewidth=1.2, color=line.get_color(), label="error e")
    ax_y.legend(loc="best", fontsize="small")
    return fig


def compare_figure(trajs: Mapping[str, Trajectory], *, title: str | None = None) -> Figure:
    """Several runs overlaid on the response and error axes, one colour and legend entry each.

    The reference of the first run is drawn once (dashed); a run whose reference differs
    from it gets its own dotted reference line.
    """
    if not trajs:
        raise ConfigError("plot_compare needs at least one trajectory, got none")
    import numpy as np

    runs = list(trajs.items())
    first = runs[0][1]
    fig, (ax_y, ax_e) = _two_axes(first.loop, title)
    ax_y.plot(first.t, first.r, "k--", linewidth=1.0, label="reference r")
    for name, traj in runs:
        (line,) = ax_y.plot(traj.t, traj.y, linewidth=1.2, label=name)
        same_r = np.shape(traj.r) == np.shape(first.r) and np.allclose(traj.r, first.r) \
            and np.allclose(traj.t, first.t)
        if not same_r:
            ax_y.plot(traj.t, traj.r, ":", linewidth=1.0, color=line.get_color())
        ax_e.plot(traj.t, traj.error, linewidth=1.2, color=line.get_color(), label=name)
    ax_y.legend(loc="best", fontsize="small")
    return fig


def plot_response(traj: Trajectory, path: str | os.PathLike[str], *, title: str | None = None) -> Path:
    """Draw :func:`response_figure` of ``traj`` into ``path`` (PNG, PDF or SVG, by its
    extension: see :func:`check_plot_path`); return the path."""
    target, fmt = check_plot_path(path)
    return save_figure(response_figure(traj, title=title), target, format=fmt)


def plot_compare(
    trajs: Mapping[str, Trajectory], path: str | os.PathLike[str], *, title: str | None = None
) -> Path:
    """Draw :func:`compare_figure` of the named runs (e.g. ``"case 1"``..``"case 4"``) into ``path``."""
    target, fmt = check_plot_path(path)
    return save_figure(compare_figure(trajs, title=title), target, format=fmt)


def check_plot_path(path: str | os.PathLike[str]) -> tuple[Path, str]:
    """``(path, format)`` if a figure may be written to ``path``, else raise.

    The format is the extension's, one of :data:`PLOT_FORMATS` (any case); the folder
    must exist and the target be absent or a regular file
    (:func:`symdesign.fileio.check_target`).  Call it before a long computation, so a
    bad ``--plot`` fails at once.

    Raises
    ------
    ConfigError
        Naming the path and what would be valid.

    Examples
    --------
    >>> check_plot_path("step.svg")
    (PosixPath('step.svg'), 'svg')
    >>> check_plot_path("step.jpg")
    Traceback (most recent call last):
    ...
    symdesign.errors.ConfigError: cannot write the plot 'step.jpg': unknown extension '.jpg'; \
give a file name ending in .png, .pdf or .svg
    """
    target = check_target(path, what="plot")
    ext = target.suffix.lower()
    if ext.lstrip(".") not in PLOT_FORMATS:
        got = f"unknown extension {target.suffix!r}" if target.suffix else "no extension"
        raise ConfigError(f"cannot write the plot {str(target)!r}: {got}; give a file name ending in "
                          + ", ".join(f".{f}" for f in PLOT_FORMATS[:-1]) + f" or .{PLOT_FORMATS[-1]}")
    return target, ext.lstrip(".")


def save_png(fig: Figure, path: str | os.PathLike[str]) -> Path:
    """Write ``fig`` as PNG to ``path`` atomically, with deterministic metadata.

    The bytes go to a temporary file in the same folder, which then replaces ``path``
    in one step, so a reader never sees a half-written file
    (:func:`symdesign.fileio.atomic_open`).  Raises
    :class:`~symdesign.errors.ConfigError` when the folder does not exist or ``path``
    is not a regular file (a device, a FIFO, a folder).
    """
    return save_figure(fig, path, format="png")


def save_figure(fig: Figure, path: str | os.PathLike[str], *, format: str | None = None) -> Path:
    """Write ``fig`` to ``path`` atomically as ``format`` (default: by the extension), with
    deterministic metadata: the same figure gives the same bytes.

    ``format`` is one of :data:`PLOT_FORMATS`; see :func:`save_png` for the writing.

    >>> import tempfile
    >>> from matplotlib.figure import Figure
    >>> with tempfile.TemporaryDirectory() as folder:
    ...     path = save_figure(Figure(), os.path.join(folder, "empty.svg"))
    ...     path.read_bytes()[:5]
    b'<?xml'
    """
    if format is None:
        target, format = check_plot_path(path)
    elif format not in PLOT_FORMATS:
        raise ConfigError(f"unknown plot format {format!r}; choose one of {', '.join(PLOT_FORMATS)}")
    else:
        target = check_target(path, what="plot")
    with contextlib.ExitStack() as stack:
        if format == "svg":
            # SVG element ids are salted with a random UUID unless a salt is set.
            import matplotlib

            stack.enter_context(matplotlib.rc_context({"svg.hashsalt": "symdesign"}))
        fh = stack.enter_context(atomic_open(target, what="plot"))
        fig.savefig(fh, format=format, dpi=_DPI, metadata=_METADATA[format])
    return target


def _two_axes(loop: str, title: str | None):
    """A fresh Agg figure with the response axes above the error axes (shared time)."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    fig = Figure(figsize=_FIGSIZE, layout="constrained")
    FigureCanvasAgg(fig)
    ax_y, ax_e = fig.subplots(2, 1, sharex=True)
    ax_y.set_ylabel(loop)
    ax_e.set_ylabel("error e = r - y")
    ax_e.set_xlabel("time t [s]")
    for ax in (ax_y, ax_e):
        ax.grid(True, linewidth=0.5, alpha=0.5)
    ax_e.axhline(0.0, color="k", linewidth=0.6)
    if title:
        fig.suptitle(title)
    return fig, (ax_y, ax_e)
