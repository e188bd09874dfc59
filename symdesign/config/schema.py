"""The configuration's schema: frozen dataclasses, one per TOML table.

:class:`Config` holds a :class:`Plant`, :class:`DesignOptions`, :class:`Reference`,
:class:`Limits` and :class:`Compensation`, each already validated by
:mod:`symdesign.config.load` (build one with :func:`~symdesign.config.load_config` or
:func:`~symdesign.config.config_from_dict`, not by hand).

Examples
--------
>>> from symdesign.config import config_from_dict
>>> cfg = config_from_dict({"plant": {"J": 0.0023, "Fc": 0.28, "Fv": 0.0176},
...                         "design": {"loop": "velocity", "Pv": 50.975}})
>>> cfg.structure().key()[:8], cfg.design.inner_ratio
('velocity', 20)
"""

from __future__ import annotations

from dataclasses import asdict, dataclass, field, fields, replace
from typing import Any

from symdesign.config.checks import positive
from symdesign.config.vocabulary import INNER_RATIO_DEFAULT, MAX_EXTRA_DEGREE_DEFAULT, POLE_RATIO_DEFAULT
from symdesign.errors import ConfigError

__all__ = ["Plant", "DesignOptions", "Limits", "Reference", "Structure", "Config", "Compensation",
           "Codegen", "TABLES", "VALID_KEYS"]


@dataclass(frozen=True)
class Plant:
    """Physical plant ``J q'' + F = u + d``; ``model`` (:attr:`friction_law`) chooses the
    friction force ``F``.

    ``"coulomb"`` (the default) is ``F = Fc sgn(q') + Fv q'`` with true sticking;
    ``"stribeck"``, ``"dahl"`` and ``"lugre"`` use the static friction ``Fs``, the
    Stribeck velocity ``vs`` and the bristle stiffness and damping ``sigma0``,
    ``sigma1`` (docs/simulation.md, "Dynamic friction models").  Only the simulator reads
    ``model`` and those four keys, except that the design model ``[design] friction =
    "lugre"`` reads ``sigma0`` and ``sigma1`` too (whatever ``model`` is).
    """

    J: float
    Fc: float
    Fv: float
    model: str = "coulomb"
    Fs: float | None = None
    vs: float | None = None
    sigma0: float | None = None
    sigma1: float | None = None
    #: The plant's structure (docs/plants.md): a built-in (``two_mass``, ...) or ``custom``,
    #: whose equations, states, input, outputs and signs are the keys below; ``None`` for
    #: the rigid axis (``structure = "rigid"``, the default), so that every dictionary of
    #: a rigid plant is as it was.
    structure: str | None = None
    equations: tuple[str, ...] | None = None
    states: tuple[str, ...] | None = None
    input: str | None = None
    outputs: tuple[str, ...] | None = None
    signs: tuple[tuple[str, str], ...] | None = None
    #: The values of the parameters beyond ``J, Fc, Fv`` (further keys of ``[plant]``), in
    #: the description's order; not a key of its own.
    parameter_values: tuple[tuple[str, float], ...] | None = field(default=None, metadata={"key": False})

    @property
    def is_rigid(self) -> bool:
        """Whether this is the rigid axis ``J q'' = u - F`` every loop design is derived for."""
        return self.structure in (None, "rigid")

    @property
    def description(self):
        """The :class:`~symdesign.config.plant_description.PlantDescription` of the structure.

        Examples
        --------
        >>> from symdesign.config import config_from_dict
        >>> cfg = config_from_dict({"plant": {"J": 0.0023, "Fc": 0.28, "Fv": 0.0176},
        ...                         "design": {"loop": "velocity"}})
        >>> cfg.plant.description.states
        ('q', 'v')
        """
        from symdesign.config.plant_description import PlantDescription, builtin
        if self.structure != "custom":
            return builtin(self.structure or "rigid")
        return PlantDescription(name="custom", equations=self.equations, states=self.states,
                                input=self.input, outputs=self.outputs, signs=self.signs or ())

    @property
    def parameters(self) -> dict[str, float]:
        """Every parameter's value by name: ``J``, ``Fc``, ``Fv``, then those of the structure.

        Examples
        --------
        >>> from symdesign.config import config_from_dict
        >>> cfg = config_from_dict({"plant": {"J": 0.0023, "Fc": 0.28, "Fv": 0.0176, "structure": "two_mass",
        ...                                   "J_l": 0.0069, "k": 40.0, "c": 0.01, "Fv_l": 0.0},
        ...                         "design": {"loop": "position"}})
        >>> cfg.plant.parameters["k"], list(cfg.plant.parameters)[:4]
        (40.0, ['J', 'Fc', 'Fv', 'J_l'])
        """
        return {"J": self.J, "Fc": self.Fc, "Fv": self.Fv, **dict(self.parameter_values or ())}

    @property
    def friction_law(self) -> str:
        """The true plant's friction law (the key ``[plant] model``): what the simulator
        integrates, one of :data:`~symdesign.config.vocabulary.PLANT_FRICTION_LAWS`."""
        return self.model


