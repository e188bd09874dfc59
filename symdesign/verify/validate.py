"""Generated code against the numeric twin's law, in simulation.

:func:`validate` simulates a generated controller and, independently, the numeric twin's
control law (:mod:`symdesign.twin.law`, built from
:func:`symdesign.twin.design.numeric_design`) on the same scenarios, and reports the
largest difference between the two trajectories (:func:`trajectory_difference`).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from symdesign.config import Config
from symdesign.sim.exact import DISTURBANCES, Gains, Scenario, simulate
from symdesign.sim.sampling import check_work
from symdesign.sim.trajectory import Trajectory

__all__ = ["Validation", "validate", "trajectory_difference", "VALIDATE_MIN_SAMPLES"]

#: :func:`validate` compares at least this many outer samples: the designs of the thesis
#: settle within a few samples (a deadbeat loop in two to four), so ten samples cover the
#: transient and some of the steady state; fewer would let a comparison of almost nothing
#: report agreement.
VALIDATE_MIN_SAMPLES = 10


def trajectory_difference(a: Trajectory, b: Trajectory) -> float:
    """Largest difference of the sampled ``y``, ``c`` and ``u``, each relative to its
    own largest magnitude in ``b``."""
    worst = 0.0
    for key in ("yk", "ck", "uk"):
        x, y = getattr(a, key), getattr(b, key)
        scale = max(float(np.max(np.abs(y))), 1e-300)
        worst = max(worst, float(np.max(np.abs(x - y))) / scale)
    return worst


@dataclass(frozen=True)
class Validation:
    """Generated controller against the twin's law, scenario by scenario."""

    differences: dict[str, float]
    tolerance: float

    @property
    def worst(self) -> float:
        return max(self.differences.values())

    @property
    def ok(self) -> bool:
        return self.worst <= self.tolerance

    def to_dict(self) -> dict[str, Any]:
        return {"ok": self.ok, "tolerance": self.tolerance, "worst": self.worst,
                "differences": self.differences}


def validate(cfg: Config, controller: Any, *, duration: float = 0.5, tol: float = 1e-8,
             inners: tuple[str, ...] = ("continuous", "digital"),
             disturbances: tuple[str, ...] = DISTURBANCES) -> Validation:
    """Simulate ``controller`` (a generated ``Controller``) and the twin's law alike.

    Both see the same plant, reference and disturbance; the continuous inner loop of
    the twin uses the twin's own gains.  With ``[compensation]`` on only the digital
    inner loop is compared: the compensation lives there, and the continuous inner loop
    (the thesis's, uncompensated) would not exercise it.

    Raises
    ------
    SimulationError
        ``duration`` is shorter than :data:`VALIDATE_MIN_SAMPLES` outer samples or longer
        than :func:`~symdesign.sim.sampling.check_work` allows (checked before anything
        is designed or simulated), or a simulation fails.
    """
    check_work(cfg.design.sample_time, cfg.design.inner_ratio, duration,
               min_samples=VALIDATE_MIN_SAMPLES)
    from symdesign.designs.evaluate import design
    from symdesign.twin.design import numeric_design
    from symdesign.twin.law import twin_law
    d = design(cfg)
    numeric = numeric_design(cfg.with_gains(Pv=d.Pv, Pp=d.Pp))
    if d.effort is not None:
        # Effort-limited deadbeat: the law's N1, Q1 are the chosen free parameters' solution.
        numeric = {**numeric, "N1": d.N1, "Q1": d.Q1}
    twin = twin_law(cfg, numeric)
    twin_gains = Gains(K=tuple(numeric["K"]), Pv=numeric["Pv"], Pp=numeric["Pp"],
                       states=tuple(numeric.get("states", ())))
    if cfg.compensation.enabled:
        inners = tuple(i for i in inners if i == "digital") or ("digital",)
    out = {}
    for inner in inners:
        for dist in disturbances:
            sc = Scenario(disturbance=dist, duration=duration, inner=inner)
            a = simulate(cfg, controller, sc)
            b = simulate(cfg, twin, sc, gains=twin_gains)
            out[f"{inner}/{dist}"] = trajectory_difference(a, b)
    return Validation(differences=out, tolerance=tol)
