"""What a robustness sweep found: distributions, the fraction meeting the specs, worst cases, a figure.

:func:`summarize` reads a :class:`~symdesign.sweep.run.SweepResult` into plain data (what
``symdesign sweep --json`` prints); :func:`format_summary` is the text the command
prints; :func:`sweep_figure` / :func:`plot_sweep` draw the metrics against the varied
parameters.

* ``distribution``: per metric of :data:`~symdesign.sim.metrics.METRIC_KEYS`, over the
  samples where it applies (``n`` of them): ``min``, ``p5``, ``p50``, ``p95``, ``max``.
  Percentiles are sample values (numpy's ``inverted_cdf``), so a settling time that
  never came (``inf``) stays ``inf`` instead of poisoning an interpolation;
  ``not_finite`` counts those.
* ``meets_specs``: the fraction of all samples that meet the specs (see
  :class:`~symdesign.sweep.run.SweepSpec`); ``failed``: samples whose simulation stopped.
* ``worst``: per headline metric (:data:`HEADLINE`: settling time, overshoot, peak
  force, and ``iae`` as the tracking error), the ``k`` samples with the largest value,
  with their parameters.

Examples
--------
>>> import numpy as np
>>> distribution([3.0, 1.0, float("inf"), 2.0])["p50"], distribution([])["n"]
(2.0, 0)
"""

from __future__ import annotations

import math
import os
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from symdesign.sim.metrics import METRIC_KEYS

if TYPE_CHECKING:
    from matplotlib.figure import Figure

    from symdesign.sweep.run import SweepResult

__all__ = ["HEADLINE", "distribution", "summarize", "format_summary", "sweep_figure", "plot_sweep"]

#: The metrics of the worst-case lists and the figure (``iae``: the tracking error).
HEADLINE = ("settling_time", "overshoot", "peak_force", "iae")
_PERCENTILES = (("p5", 5), ("p50", 50), ("p95", 95))


def distribution(values: list[Any]) -> dict[str, Any]:
    """``n``, ``not_finite``, ``min``, ``p5``, ``p50``, ``p95``, ``max`` of the values that are not None."""
    x = np.array([float(v) for v in values if v is not None and not math.isnan(float(v))])
    out: dict[str, Any] = {"n": int(x.size), "not_finite": int(np.sum(~np.isfinite(x)))}
    if x.size == 0:
        return {**out, "min": None, **{k: None for k, _ in _PERCENTILES}, "max": None}
    out["min"] = float(np.min(x))
    for key, q in _PERCENTILES:
        out[key] = float(np.percentile(x, q, method="inverted_cdf"))
    out["max"] = float(np.max(x))
    return out


def summarize(result: SweepResult, *, worst: int = 5) -> dict[str, Any]:
    """Plain data of the sweep's findings (the keys of ``symdesign sweep --json``)."""
    spec = result.spec
    names = [v.name for v in spec.vary]
    meets = result.column("meets_specs")
    errors = result.column("error")
    dist = {key: distribution(result.column(key)) for key in METRIC_KEYS}
    worst_cases: dict[str, list[dict[str, Any]]] = {}
    for key in HEADLINE:
        j = result.columns.index(key)
        rows = [r for r in result.rows if r[j] is not None and not math.isnan(r[j])]
        rows.sort(key=lambda r: (-r[j], r[0]))
        worst_cases[key] = [{"sample": r[0], **{n: r[1 + k] for k, n in enumerate(names)},
                             "value": r[j]} for r in rows[:worst]]
    return {
        "samples": spec.samples, "computed": result.computed, "seconds": result.seconds,
        "seed": spec.seed, "vary": {v.name: [v.lo, v.hi] for v in spec.vary},
        "scenario": {"disturbance": spec.scenario.disturbance, "duration": spec.scenario.duration,
                     "inner": spec.scenario.inner},
        "specs": spec.specs, "meets_specs": sum(meets) / len(meets),
        "failed": sum(1 for e in errors if e), "distribution": dist, "worst": worst_cases,
        "out": result.out,
    }


