"""Tracking error at velocity reversals when the true Coulomb friction is off.

The thesis's sinusoid tracking scenarios (both loops, ``3 sin(2t)``, no disturbance,
4 s: :data:`symdesign.studies.chapter3.REFERENCE_OVERRIDES`) are simulated for each design of
:data:`DESIGNS` on the true Coulomb plant whose ``Fc`` is the design's, 20 % lower or
20 % higher (:data:`FC_FACTORS`).  The design, and so the generated controller, always
keeps the nominal ``Fc``; only the simulated plant changes.  Every run uses the
generated digital inner loop at ``Ti = T/20`` (where the compensation lives, and the
slot the PID baselines run in), so all rows are measured alike.

The measure is :func:`symdesign.sim.metrics.reversal_error`: the largest ``|e|`` within
±0.1 s of the velocity reversals of the reference motion (sign changes of ``r`` in the
velocity loop, of ``dr/dt`` in the position loop).

Examples
--------
>>> list(DESIGNS)[:5]
['case 1', 'case 2', 'case 3', 'case 4', 'case 1 + feedforward']
>>> DESIGNS["case 3 + observer"]
('design.friction=omit', 'design.controller=deadbeat', 'compensation.estimator=observer')
>>> FC_FACTORS
(1.0, 0.8, 1.2)
"""

from __future__ import annotations

from collections.abc import Callable, Iterable
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

from symdesign.config import Config, load_config
from symdesign.errors import ConfigError
from symdesign.sim.trajectory import Trajectory
from symdesign.studies.chapter3 import BASE_CONFIGS, CASE_OVERRIDES, LOOPS, REFERENCE_OVERRIDES, base_config

__all__ = ["DESIGNS", "BASELINES", "COMPENSATIONS", "TRAJECTORY_COMPENSATIONS", "RECOMMENDED",
           "FC_FACTORS", "DURATION", "ReversalRun", "ReversalStudy", "design_config", "simulate_design",
           "reversal_study"]

#: The compensations of the study, as ``--set`` overrides (the tuning keys keep their
#: defaults: observer bandwidth 2000 rad/s, adaptation rate 50 1/s).
COMPENSATIONS = {
    "feedforward": ("compensation.feedforward=reference",),
    "observer": ("compensation.estimator=observer",),
    "adaptive": ("compensation.feedforward=reference", "compensation.estimator=adaptive"),
}
#: The cases the compensations are added to: pole placement (case 1, whose command is the
#: reference itself) and deadbeat (case 3); both use the design model without Coulomb
#: friction, which the compensation then supplies.
COMPENSATED_CASES = (1, 3)
#: The trajectory feedforward (``Fc_hat sgn(v_ref)``, the reference motion's own velocity),
#: alone and with each estimator; added to deadbeat (case 3), whose command leads the
#: motion, so that a feedforward from the command reverses early.
TRAJECTORY_COMPENSATIONS = {
    "trajectory": ("compensation.feedforward=trajectory",),
    "trajectory + adaptive": ("compensation.feedforward=trajectory", "compensation.estimator=adaptive"),
    "trajectory + observer": ("compensation.feedforward=trajectory", "compensation.estimator=observer"),
}
TRAJECTORY_CASES = (3,)
#: The design docs/friction-compensation.md recommends for reversals: it meets
#: ``reversal_error <= 0.02`` with the true ``Fc`` 20 % off and ``<= 0.005`` with it exact.
RECOMMENDED = "case 3 + trajectory + adaptive"
#: The PID baselines (:mod:`symdesign.designs.pid`).
BASELINES = ("pid", "pid_ff")
#: design name -> ``--set`` overrides of the loop's base configuration (a baseline: its kind).
DESIGNS: dict[str, tuple[str, ...]] = {
    **{f"case {c}": CASE_OVERRIDES[c] for c in CASE_OVERRIDES},
    **{f"case {c} + {name}": CASE_OVERRIDES[c] + ov
       for c in COMPENSATED_CASES for name, ov in COMPENSATIONS.items()},
    **{f"case {c} + {name}": CASE_OVERRIDES[c] + ov
       for c in TRAJECTORY_CASES for name, ov in TRAJECTORY_COMPENSATIONS.items()},
    **{kind: () for kind in BASELINES},
}
#: The true plant's ``Fc`` relative to the design's: equal, -20 %, +20 %.
FC_FACTORS = (1.0, 0.8, 1.2)
#: Simulated seconds: two velocity reversals in the velocity loop (t = pi/2, pi), three
#: in the position loop (t = pi/4, 3 pi/4, 5 pi/4).
DURATION = 4.0


