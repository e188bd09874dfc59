"""``J``, ``Fc``, ``Fv`` (and ``Fs``, ``vs``) from a measured trace, with 95 % intervals.

The method (docs/identification.md) integrates the equation of motion between samples:

1. **Slip phases.**  The intervals where the axis moves one way are found from the data
   (the sign of ``q``'s increments, with short runs of equal encoder counts bridged, or of
   ``v`` beyond its noise), and a margin of samples is dropped at each end.  Sticking,
   where the friction force is whatever holds the axis and no friction model applies,
   never enters the fit, so it cannot bias ``Fc``.
2. **Windows.**  Each slip phase is cut into windows of about :data:`WINDOW` samples.
   In a window moving in direction ``s`` the model is ``J v' = u - s g(v) - Fv v`` with
   ``u`` held between samples and ``g = Fc`` (Coulomb) or ``Fc + (Fs - Fc)
   exp(-(v/vs)^2)`` (Stribeck; the LuGre curve in steady sliding).  It is integrated
   from the window's first sample — exactly for Coulomb friction (the linear motion
   between samples in closed form), with RK4 at :data:`SUBSTEPS` steps per sample
   interval for the Stribeck curve — from an initial velocity (and position) fitted per
   window.
3. **Output error.**  The simulated ``q`` and/or ``v`` at the samples are fitted to the
   measured ones (:func:`scipy.optimize.least_squares`): the measured position is never
   differentiated, and quantization and velocity noise stay in the residual where they
   belong.  The intervals are the Gauss–Newton covariance ``s^2 (J^T J)^{-1}`` (the
   windows' initial states included) with Student's t quantile.

Examples
--------
>>> import numpy as np
>>> from symdesign.identify.trace import MeasuredTrace
>>> t = np.arange(400) * 1e-3
>>> u = np.where((t // 0.1) % 2 == 0, 0.6, -0.6)
>>> tr = MeasuredTrace(t=t, u=u, q=None, v=simulate_slip(t, u, 0.0023, 0.28, 0.0176))
>>> est = identify(tr)
>>> est.model, round(est.params["Fc"], 3), round(est.params["J"], 5)
('coulomb', 0.28, 0.0023)
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from symdesign.identify.trace import MeasuredTrace, TraceError

__all__ = ["MODELS", "WINDOW", "SUBSTEPS", "Identification", "identify", "simulate_slip",
           "friction_curve"]

#: The friction models ``identify --model`` fits.
MODELS = ("coulomb", "stribeck", "lugre")
#: Samples per fitted window (more when a trace has many slip samples, so at most
#: :data:`MAX_WINDOWS` windows are fitted).
WINDOW = 40
MAX_WINDOWS = 250
#: RK4 steps per sample interval.
SUBSTEPS = 4
#: Samples dropped at each end of a slip phase (where the axis may already be sticking).
MARGIN = 2
#: Runs of equal encoder counts bridged inside a slip phase (a slow axis between counts).
GAP = 3
#: The confidence level of the intervals.
LEVEL = 0.95


@dataclass
class Identification:
    """The estimate: ``params`` (``J``, ``Fc``, ``Fv`` [, ``Fs``, ``vs``, ``sigma0``,
    ``sigma1``]), their 95 % intervals ``ci95``, the residual's RMS, the trace's samples."""

    model: str
    params: dict[str, float]
    ci95: dict[str, list[float]]
    residual_rms: float
    samples: int
    fitted_samples: int
    channel: str
    method: str
    notes: list[str] = field(default_factory=list)
    covariance: np.ndarray | None = None
    refit: dict[str, Any] = field(default_factory=dict)

    def to_json(self) -> dict[str, Any]:
        """``{"model", "J", "Fc", "Fv", [further parameters], "ci95", "residual_rms", "samples"}``."""
        out: dict[str, Any] = {"model": self.model}
        out.update(self.params)
        out["ci95"] = {k: list(v) for k, v in self.ci95.items()}
        out["residual_rms"] = self.residual_rms
        out["samples"] = self.samples
        return out

    def plant_toml(self) -> str:
        """A ``[plant]`` table of the estimate (``model`` left out for Coulomb, the default)."""
        lines = ["# Identified by symdesign identify: " + self.method, "[plant]"]
        for k in ("J", "Fc", "Fv"):
            lines.append(f"{k} = {self.params[k]!r}")
        if self.model != "coulomb":
            lines.append(f'model = "{self.model}"')
            for k in ("Fs", "vs", "sigma0", "sigma1"):
                if k in self.params:
                    lines.append(f"{k} = {self.params[k]!r}")
        return "\n".join(lines) + "\n"


def friction_curve(model: str, p: dict[str, float], v: np.ndarray) -> np.ndarray:
    """The steady sliding friction ``F(v)`` of ``model`` with parameters ``p``.

    Examples
    --------
    >>> friction_curve("coulomb", {"Fc": 0.28, "Fv": 0.0176}, np.array([-1.0, 1.0])).round(4).tolist()
    [-0.2976, 0.2976]
    """
    v = np.asarray(v, dtype=float)
    g = np.full_like(v, p["Fc"])
    if model != "coulomb":
        g = p["Fc"] + (p["Fs"] - p["Fc"]) * np.exp(-(v / p["vs"]) ** 2)
    return np.sign(v) * g + p["Fv"] * v


def simulate_slip(t: np.ndarray, u: np.ndarray, J: float, Fc: float, Fv: float, *,
                  Fs: float | None = None, vs: float | None = None, substeps: int = 50
                  ) -> np.ndarray:
    """Velocity of ``J v' = u - F(v)`` from rest with true sticking (Coulomb or Stribeck
    friction, ``u`` held between samples): a reference for tests and examples.

    Examples
    --------
    >>> t = np.arange(5) * 0.01
    >>> simulate_slip(t, np.full(5, 0.1), 0.0023, 0.28, 0.0176).tolist()   # below Fc: stuck
    [0.0, 0.0, 0.0, 0.0, 0.0]
    """
    Fs = Fc if Fs is None else Fs
    v = np.zeros(len(t))
    x = 0.0
    for k in range(len(t) - 1):
        h = (t[k + 1] - t[k]) / substeps
        for _ in range(substeps):
            if x == 0.0 and abs(u[k]) <= Fs:
                continue
            s = math.copysign(1.0, x if x != 0.0 else u[k])
            g = Fc if vs is None else Fc + (Fs - Fc) * math.exp(-(x / vs) ** 2)
            xn = x + h * (u[k] - s * g - Fv * x) / J
            x = 0.0 if (x != 0.0 and xn * x < 0.0) else xn
        v[k + 1] = x
    return v


# ----------------------------------------------------------------------- slip phases

def _runs(sign: np.ndarray) -> list[tuple[int, int, int]]:
    """``(start, stop, s)`` of maximal runs of equal non-zero ``sign`` (stop exclusive)."""
    out, k, n = [], 0, len(sign)
    while k < n:
        if sign[k] == 0:
            k += 1
            continue
        j = k
        while j < n and sign[j] == sign[k]:
            j += 1
        out.append((k, j, int(sign[k])))
        k = j
    return out


def _noise(x: np.ndarray) -> float:
    """A robust noise level of ``x``: the MAD of its second differences, scaled to a white sigma."""
    d2 = np.diff(x, 2)
    return float(1.4826 * np.median(np.abs(d2 - np.median(d2))) / math.sqrt(6.0)) if len(d2) else 0.0


def slip_intervals(tr: MeasuredTrace) -> np.ndarray:
    """The direction ``s_k`` (+1, -1 or 0: at rest or unsure) of each interval ``[t_k, t_k+1]``."""
    n = tr.samples - 1
    if tr.has_v:
        v = tr.v
        thr = 3.0 * _noise(v) + 1e-12 * max(1.0, float(np.max(np.abs(v))))
        sv = np.where(v > thr, 1, np.where(v < -thr, -1, 0))
        sign = np.where(sv[:-1] == sv[1:], sv[:-1], 0)
        if tr.has_q:
            dq = np.sign(np.diff(tr.q))
            sign = np.where((dq == sign) | (dq == 0), sign, 0)
        return sign.astype(int)
    dq = np.sign(np.diff(tr.q)).astype(int)
    sign = dq.copy()
    # Bridge short runs of equal counts between moves of one direction.
    k = 0
    while k < n:
        if sign[k] != 0:
            k += 1
            continue
        j = k
        while j < n and sign[j] == 0:
            j += 1
        if 0 < k and j < n and j - k <= GAP and sign[k - 1] == sign[j]:
            sign[k:j] = sign[j]
        k = j
    return sign


def _windows(sign: np.ndarray, window: int) -> list[tuple[int, int, int]]:
    """``(first sample, last sample, s)`` of the fitted windows (inclusive sample indices)."""
    out = []
    for a, b, s in _runs(sign):
        a, b = a + MARGIN, b - MARGIN           # intervals a..b-1 -> samples a..b
        if b - a < 4:
            continue
        k = a
        while k < b:
            e = min(k + window, b)
            if b - e < window // 2:
                e = b
            out.append((k, e, s))
            k = e
    return out


# -------------------------------------------------------------------------- the fit

class _Problem:
    """The windows' simulation and residual, vectorized over windows."""

    def __init__(self, tr: MeasuredTrace, model: str, wins: list[tuple[int, int, int]]):
        self.model, self.tr = model, tr
        self.nw = len(wins)
        L = max(e - a for a, e, _ in wins) + 1
        self.L = L
        self.idx = np.zeros((self.nw, L), dtype=int)
        self.mask = np.zeros((self.nw, L), dtype=bool)
        for w, (a, e, _) in enumerate(wins):
            m = e - a + 1
            self.idx[w, :m] = np.arange(a, e + 1)
            self.idx[w, m:] = e
            self.mask[w, :m] = True
        self.s = np.array([s for _, _, s in wins], dtype=float)
        t = tr.t
        nxt = np.minimum(self.idx + 1, len(t) - 1)
        self.h = np.where(self.mask, t[nxt] - t[self.idx], 0.0)[:, :-1]
        self.h[~self.mask[:, 1:]] = 0.0
        self.u = tr.u[self.idx][:, :-1]
        self.use_q, self.use_v = tr.has_q, tr.has_v
        self.nglob = 3 if model == "coulomb" else 5
        self.nnuis = 1 + (1 if self.use_q else 0)

    def unpack(self, x: np.ndarray) -> tuple[dict[str, float], np.ndarray, np.ndarray | None]:
        g = x[: self.nglob]
        p = {"J": g[0], "Fc": g[1], "Fv": g[2]}
        if self.nglob == 5:
            p["Fs"], p["vs"] = g[1] + g[3], g[4]
        nu = x[self.nglob:].reshape(self.nw, self.nnuis)
        return p, nu[:, 0], (nu[:, 1] if self.use_q else None)

    def _accel(self, p, v, u):
        s = self.s
        g = p["Fc"]
        if "Fs" in p:
            g = p["Fc"] + (p["Fs"] - p["Fc"]) * np.exp(-(v / p["vs"]) ** 2)
        return (u - s * g - p["Fv"] * v) / p["J"]

    def simulate(self, x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        p, v0, q0 = self.unpack(x)
        V = np.empty((self.nw, self.L))
        Q = np.empty((self.nw, self.L))
        v = v0.astype(float).copy()
        q = np.zeros(self.nw) if q0 is None else q0.astype(float).copy()
        V[:, 0], Q[:, 0] = v, q
        coulomb = "Fs" not in p
        if coulomb:
            a = p["Fv"] / p["J"]
        for j in range(self.L - 1):
            u = self.u[:, j]
            if coulomb:
                # Exact: v' = b - a v with b = (u - s Fc) / J, over the held interval h.
                H = self.h[:, j]
                b = (u - self.s * p["Fc"]) / p["J"]
                ah = a * H
                small = ah < 1e-6
                safe = np.where(small, 1.0, ah)
                phi1 = np.where(small, H * (1 - ah / 2), -np.expm1(-safe) / np.where(small, 1.0, a))
                phi2 = np.where(small, H * H * (0.5 - ah / 6), (H - phi1) / np.where(small, 1.0, a))
                q = q + v * phi1 + b * phi2
                v = v * np.exp(-ah) + b * phi1
                V[:, j + 1], Q[:, j + 1] = v, q
                continue
            h = self.h[:, j] / SUBSTEPS
            for _ in range(SUBSTEPS):
                k1 = self._accel(p, v, u)
                k2 = self._accel(p, v + 0.5 * h * k1, u)
                k3 = self._accel(p, v + 0.5 * h * k2, u)
                k4 = self._accel(p, v + h * k3, u)
                q = q + h * (v + h * (k1 + k2 + k3) / 6.0)
                v = v + h * (k1 + 2 * k2 + 2 * k3 + k4) / 6.0
            V[:, j + 1], Q[:, j + 1] = v, q
        return V, Q

    def residual(self, x: np.ndarray, scale_q: float, scale_v: float) -> np.ndarray:
        V, Q = self.simulate(x)
        parts = []
        if self.use_v:
            parts.append(((V - self.tr.v[self.idx]) / scale_v)[self.mask])
        if self.use_q:
            parts.append(((Q - self.tr.q[self.idx]) / scale_q)[self.mask])
        return np.concatenate(parts)

    def sparsity(self):
        from scipy.sparse import lil_matrix
        per = int(self.mask.sum())
        rows = per * (int(self.use_v) + int(self.use_q))
        S = lil_matrix((rows, self.nglob + self.nw * self.nnuis), dtype=int)
        S[:, : self.nglob] = 1
        wrow = np.nonzero(self.mask)[0]           # the window of each masked entry, row-major
        for c in range(int(self.use_v) + int(self.use_q)):
            for r, w in enumerate(wrow):
                for j in range(self.nnuis):
                    S[c * per + r, self.nglob + w * self.nnuis + j] = 1
        return S.tocsr()


def _initial(tr: MeasuredTrace, prob: _Problem, wins) -> np.ndarray:
    """A starting point: the window-integrated equation ``J dv + Fc s dt + Fv dq = int u dt``
    solved by linear least squares, with window-end velocities from the data (a local
    slope of ``q`` over a few samples when ``v`` is not measured: only to start the fit)."""
    t = tr.t
    if tr.has_v:
        vel = tr.v
    else:
        vel = np.gradient(tr.q, t)
        k = 3
        ker = np.ones(2 * k + 1) / (2 * k + 1)
        vel = np.convolve(np.pad(vel, k, mode="edge"), ker, mode="valid")
    pos = tr.q if tr.has_q else np.concatenate([[0.0], np.cumsum(np.diff(t) * (tr.v[1:] + tr.v[:-1]) / 2)])
    A, b = [], []
    for a, e, s in wins:
        iu = float(np.sum(tr.u[a:e] * np.diff(t[a:e + 1])))
        A.append([vel[e] - vel[a], s * (t[e] - t[a]), pos[e] - pos[a]])
        b.append(iu)
    sol, *_ = np.linalg.lstsq(np.array(A), np.array(b), rcond=None)
    J0 = sol[0] if sol[0] > 0 else 1e-3
    Fc0 = max(sol[1], 1e-6)
    Fv0 = max(sol[2], 1e-9)
    g = [J0, Fc0, Fv0]
    if prob.nglob == 5:
        speeds = np.abs(vel[np.concatenate([np.arange(a, e + 1) for a, e, _ in wins])])
        g += [0.2 * Fc0, max(float(np.percentile(speeds, 20)), 1e-6)]
    nu = []
    for a, _, _ in wins:
        nu.append(vel[a])
        if tr.has_q:
            nu.append(tr.q[a])
    return np.array(g + nu, dtype=float)


def identify(tr: MeasuredTrace, model: str = "coulomb", *, window: int | None = None) -> Identification:
    """Estimate the plant of ``tr`` with the friction ``model`` (:data:`MODELS`).

    Raises
    ------
    TraceError
        ``model`` is unknown, or the trace has too few slipping samples to fit.
    """
    from scipy.optimize import least_squares
    from scipy.special import stdtrit

    if model not in MODELS:
        raise TraceError(f"--model {model!r} is not one of {', '.join(MODELS)}")
    sign = slip_intervals(tr)
    n_slip = int(np.count_nonzero(sign))
    win = window or max(WINDOW, math.ceil(n_slip / MAX_WINDOWS))
    wins = _windows(sign, win)
    if not wins or {s for *_, s in wins} == set():
        raise TraceError(f"the trace has {n_slip} slipping intervals and no slip phase of more than "
                         f"{2 * MARGIN + 4} samples; record a motion that slips (|u| above the "
                         "static friction) for longer")
    prob = _Problem(tr, model, wins)
    n_res = int(prob.mask.sum()) * (int(tr.has_v) + int(tr.has_q))
    n_par = prob.nglob + prob.nw * prob.nnuis
    if n_res < n_par + 10:
        raise TraceError(f"the trace has {int(prob.mask.sum())} fitted samples in slip phases, too few "
                         f"for the {n_par} values fitted; record a longer motion")
    x0 = _initial(tr, prob, wins)
    lo = np.full(n_par, -np.inf)
    lo[: prob.nglob] = 0.0
    lo[0] = 1e-12 * max(1.0, abs(x0[0]))
    if prob.nglob == 5:
        lo[4] = 1e-9
    x0[: prob.nglob] = np.maximum(x0[: prob.nglob], lo[: prob.nglob] * 10 + 1e-12)
    sq = max(_noise(tr.q), 1e-9 * max(1.0, float(np.ptp(tr.q)))) if tr.has_q else 1.0
    sv = max(_noise(tr.v), 1e-9 * max(1.0, float(np.ptp(tr.v)))) if tr.has_v else 1.0
    S = prob.sparsity()
    res = None
    for _ in range(2):                               # refit once with the residuals' own scales
        res = least_squares(prob.residual, x0, args=(sq, sv), bounds=(lo, np.inf), jac_sparsity=S,
                            x_scale="jac", method="trf", xtol=1e-10, ftol=1e-10, gtol=1e-10,
                            max_nfev=60)
        x0 = res.x
        V, Q = prob.simulate(res.x)
        if tr.has_v:
            sv = max(float(np.sqrt(np.mean((V - tr.v[prob.idx])[prob.mask] ** 2))), 1e-300)
        if tr.has_q:
            sq = max(float(np.sqrt(np.mean((Q - tr.q[prob.idx])[prob.mask] ** 2))), 1e-300)
    r = prob.residual(res.x, sq, sv)
    Jm = res.jac.toarray() if hasattr(res.jac, "toarray") else np.asarray(res.jac)
    dof = max(n_res - n_par, 1)
    s2 = float(r @ r) / dof
    cov = np.linalg.pinv(Jm.T @ Jm) * s2
    g = res.x[: prob.nglob]
    C = cov[: prob.nglob, : prob.nglob]
    names = ["J", "Fc", "Fv"]
    vals = list(g[:3])
    var = [C[0, 0], C[1, 1], C[2, 2]]
    if prob.nglob == 5:
        names += ["Fs", "vs"]
        vals += [g[1] + g[3], g[4]]
        var += [C[1, 1] + C[3, 3] + 2 * C[1, 3], C[4, 4]]
    # A parameter the trace does not determine (its column of the Jacobian vanishes, as
    # vs when the fit finds no Stribeck effect, Fs = Fc) gets an unbounded interval.
    norms = np.linalg.norm(Jm[:, : prob.nglob], axis=0)
    undetermined = norms <= 1e-9 * float(np.max(norms))
    notes_undetermined = []
    for i in np.nonzero(undetermined)[0]:
        k = int(i)                     # globals (J, Fc, Fv, Fs - Fc, vs) line up with names
        var[k] = math.inf
        notes_undetermined.append(f"{names[k]} is not determined by this trace")
    q = float(stdtrit(dof, 0.5 + LEVEL / 2))
    params = {n: float(v) for n, v in zip(names, vals)}
    ci = {n: [float(v - q * math.sqrt(max(s, 0.0))), float(v + q * math.sqrt(max(s, 0.0)))]
          for n, v, s in zip(names, vals, var)}     # an undetermined one: [-inf, inf] (JSON null)
    channel = "v" if tr.has_v else "q"
    V, Q = prob.simulate(res.x)
    meas = tr.v if tr.has_v else tr.q
    sim = V if tr.has_v else Q
    rms = float(np.sqrt(np.mean((sim - meas[prob.idx])[prob.mask] ** 2)))
    how = ("exactly, u held" if model == "coulomb" else f"RK4, {SUBSTEPS} steps per interval, u held")
    method = (f"output error of {channel if not (tr.has_q and tr.has_v) else 'q and v'}: the equation "
              f"of motion integrated between samples ({how}) over {prob.nw} windows of slip")
    notes = list(notes_undetermined)
    if model == "lugre":
        notes.append("lugre: J, Fc, Fs, vs and Fv from the steady sliding curve; sigma0 and sigma1 "
                     "are not resolved by a sampled trace and are left to the user")
    est = Identification(model=model, params=params, ci95=ci, residual_rms=rms, samples=tr.samples,
                         fitted_samples=int(prob.mask.sum()), channel=channel, method=method,
                         notes=notes, covariance=C,
                         refit={"idx": prob.idx, "mask": prob.mask, "sim": sim, "channel": channel})
    return est