@dataclass(frozen=True)
class DesignOptions:
    """Structural choices and specifications of one design."""

    loop: str
    friction: str = "tanh"
    lam: float = 2.0
    method: str = "settling"
    #: How ``settling_time`` becomes ``wn``: ``"exact"`` (the placed polynomial settles, 2 %
    #: band, in ``settling_time``) or ``"thesis"`` (the thesis's envelope formula).
    settling_rule: str = "exact"
    settling_time: float = 0.01
    overshoot: float = 5.0
    sample_time: float = 0.01
    controller: str = "deadbeat"
    Pv: float | None = None
    Pp: float | None = None
    deadbeat_model: str = "design"
    tracking_degrees: tuple[int, int] | None = None
    feedback_degrees: tuple[int, int] | None = None
    inner_sample_time: float | None = None
    # Effort-limited deadbeat (symdesign.designs.effort); None: not set.
    peak_command: float | None = None
    peak_force: float | None = None
    max_extra_degree: int | None = None
    #: Described plants, ``method = "settling"``: the ratio of the further placed poles
    #: ``(s + rho wn)`` to ``wn`` (a float > 1); ``None``: :data:`POLE_RATIO_DEFAULT`.
    #: The rigid axis ignores it.
    pole_ratio: float | None = None

    @property
    def rho(self) -> float:
        """``pole_ratio``, default :data:`POLE_RATIO_DEFAULT` (5.0)."""
        return POLE_RATIO_DEFAULT if self.pole_ratio is None else self.pole_ratio

    @property
    def design_model(self) -> str:
        """The design friction model (the key ``[design] friction``): whose linearization the
        gains are placed on, one of :data:`~symdesign.config.vocabulary.DESIGN_FRICTION_MODELS`.

        Not the true plant's friction law (:attr:`Plant.friction_law`) nor the deadbeat
        model (:attr:`deadbeat_model`, which linear part forms ``Tf``).
        """
        return self.friction

    @property
    def extra_degree_limit(self) -> int:
        """``max_extra_degree``, default 4: how far the effort search raises the tracking degrees."""
        return MAX_EXTRA_DEGREE_DEFAULT if self.max_extra_degree is None else self.max_extra_degree

    @property
    def inner_period(self) -> float:
        """The inner loop's sample time: ``inner_sample_time``, default ``sample_time / 20``."""
        if self.inner_sample_time is not None:
            return self.inner_sample_time
        return self.sample_time / INNER_RATIO_DEFAULT

    @property
    def inner_ratio(self) -> int:
        """Inner samples per outer sample (an integer by validation)."""
        return int(round(self.sample_time / self.inner_period))


@dataclass(frozen=True)
class Limits:
    """Optional saturation of the motor force ``|u| <= u_max`` and the command ``|c| <= c_max``."""

    u_max: float | None = None
    c_max: float | None = None


@dataclass(frozen=True)
class Reference:
    """Reference signal: ``step`` of height ``A``, ``ramp`` ``A t`` or ``sine`` ``A sin(omega t)``."""

    kind: str = "step"
    amplitude: float = 1.0
    omega: float = 2.0
    round_digits: int | None = None