def design_config(loop: str, design: str, *, root: str | Path | None = None) -> Config:
    """The nominal configuration of ``design`` in ``loop`` on the sinusoid ``3 sin(2t)``."""
    if loop not in BASE_CONFIGS:
        raise ConfigError(f"loop {loop!r} is not one of {', '.join(BASE_CONFIGS)}")
    if design not in DESIGNS:
        raise ConfigError(f"design {design!r} is not one of {', '.join(DESIGNS)}")
    return load_config(base_config(loop, root),
                       list(DESIGNS[design] + REFERENCE_OVERRIDES["sine"]))


def simulate_design(loop: str, design: str, fc_factor: float = 1.0, *, root: str | Path | None = None,
                    duration: float = DURATION) -> Trajectory:
    """Simulate ``design``'s controller (built for the nominal ``Fc``) on the true plant
    whose Coulomb friction is ``fc_factor`` times the design's."""
    from symdesign.designs.pid import pid_controller
    from symdesign.sim.exact import Scenario, simulate
    from symdesign.sim.loader import generated_controller
    cfg = design_config(loop, design, root=root)
    ctl = pid_controller(cfg, design) if design in BASELINES else generated_controller(cfg)
    true = replace(cfg, true_plant=replace(cfg.simulated_plant, Fc=cfg.plant.Fc * fc_factor))
    return simulate(true, ctl, Scenario(duration=duration, inner="digital"))


@dataclass(frozen=True)
class ReversalRun:
    """One measured run: a design in a loop, with the true ``Fc`` at ``fc_factor`` times the design's."""

    loop: str
    design: str
    fc_factor: float
    true_Fc: float
    reversal_error: float


@dataclass
class ReversalStudy:
    """The measured runs, with the table they form."""

    runs: list[ReversalRun] = field(default_factory=list)

    def value(self, loop: str, design: str, fc_factor: float) -> float:
        """``reversal_error`` of one run."""
        for r in self.runs:
            if (r.loop, r.design, r.fc_factor) == (loop, design, fc_factor):
                return r.reversal_error
        raise KeyError((loop, design, fc_factor))

    def table(self) -> dict[str, dict[str, dict[float, float]]]:
        """``{loop: {design: {fc_factor: reversal_error}}}`` in the runs' order."""
        out: dict[str, dict[str, dict[float, float]]] = {}
        for r in self.runs:
            out.setdefault(r.loop, {}).setdefault(r.design, {})[r.fc_factor] = r.reversal_error
        return out

    def markdown(self) -> str:
        """The table as Markdown: one row per loop and design, one column per true ``Fc``."""
        factors = sorted({r.fc_factor for r in self.runs}, key=FC_FACTORS.index)
        head = [_factor_label(f) for f in factors]
        lines = ["| loop | design | " + " | ".join(head) + " |",
                 "|---|---|" + "---|" * len(head)]
        for loop, rows in self.table().items():
            for design, vals in rows.items():
                lines.append(f"| {loop} | {design} | "
                             + " | ".join(f"{vals[f]:.4g}" for f in factors) + " |")
        return "\n".join(lines)

    def to_dict(self) -> dict[str, Any]:
        """Plain data: every run."""
        return {"runs": [vars(r) for r in self.runs]}


def _factor_label(f: float) -> str:
    return "true Fc = design's" if f == 1.0 else f"true Fc {100 * (f - 1):+.0f} %"


def _measure(loop: str, design: str, f: float, root: str | None, duration: float) -> ReversalRun:
    from symdesign.sim.metrics import reversal_error
    tr = simulate_design(loop, design, f, root=root, duration=duration)
    nominal = design_config(loop, design, root=root).plant.Fc
    return ReversalRun(loop=loop, design=design, fc_factor=f, true_Fc=nominal * f,
                       reversal_error=float(reversal_error(tr)))


def reversal_study(*, loops: Iterable[str] = LOOPS, designs: Iterable[str] | None = None,
                   fc_factors: Iterable[float] = FC_FACTORS, root: str | Path | None = None,
                   duration: float = DURATION, workers: int = 1,
                   progress: Callable[[ReversalRun], None] | None = None) -> ReversalStudy:
    """Measure ``reversal_error`` for every loop, design and true ``Fc``.

    ``workers > 1`` runs the simulations in that many processes (the result is the same,
    in the same order).  ``progress`` is called after each run.
    """
    if isinstance(workers, bool) or not isinstance(workers, int) or workers < 1:
        raise ConfigError(f"workers = {workers!r} must be a positive integer")
    jobs = [(loop, design, f, None if root is None else str(root), duration) for loop in loops
            for design in (DESIGNS if designs is None else designs) for f in fc_factors]
    study = ReversalStudy()
    if workers == 1:
        results = (_measure(*job) for job in jobs)
        pool = None
    else:
        from concurrent.futures import ProcessPoolExecutor
        pool = ProcessPoolExecutor(max_workers=workers)
        results = pool.map(_measure, *zip(*jobs))
    try:
        for run in results:
            study.runs.append(run)
            if progress is not None:
                progress(run)
    finally:
        if pool is not None:
            pool.shutdown()
    return study
