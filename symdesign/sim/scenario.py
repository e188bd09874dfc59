"""What one simulation runs besides the plant and the controller: the scenario.

A :class:`Scenario` names the disturbance, the duration, the inner loop's kind and the
output resolution; :func:`reference_function` is the configuration's reference
``r(t)``.  The disturbance acts on the force, ``J q'' = u + d - F``: the step
``d = -1`` (:data:`STEP_DISTURBANCE`, opposing positive motion, docs/method.md §1) or
the sinusoid ``0.5 sin(2 pi 0.5 t)`` (:data:`SINE_DISTURBANCE`).  The words a scenario
may use are the configuration's vocabularies :data:`~symdesign.config.vocabulary.DISTURBANCES`
and :data:`~symdesign.config.vocabulary.INNER_LOOPS`.

Examples
--------
>>> Scenario(disturbance="step", duration=0.5).inner
'continuous'
>>> Scenario(inner="fast")
Traceback (most recent call last):
...
symdesign.sim.scenario.SimulationError: inner loop 'fast' is not 'continuous' or 'digital'
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

from symdesign.config import DISTURBANCES, INNER_LOOPS, Config
from symdesign.errors import SymdesignError

__all__ = ["Scenario", "SimulationError", "reference_function", "DISTURBANCES", "INNER_LOOPS",
           "STEP_DISTURBANCE", "SINE_DISTURBANCE"]

#: The step disturbance opposes positive motion (docs/method.md §1): ``d = -1``.
STEP_DISTURBANCE = -1.0
#: The sinusoidal disturbance ``0.5 sin(2 pi 0.5 t)``: (amplitude, frequency in Hz).
SINE_DISTURBANCE = (0.5, 0.5)


class SimulationError(SymdesignError):
    """The simulation cannot go on (a controller returned NaN, bad scenario values)."""


@dataclass(frozen=True)
class Scenario:
    """What to simulate: disturbance, duration, inner loop kind and output resolution."""

    disturbance: str = "none"
    duration: float = 1.0
    inner: str = "continuous"
    #: Dense points per outer sample (at least; a multiple of the inner ratio).
    resolution: int = 40

    def __post_init__(self):
        if self.disturbance not in DISTURBANCES:
            raise SimulationError(f"disturbance {self.disturbance!r} is not one of "
                                  + ", ".join(DISTURBANCES))
        if not (self.duration > 0 and math.isfinite(self.duration)):
            raise SimulationError(f"duration {self.duration!r} must be a positive number of seconds")
        if self.inner not in INNER_LOOPS:
            raise SimulationError(f"inner loop {self.inner!r} is not "
                                  + " or ".join(repr(k) for k in INNER_LOOPS))


def reference_function(cfg: Config) -> Callable[[float], float]:
    """``r(t)`` of the configuration's reference (step ``A``, ramp ``A t``, sine ``A sin(w t)``).

    Examples
    --------
    >>> from symdesign.config import config_from_dict
    >>> cfg = config_from_dict({"plant": {"J": 1.0, "Fc": 0.0, "Fv": 0.0},
    ...                         "design": {"loop": "position"}, "reference": {"kind": "ramp"}})
    >>> reference_function(cfg)(0.5)
    0.5
    """
    ref = cfg.reference
    A, w = ref.amplitude, ref.omega
    if ref.kind == "step":
        return lambda t: A
    if ref.kind == "ramp":
        return lambda t: A * t
    return lambda t: A * math.sin(w * t)