@dataclass(frozen=True)
class Structure:
    """What a symbolic derivation depends on: the choices, not the numbers.

    Two configurations with equal :class:`Structure` share one derivation (and one
    cache entry); only their numbers differ.
    """

    loop: str
    friction: str
    method: str
    controller: str
    deadbeat_model: str
    reference: str
    tracking_degrees: tuple[int, int] | None = None
    feedback_degrees: tuple[int, int] | None = None
    #: ``"thesis"``: ``wn`` is the thesis's closed form in ``PO, Ts``; ``"exact"``: ``wn``
    #: is the numeric input ``wn_spec`` (computed in :mod:`symdesign.designs.settling`).
    settling_rule: str = "thesis"
    #: The plant's structure (``"rigid"``, a built-in or ``"custom"``) and a SHA-256 prefix of
    #: its description's canonical text (:func:`plant_digest`; ``""`` for the rigid axis).
    plant: str = "rigid"
    plant_digest: str = ""
    #: The description itself (not part of the key or of equality: the digest stands for it),
    #: so that a cache miss can derive a custom plant; ``None`` for the rigid axis.
    description: Any = field(default=None, compare=False, repr=False)

    @property
    def design_model(self) -> str:
        """The design friction model (``[design] friction``), as :attr:`DesignOptions.design_model`."""
        return self.friction

    @property
    def is_rigid(self) -> bool:
        """Whether the structure is the rigid axis (its own derivation path)."""
        return self.plant == "rigid"

    def as_dict(self) -> dict[str, Any]:
        """The fields as plain data; the plant's fields only for a described plant (so the
        rigid axis's data are as they were)."""
        out = {f.name: getattr(self, f.name) for f in fields(self) if f.name != "description"}
        if self.is_rigid:
            del out["plant"], out["plant_digest"]
        return out

    def key(self) -> str:
        """A stable text key of the structure, used for cache file names.

        The settling rule ``"thesis"`` adds nothing, so the keys of thesis structures are
        the ones they had before the rule existed; ``"exact"`` appends ``_exact``.

        Examples
        --------
        >>> Structure("velocity", "tanh", "settling", "deadbeat", "design", "step").key()
        'velocity_tanh_settling_deadbeat_design_step_min_min'
        >>> Structure("velocity", "tanh", "settling", "deadbeat", "design", "step",
        ...           settling_rule="exact").key()
        'velocity_tanh_settling_deadbeat_design_step_min_min_exact'
        """
        parts = [self.loop, self.friction, self.method, self.controller,
                 self.deadbeat_model, self.reference]
        for degs in (self.tracking_degrees, self.feedback_degrees):
            parts.append("min" if degs is None else f"{degs[0]}-{degs[1]}")
        if self.settling_rule != "thesis":
            parts.append(self.settling_rule)
        if not self.is_rigid:
            parts.append(f"plant-{self.plant}-{self.plant_digest[:12]}")
        return "_".join(parts)


