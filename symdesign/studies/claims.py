"""The thesis's statements about chapter 3 (docs/method.md §7), measured on the simulated runs.

=====================================================  ===============  =========================
statement                                              thesis figure    measured as
=====================================================  ===============  =========================
the velocity step settles with pole placement in       ≈ 0.060 s        2 % settling, cases 1, 2
the velocity step settles with deadbeat in             ≈ 0.035 s        2 % settling, cases 3, 4
pole placement lags a sinusoid by                      ≈ 0.02 s         :func:`sine_lag`, cases 1, 2
a step disturbance adds to the settling time           ≈ 0.02 s         difference of 2 % settling
=====================================================  ===============  =========================

The thesis names the loop only for the first two statements; the last two are measured
on both loops.  A statement is *reproduced* when the measured figure is within
:data:`TOLERANCE` (30 %) of the thesis's, which is given to one significant digit;
otherwise the verdict says in which direction it misses.

Examples
--------
>>> verdict(0.060, 0.068)
'reproduced'
>>> verdict(0.035, 0.090)
'not reproduced: larger than claimed'
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import asdict, dataclass
from typing import Any

import numpy as np

from symdesign.sim.trajectory import Trajectory

__all__ = ["TOLERANCE", "LAG_WINDOW", "Claim", "sine_lag", "verdict", "evaluate_claims",
           "CLAIM_SCENARIOS"]

#: Largest relative difference from the thesis's figure that still counts as reproduced.
TOLERANCE = 0.30
#: The lag is fitted over ``t`` in this window (seconds), after the start-up transient.
LAG_WINDOW = (1.0, 4.0)
#: The scenarios (:attr:`symdesign.studies.chapter3.ScenarioSpec.key`) the claims are read from.
CLAIM_SCENARIOS = ("velocity-step-none", "velocity-step-step", "velocity-sine-none",
                   "position-step-none", "position-step-step", "position-sine-none")


@dataclass(frozen=True)
class Claim:
    """One statement of the thesis, for one loop and case, with what was measured."""

    statement: str
    loop: str
    case: int
    thesis: float
    measured: float | None
    unit: str
    verdict: str
    evidence: str
    note: str = ""

    def to_dict(self) -> dict[str, Any]:
        return asdict(self)


def sine_lag(traj: Trajectory, omega: float, window: tuple[float, float] = LAG_WINDOW) -> float:
    """The time by which ``y`` lags ``r = A sin(omega t)``, in seconds.

    A least-squares fit ``y(t) ≈ a sin(omega t) + b cos(omega t)`` over the dense
    points with ``t`` in ``window`` gives the phase ``phi = atan2(b, a)`` of the
    output's fundamental; the lag is ``-phi / omega``.

    >>> import numpy as np
    >>> from symdesign.sim.trajectory import Trajectory
    >>> t = np.linspace(0.0, 4.0, 4001); r = 3 * np.sin(2 * t); y = 3 * np.sin(2 * (t - 0.02))
    >>> z = np.zeros_like(t)
    >>> tr = Trajectory(loop="velocity", T=0.01, t=t, r=r, y=y, c=r, u=z, q=z, v=y, d=z, friction=z,
    ...                 mode=np.ones(t.size, dtype=int), tk=t, rk=r, yk=y, ck=r, uk=z, qk=z, vk=y)
    >>> round(sine_lag(tr, 2.0), 9)
    0.02
    """
    lo, hi = window
    m = (traj.t >= lo) & (traj.t <= hi)
    if np.count_nonzero(m) < 3:
        raise ValueError(f"the run ({traj.t[0]}..{traj.t[-1]} s) does not cover the lag window {window}")
    X = np.c_[np.sin(omega * traj.t[m]), np.cos(omega * traj.t[m])]
    a, b = np.linalg.lstsq(X, traj.y[m], rcond=None)[0]
    return float(-math.atan2(b, a) / omega)


def verdict(thesis: float, measured: float | None, tolerance: float = TOLERANCE) -> str:
    """``'reproduced'`` within ``tolerance`` (relative), else the direction of the miss."""
    if measured is None or not math.isfinite(measured):
        return "not reproduced: not measurable"
    rel = (measured - thesis) / thesis
    if abs(rel) <= tolerance:
        return "reproduced"
    return "not reproduced: " + ("larger than claimed" if rel > 0 else "smaller than claimed")


def evaluate_claims(results: Mapping[str, Mapping[int, Any]]) -> list[Claim]:
    """Every claim, measured on the runs ``results`` (:func:`symdesign.studies.chapter3.run_grid`).

    ``results`` must hold the scenarios of :data:`CLAIM_SCENARIOS` that exist for the
    loops it covers; statements whose scenario is absent are left out.
    """
    claims: list[Claim] = []

    def metric(key: str, case: int, name: str):
        return results[key][case].metrics[name]

    def overshoot_note(key: str, case: int) -> str:
        po = metric(key, case, "overshoot")
        return "" if po is None else f"overshoot {po:.1f} %"

    key = "velocity-step-none"
    if key in results:
        for case, thesis, text in ((1, 0.060, "pole placement settles the velocity step in"),
                                   (2, 0.060, "pole placement settles the velocity step in"),
                                   (3, 0.035, "deadbeat settles the velocity step in"),
                                   (4, 0.035, "deadbeat settles the velocity step in")):
            ts = metric(key, case, "settling_time")
            claims.append(Claim(text, "velocity", case, thesis, ts, "s", verdict(thesis, ts),
                                f"{key}: settling_time", overshoot_note(key, case)))
    for loop in ("velocity", "position"):
        key = f"{loop}-sine-none"
        if key in results:
            for case in (1, 2):
                res = results[key][case]
                omega = res.config.reference.omega
                lag = sine_lag(res.trajectory, omega)
                claims.append(Claim("pole placement lags the sinusoid by", loop, case, 0.02, lag, "s",
                                    verdict(0.02, lag), f"{key}: least-squares phase over "
                                    f"t in [{LAG_WINDOW[0]:g}, {LAG_WINDOW[1]:g}] s"))
        none, step = f"{loop}-step-none", f"{loop}-step-step"
        if none in results and step in results:
            for case in sorted(results[none]):
                a, b = metric(none, case, "settling_time"), metric(step, case, "settling_time")
                added = None if a is None or b is None else b - a
                claims.append(Claim("a step disturbance adds to the settling time", loop, case, 0.02, added,
                                    "s", verdict(0.02, added),
                                    f"{step} minus {none}: settling_time",
                                    "" if added is None else f"{a:.4f} s -> {b:.4f} s"))
    return claims
