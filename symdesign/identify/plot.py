"""The figure of ``symdesign identify --plot``: measured and refitted response, and the
identified friction curve with its 95 % band (Matplotlib, imported when called)."""

from __future__ import annotations

import numpy as np

from symdesign.identify.estimate import Identification, friction_curve
from symdesign.identify.trace import MeasuredTrace

__all__ = ["plot_identification"]


def plot_identification(tr: MeasuredTrace, est: Identification, path: str, *, draws: int = 200) -> None:
    """Write the figure to ``path`` (.png, .pdf or .svg).

    The band is the 2.5–97.5 % range of the friction curve over parameter draws from the
    estimate's covariance.
    """
    import io

    import matplotlib
    matplotlib.use("Agg")
    from matplotlib.figure import Figure

    from symdesign.fileio import write_bytes
    fig = Figure(figsize=(10, 4))
    ax1, ax2 = fig.subplots(1, 2)
    meas = tr.v if est.channel == "v" else tr.q
    ax1.plot(tr.t, meas, lw=0.8, color="0.5", label=f"measured {est.channel}")
    ref = est.refit
    for w in range(ref["idx"].shape[0]):
        m = ref["mask"][w]
        ax1.plot(tr.t[ref["idx"][w][m]], ref["sim"][w][m], lw=1.0, color="C0",
                 label="refitted (slip windows)" if w == 0 else None)
    ax1.set_xlabel("t [s]")
    ax1.set_ylabel(est.channel)
    ax1.legend(loc="best")
    vel = tr.v if tr.has_v else np.gradient(tr.q, tr.t)
    vmax = float(np.max(np.abs(vel))) or 1.0
    vv = np.linspace(-vmax, vmax, 401)
    vv = vv[vv != 0]
    names = list(est.params)[: est.covariance.shape[0]]
    mean = np.array([est.params[n] if n != "Fs" else est.params["Fs"] - est.params["Fc"] for n in names])
    rng = np.random.default_rng(0)
    samples = rng.multivariate_normal(mean, est.covariance, size=draws, check_valid="ignore")
    curves = []
    for s in samples:
        p = dict(zip(names, s))
        if "Fs" in p:
            p["Fs"] = p["Fc"] + p["Fs"]
            p["vs"] = abs(p["vs"]) or 1e-12
        curves.append(friction_curve(est.model, p, vv))
    lo, hi = np.percentile(curves, [2.5, 97.5], axis=0)
    ax2.fill_between(vv, lo, hi, color="C1", alpha=0.3, label="95 % band")
    ax2.plot(vv, friction_curve(est.model, est.params, vv), color="C1", label=f"{est.model} fit")
    ax2.set_xlabel("v")
    ax2.set_ylabel("friction F(v)")
    ax2.legend(loc="best")
    fig.tight_layout()
    buf = io.BytesIO()
    fig.savefig(buf, format=str(path).rsplit(".", 1)[-1].lower())
    write_bytes(path, buf.getvalue(), what="figure")