@dataclass(frozen=True)
class Config:
    """A validated configuration."""

    plant: Plant
    design: DesignOptions
    reference: Reference = field(default_factory=Reference)
    limits: Limits = field(default_factory=Limits)
    compensation: Compensation = field(default_factory=lambda: Compensation())
    codegen: Codegen = field(default_factory=lambda: Codegen())
    #: The simulated plant when it differs from the design's (``[true_plant]``: the keys of
    #: ``[plant]`` it overrides, merged and validated); ``None``: the plant is ``[plant]``.
    true_plant: Plant | None = None

    @property
    def simulated_plant(self) -> Plant:
        """The plant every simulation runs: ``[plant]`` overridden by ``[true_plant]``.

        The design (closed forms, twin, generated code) always uses :attr:`plant`.

        Examples
        --------
        >>> from symdesign.config import config_from_dict
        >>> cfg = config_from_dict({"plant": {"J": 0.0023, "Fc": 0.28, "Fv": 0.0176},
        ...                         "design": {"loop": "velocity"}, "true_plant": {"Fc": 0.224}})
        >>> cfg.plant.Fc, cfg.simulated_plant.Fc, cfg.simulated_plant.J
        (0.28, 0.224, 0.0023)
        """
        return self.plant if self.true_plant is None else self.true_plant

    def simulated(self) -> Config:
        """The configuration a simulator reads: :attr:`plant` replaced by the true plant
        (``true_plant`` then ``None``); ``self`` when there is no ``[true_plant]``."""
        if self.true_plant is None:
            return self
        return replace(self, plant=self.true_plant, true_plant=None)

    def structure(self) -> Structure:
        """The structural choices that key the symbolic derivation.

        A described plant (docs/plants.md) adds its structure's name and the digest of its
        description (:func:`plant_digest`).

        Raises
        ------
        ConfigError
            A described plant with ``settling_rule = "thesis"`` (its formulas are for the
            rigid axis's loops).
        """
        d = self.design
        plant: dict[str, Any] = {}
        if not self.plant.is_rigid:
            if d.settling_rule != "exact":
                raise ConfigError(f"design.settling_rule = {d.settling_rule!r} is not valid for "
                                  f"plant.structure = {self.plant.structure!r}: the thesis's formulas are "
                                  "for the rigid axis's loops; use settling_rule = 'exact' (the default)")
            from symdesign.config.plant_description import plant_digest
            desc = self.plant.description
            plant = {"plant": self.plant.structure, "plant_digest": plant_digest(desc),
                     "description": desc}
        return Structure(
            loop=d.loop, friction=d.friction, method=d.method, controller=d.controller,
            deadbeat_model=d.deadbeat_model, reference=self.reference.kind,
            tracking_degrees=d.tracking_degrees, feedback_degrees=d.feedback_degrees,
            settling_rule=d.settling_rule, **plant,
        )

    def numbers(self) -> dict[str, float]:
        """Values of the primary symbols (``PO`` as a fraction, ``T`` the sample time).

        ``Pv`` and ``Pp`` are absent when they are to be chosen automatically.
        ``sigma0``, ``sigma1`` are the plant's with ``friction = "lugre"`` and 0 otherwise
        (no other design model's closed forms hold them), so a true-plant model's keys
        never change another design's numbers.
        """
        d, r = self.design, self.reference
        lugre = d.design_model == "lugre"
        out = {
            "J": self.plant.J, "Fc": self.plant.Fc, "Fv": self.plant.Fv,
            "lam": d.lam, "T": d.sample_time, "Ts": d.settling_time,
            "PO": d.overshoot / 100.0, "A": r.amplitude, "omega": r.omega,
            "sigma0": float(self.plant.sigma0) if lugre else 0.0,
            "sigma1": float(self.plant.sigma1) if lugre else 0.0,
        }
        if d.Pv is not None:
            out["Pv"] = d.Pv
        if d.Pp is not None and d.loop == "position":
            out["Pp"] = d.Pp
        if not self.plant.is_rigid:
            # A described plant: its further parameters and the pole ratio (docs/plants.md).
            out.update(dict(self.plant.parameter_values or ()))
            out["pole_ratio"] = d.rho
        return out

    def to_dict(self) -> dict[str, Any]:
        """Plain data of the configuration (``None`` values left out), TOML-shaped."""
        def clean(obj: Any) -> dict[str, Any]:
            return {k: (list(v) if isinstance(v, tuple) else v)
                    for k, v in asdict(obj).items() if v is not None}
        plant = _plant_dict(self.plant)
        out = {"plant": plant, "design": clean(self.design),
               "reference": clean(self.reference), "limits": clean(self.limits)}
        if self.compensation.enabled:
            # Left out when off, so specs of uncompensated designs stay byte-identical.
            out["compensation"] = clean(self.compensation)
        if not self.codegen.is_default:
            # Likewise: only a non-default [codegen] table is part of the data.
            # retune = false is left out, so a float or delta table reads as it always did.
            out["codegen"] = {k: v for k, v in clean(self.codegen).items()
                              if not (k == "retune" and v is False)}
        if self.true_plant is not None:
            # Only when given, so specs, manifests and sweep hashes without it are unchanged.
            out["true_plant"] = _plant_dict(self.true_plant, default_model=True)
        return out

    def with_gains(self, *, Pv: float | None = None, Pp: float | None = None) -> Config:
        """A copy with the integral gain ``Pv`` and/or position gain ``Pp`` fixed.

        Each given gain is checked as in a configuration file (a finite number > 0).

        Examples
        --------
        >>> from symdesign.config import config_from_dict
        >>> cfg = config_from_dict({"plant": {"J": 0.0023, "Fc": 0.28, "Fv": 0.0176},
        ...                         "design": {"loop": "velocity"}})
        >>> cfg.with_gains(Pv=60).design.Pv
        60.0
        >>> cfg.with_gains(Pv=-50)
        Traceback (most recent call last):
        ...
        symdesign.errors.ParameterError: design.Pv = -50 must be > 0; leave it out to choose it automatically
        """
        d = self.design
        what = "; leave it out to choose it automatically"
        Pv = d.Pv if Pv is None else positive("design", "Pv", Pv, what)
        Pp = d.Pp if Pp is None else positive("design", "Pp", Pp, what)
        return replace(self, design=replace(d, Pv=Pv, Pp=Pp))


