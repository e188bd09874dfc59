"""The configuration's vocabularies: every word a key may take, in one place.

The loops, design models, methods, controllers, references, true-plant friction models,
disturbances and compensation options are spelled here once; validation
(:mod:`symdesign.config.load`), the symbolic side, the simulator and the command line
all read them from here.

Three different things are called a friction *model* in the literature; here each has
its own name:

- the **true-plant friction law** (``[plant] model``, :data:`PLANT_FRICTION_LAWS`): what
  the simulator integrates;
- the **design friction model** (``[design] friction``, :data:`DESIGN_FRICTION_MODELS`): the
  model whose linearization the gains are placed on;
- the **deadbeat model** (``[design] deadbeat_model``, :data:`DEADBEAT_MODELS`): which linear
  part forms ``Tf`` for the deadbeat design.

Examples
--------
>>> LOOPS, PLANT_FRICTION_LAWS
(('velocity', 'position'), ('coulomb', 'stribeck', 'dahl', 'lugre'))
"""

from __future__ import annotations

__all__ = [
    "LOOPS",
    "DESIGN_FRICTION_MODELS",
    "FRICTIONS",
    "METHODS",
    "SETTLING_RULES",
    "CONTROLLERS",
    "DEADBEAT_MODELS",
    "REFERENCE_KINDS",
    "PLANT_FRICTION_LAWS",
    "PLANT_MODELS",
    "PLANT_MODEL_KEYS",
    "DESIGN_MODEL_KEYS",
    "LUGRE_VELOCITY_LOOP",
    "FEEDFORWARDS",
    "FF_SHAPES",
    "MAX_FF_LEAD",
    "ESTIMATORS",
    "OBSERVER_BANDWIDTH_DEFAULT",
    "ADAPTATION_GAIN_DEFAULT",
    "INNER_RATIO_DEFAULT",
    "POLE_RATIO_DEFAULT",
    "MAX_INNER_RATIO",
    "MAX_DIOPHANTINE_DEGREE",
    "MAX_EXTRA_DEGREE_DEFAULT",
    "DISTURBANCES",
    "INNER_LOOPS",
    "PRECISIONS",
    "REALIZATIONS",
]

LOOPS = ("velocity", "position")
#: Design friction models (``[design] friction``).
DESIGN_FRICTION_MODELS = ("omit", "tanh", "lugre")
FRICTIONS = DESIGN_FRICTION_MODELS
METHODS = ("settling", "itae")
#: How the settling time becomes ``wn`` (``[design] settling_rule``; docs/method.md §2).
SETTLING_RULES = ("exact", "thesis")
CONTROLLERS = ("deadbeat", "pole_placement")
DEADBEAT_MODELS = ("design", "viscous")
REFERENCE_KINDS = ("step", "ramp", "sine")
#: True-plant friction models of the simulator (``[plant] model``).
PLANT_FRICTION_LAWS = ("coulomb", "stribeck", "dahl", "lugre")
PLANT_MODELS = PLANT_FRICTION_LAWS
#: The dynamic-friction keys each true-plant model needs (besides ``J, Fc, Fv``).
PLANT_MODEL_KEYS: dict[str, tuple[str, ...]] = {
    "coulomb": (),
    "stribeck": ("Fs", "vs"),
    "dahl": ("sigma0",),
    "lugre": ("Fs", "vs", "sigma0", "sigma1"),
}
#: The ``[plant]`` keys each design model (``[design] friction``) needs besides ``J, Fc, Fv``.
DESIGN_MODEL_KEYS: dict[str, tuple[str, ...]] = {
    "omit": (),
    "tanh": (),
    "lugre": ("sigma0", "sigma1"),
}
#: Why ``[design] friction = "lugre"`` rejects the velocity loop, and what to do instead.
LUGRE_VELOCITY_LOOP = (
    "design.friction = 'lugre' cannot be used with design.loop = 'velocity': the LuGre "
    "linearization's V/U = s / (J s^2 + (Fv + sigma1) s + sigma0) has a zero at s = 0 (a "
    "constant force only deflects the bristles) that cancels the integrator w' = Pv (rv - v), "
    "so the closed loop keeps a pole at s = 0 for every gain; use design.loop = 'position', "
    "or design.friction = 'tanh' or 'omit'")

#: ``[compensation] feedforward``: no feedforward, from the inner loop's velocity demand,
#: from the measured velocity (zero inside a deadzone), or from the reference trajectory's
#: own velocity (``r`` in the velocity loop, ``dr/dt`` in the position loop, optionally
#: ``lead`` inner samples ahead).
FEEDFORWARDS = ("none", "reference", "measured", "trajectory")
#: The largest ``[compensation] lead`` (inner samples the trajectory feedforward looks ahead).
MAX_FF_LEAD = 10_000
#: ``[compensation] shape`` of the feedforward: ``sgn(x)`` or ``tanh(lam x)`` (the design's lam).
FF_SHAPES = ("sgn", "tanh")
#: ``[compensation] estimator``: none, a disturbance observer, or an adaptive Coulomb estimate.
ESTIMATORS = ("none", "observer", "adaptive")
#: Defaults of the estimators' tuning (docs/compensation.md).
OBSERVER_BANDWIDTH_DEFAULT = 2000.0
ADAPTATION_GAIN_DEFAULT = 50.0
#: Default inner samples per outer sample.
INNER_RATIO_DEFAULT = 20
#: ``[design] pole_ratio`` by default: the further placed poles of a described plant sit at
#: ``5 wn`` (``method = "settling"``).
POLE_RATIO_DEFAULT = 5.0
#: The largest inner samples per outer sample (``sample_time / inner_sample_time``): each
#: simulated outer sample steps the inner loop this many times.
MAX_INNER_RATIO = 10_000
#: The largest degree of each polynomial of a Diophantine solution given by
#: ``tracking_degrees`` / ``feedback_degrees``: the symbolic solution's cost grows steeply
#: with the degree (the position loop's ``tracking_degrees = [2, 3]`` takes about 40 s on
#: two cores).  Higher degrees are searched numerically by the effort limits.
MAX_DIOPHANTINE_DEGREE = 3
#: Default of ``[design] max_extra_degree`` (effort-limited deadbeat).
MAX_EXTRA_DEGREE_DEFAULT = 4

#: Disturbances of a simulated scenario: none, the step ``d = -1`` or ``0.5 sin(pi t)``.
DISTURBANCES = ("none", "step", "sine")
#: Inner-loop kinds of a simulation: the thesis's continuous loop, or the generated digital one.
INNER_LOOPS = ("continuous", "digital")

#: ``[codegen] precision``: the generated code's number type (docs/embedded.md).
PRECISIONS = ("double", "float")
#: ``[codegen] realization``: the outer law in direct form (``q^-1`` coefficients) or in
#: the delta operator's state-space form (docs/embedded.md).
REALIZATIONS = ("direct", "delta")