def _g(x: Any) -> str:
    return "-" if x is None else format(x, ".5g")


def format_summary(summary: dict[str, Any]) -> str:
    """The text ``symdesign sweep`` prints."""
    sc, sp = summary["scenario"], summary["specs"]
    ranges = ", ".join(f"{k} in [{_g(a)}, {_g(b)}]" for k, (a, b) in summary["vary"].items())
    lines = [f"sweep: {summary['samples']} samples (seed {summary['seed']}; {ranges}); disturbance "
             f"{sc['disturbance']}, {_g(sc['duration'])} s, {sc['inner']} inner loop; "
             f"{summary['computed']} simulated in {summary['seconds']:.3g} s"]
    lines.append(f"meets specs (settling time <= {_g(sp['settling_time'])} s, overshoot <= "
                 f"{_g(sp['overshoot'])} %): {100 * summary['meets_specs']:.1f} % of samples"
                 + (f"; {summary['failed']} simulations failed" if summary["failed"] else ""))
    head = f"{'metric':<20}{'n':>6}" + "".join(f"{k:>13}" for k in ("min", "p5", "p50", "p95", "max"))
    lines.append(head)
    for key, d in summary["distribution"].items():
        lines.append(f"{key:<20}{d['n']:>6}" + "".join(f"{_g(d[k]):>13}"
                                                      for k in ("min", "p5", "p50", "p95", "max")))
    for key, cases in summary["worst"].items():
        if not cases:
            continue
        lines.append(f"worst {key}:")
        for c in cases:
            params = "  ".join(f"{k}={_g(v)}" for k, v in c.items() if k not in ("sample", "value"))
            lines.append(f"  sample {c['sample']:>6}  {key} = {_g(c['value'])}   {params}")
    if summary["out"]:
        lines.append(f"table: {summary['out']}")
    return "\n".join(lines)


def sweep_figure(result: SweepResult) -> Figure:
    """Rows: the :data:`HEADLINE` metrics; columns: a histogram, then the metric against each
    varied parameter (green: meets the specs, red: does not).  Non-finite values are left out."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    names = [v.name for v in result.spec.vary]
    meets = np.array(result.column("meets_specs"), dtype=bool)
    fig = Figure(figsize=(3.2 * (1 + len(names)), 2.4 * len(HEADLINE)), layout="constrained")
    FigureCanvasAgg(fig)
    axes = fig.subplots(len(HEADLINE), 1 + len(names), squeeze=False)
    for r, key in enumerate(HEADLINE):
        y = np.array([np.nan if v is None else float(v) for v in result.column(key)])
        ok = np.isfinite(y)
        axes[r, 0].hist(y[ok], bins=max(5, min(40, int(np.sqrt(ok.sum())) + 1)), color="0.5")
        axes[r, 0].set_ylabel(key)
        for c, name in enumerate(names, start=1):
            x = np.array(result.column(name), dtype=float)
            ax = axes[r, c]
            ax.scatter(x[ok & meets], y[ok & meets], s=8, color="tab:green", label="meets specs")
            ax.scatter(x[ok & ~meets], y[ok & ~meets], s=8, color="tab:red", label="does not")
            if r == len(HEADLINE) - 1:
                ax.set_xlabel(name)
        if r == len(HEADLINE) - 1:
            axes[r, 0].set_xlabel("value")
    for ax in axes.ravel():
        ax.grid(True, linewidth=0.5, alpha=0.5)
    axes[0, min(1, len(names))].legend(loc="best", fontsize="small")
    fig.suptitle(f"sweep: {result.spec.samples} samples, {100 * float(np.mean(meets)):.1f} % meet the specs")
    return fig


def plot_sweep(result: SweepResult, path: str | os.PathLike[str]) -> Path:
    """Draw :func:`sweep_figure` into ``path`` (PNG, PDF or SVG by its extension, atomically);
    return the path."""
    from symdesign.sim.plots import check_plot_path, save_figure
    target, fmt = check_plot_path(path)
    return save_figure(sweep_figure(result), target, format=fmt)