@dataclass(frozen=True)
class Compensation:
    """Friction compensation added to the generated inner loop (docs/compensation.md).

    ``feedforward`` adds ``Fc_hat shape(x)`` to the motor force, with ``x`` the inner
    loop's velocity demand ``rv`` (``"reference"``), the measured ``v``
    (``"measured"``, zero while ``|v| < deadzone``) or the reference trajectory's own
    velocity ``v_ref(t + lead Ti)`` (``"trajectory"``: ``r`` in the velocity loop,
    ``dr/dt`` in the position loop, from the reference's closed form; ``lead`` inner
    samples ahead, default 0).  ``estimator = "observer"`` adds the
    estimate ``d_hat`` of a disturbance observer of bandwidth ``observer_bandwidth``
    (rad/s); ``"adaptive"`` adapts ``Fc_hat`` from the design's ``Fc`` with the gain
    ``adaptation_gain``.  All off by default: the design and its generated files are
    then exactly those without compensation.

    Examples
    --------
    >>> Compensation().enabled, Compensation(estimator="observer").enabled
    (False, True)
    """

    feedforward: str = "none"
    shape: str = "sgn"
    deadzone: float | None = None
    estimator: str = "none"
    observer_bandwidth: float | None = None
    adaptation_gain: float | None = None
    #: ``feedforward = "trajectory"`` only: inner samples the reference velocity is read ahead.
    lead: int | None = None

    @property
    def enabled(self) -> bool:
        """Whether any compensation is added to the inner loop."""
        return self.feedforward != "none" or self.estimator != "none"


@dataclass(frozen=True)
class Codegen:
    """How the generated controllers store and compute their numbers (docs/embedded.md).

    ``precision`` is the C type of every number (``"double"`` or ``"float"``, which the
    Python module mirrors by rounding every operation to float32); ``realization`` is
    the outer law's form: ``"direct"`` (the polynomials' coefficients in ``q^-1``) or
    ``"delta"`` (the numerators in powers of the difference ``1 - q``, ``T`` times the
    delta operator, whose coefficients do not cancel as the sample time shrinks).
    ``retune`` moves the coefficients into the controller's state and adds
    ``set_parameters`` (C ``NAME_set_parameters``, Python ``Controller.set_parameters``),
    which re-evaluates them from the closed forms for new plant parameters
    (docs/retune.md).  The defaults give the files as they always were.

    Examples
    --------
    >>> Codegen().is_default, Codegen(precision="float").is_default
    (True, False)
    """

    precision: str = "double"
    realization: str = "direct"
    retune: bool = False

    @property
    def is_default(self) -> bool:
        """Whether every key has its default (the generated files are then unchanged)."""
        return self == Codegen()


def _plant_dict(plant: Plant, *, default_model: bool = False) -> dict[str, Any]:
    """``[plant]`` as TOML-shaped data, the structure's parameters as keys.

    The defaults are left out so that specs, manifests and sweep hashes of the rigid axis
    stay byte-identical: ``model = "coulomb"`` unless ``default_model`` (``[true_plant]``
    has always written its model).
    """
    out: dict[str, Any] = {}
    for key, value in asdict(plant).items():
        if value is None or key == "parameter_values":
            continue
        if (key, value) == ("model", "coulomb") and not default_model:
            continue
        if key == "signs":
            out[key] = {name: sign for name, sign in value}
        else:
            out[key] = list(value) if isinstance(value, tuple) else value
    out.update(dict(plant.parameter_values or ()))
    return out


#: The TOML tables and the dataclass each one fills.
TABLES: dict[str, type] = {"plant": Plant, "design": DesignOptions, "reference": Reference,
                           "limits": Limits, "compensation": Compensation, "codegen": Codegen,
                           "true_plant": Plant}
#: The keys each table accepts.
VALID_KEYS: dict[str, tuple[str, ...]] = {
    name: tuple(f.name for f in cls.__dataclass_fields__.values() if f.metadata.get("key", True))
    for name, cls in TABLES.items()
}
