"""The plain-data seam between a design and the templates.

:func:`controller_spec` turns an evaluated :class:`~symdesign.designs.evaluate.Design` into a
dict of strings, numbers and lists only — it survives ``json.dumps(sort_keys=True)``
unchanged, and its hash decides whether files must be regenerated.  Templates see
nothing else.

Examples
--------
>>> from symdesign.config import config_from_dict
>>> from symdesign.designs.evaluate import design
>>> cfg = config_from_dict({"plant": {"J": 0.0023, "Fc": 0.28, "Fv": 0.0176},
...                         "design": {"loop": "velocity", "Pv": 50.975}})
>>> spec = controller_spec(design(cfg), name="vel")
>>> spec["name"], spec["inner_ratio"], len(spec["N2"])
('vel', 20, 2)
"""

from __future__ import annotations

import hashlib
import json
import keyword
import math
import re
from typing import Any

from symdesign.designs.inner_loop import INNER_METHOD
from symdesign.designs.margins import controller_poles, controller_stable
from symdesign.errors import ConfigError
from symdesign.symbolic.cache import source_hash

__all__ = ["controller_spec", "spec_hash", "check_name", "check_states", "INNER_METHOD", "LUGRE_NOTE",
           "compensation_spec", "trajectory_spec", "unstable_compensator_note"]


#: What the inner loop of a ``friction = "lugre"`` design assumes (docs/simulation.md, "Dynamic friction models").
LUGRE_NOTE = ("design model: the LuGre linearization at rest restricted to z = q (presliding: the "
              "bristle deflection z equals the position q to first order, with the bristles "
              "unloaded at q = 0), so u = w - K1 v - K2 q feeds back z through q; "
              "K2 = J wn^2 - sigma0 cancels most of the bristle stiffness, and the loop holds "
              "only deep in presliding (steps far below Fs/sigma0)")



def unstable_compensator_note(design) -> str | None:
    """The line a generated file carries when its compensator ``1/Dc`` is unstable, else ``None``.

    Examples
    --------
    >>> from types import SimpleNamespace
    >>> unstable_compensator_note(SimpleNamespace(Dc=[1.0, 0.191597])) is None
    True
    >>> unstable_compensator_note(SimpleNamespace(Dc=[1.0, -1.25]))[:58]
    'the compensator 1/Dc(q) is UNSTABLE (pole z = 1.25, outsid'
    """
    if controller_stable(design):
        return None
    poles = ", ".join(f"{re:.6g}" + (f"{im:+.6g}j" if abs(im) > 1e-12 else "")
                      for re, im in controller_poles(design) if abs(complex(re, im)) >= 1.0)
    return (f"the compensator 1/Dc(q) is UNSTABLE (pole z = {poles}, outside the unit circle): the loop is "
            "stable only while it is closed and unsaturated; with c_max/u_max active, or the sensor "
            "lost, c diverges. Prefer effort-limited degrees or slower specs (docs/margins.md)")


# Matched with fullmatch: "$" alone would also match before a trailing newline ("vel\n").
_NAME = re.compile(r"[A-Za-z_][A-Za-z0-9_]*")
_C_RESERVED = {"auto", "break", "case", "char", "const", "continue", "default", "do", "double",
               "else", "enum", "extern", "float", "for", "goto", "if", "inline", "int", "long",
               "register", "restrict", "return", "short", "signed", "sizeof", "static", "struct",
               "switch", "typedef", "union", "unsigned", "void", "volatile", "while", "main"}


def check_name(name: str) -> str:
    """``name`` if it is a valid Python module name and C identifier prefix, else raise."""
    if (not isinstance(name, str) or not _NAME.fullmatch(name) or keyword.iskeyword(name)
            or name in _C_RESERVED):
        raise ConfigError(f"controller name {name!r} is not a valid identifier; use letters, "
                          "digits and '_', not starting with a digit (for example vel_case4_step)")
    return name


#: Names the generated ``inner_step`` uses itself: no measured state may take one.
_LAW_NAMES = frozenset({"c", "s", "self", "rv", "u", "u_star", "e", "r", "y", "v_ref", "sv", "s_ff",
                        "d_hat", "dfc", "math", "struct"})


def check_states(states) -> tuple[str, ...]:
    """A described design's feedback states, checked as ``inner_step``'s argument names.

    Each must be a Python and C identifier, used once, and none of the names the law
    uses itself (``c``, ``s``, ``rv``, ``u``, ...); else a one-line
    :class:`~symdesign.errors.ConfigError` naming it.

    Examples
    --------
    >>> check_states(("q", "v", "q_l", "v_l"))
    ('q', 'v', 'q_l', 'v_l')
    >>> check_states(("q", "v", "u"))                       # doctest: +ELLIPSIS
    Traceback (most recent call last):
    ...
    symdesign.errors.ConfigError: the plant's state 'u' cannot be an argument of the generated inner_step...
    """
    states = tuple(states)
    for x in states:
        if (not isinstance(x, str) or not _NAME.fullmatch(x) or keyword.iskeyword(x)
                or x in _C_RESERVED or x in _LAW_NAMES or x.startswith("_")):
            raise ConfigError(
                f"the plant's state {x!r} cannot be an argument of the generated inner_step: name "
                "the states with identifiers (letters, digits and '_', not starting with '_' or a "
                f"digit) other than {', '.join(sorted(_LAW_NAMES))} and C's keywords")
    if len(set(states)) != len(states):
        raise ConfigError(f"the plant's states {', '.join(states)} name one state twice; give "
                          "each state its own name")
    return states


def _check_described(design, cfg) -> tuple[str, ...]:
    """A described design's states, after refusing what its generated code does not do."""
    states = check_states(design.states)
    if len(design.K) != len(states):
        raise ConfigError(f"the design has {len(design.K)} gains K for the {len(states)} states "
                          f"{', '.join(states)}; a described design has one gain per feedback state")
    if cfg.codegen.retune:
        raise ConfigError(f"[codegen] retune = true is for the rigid axis; the {cfg.plant.structure!r} "
                          "plant's generated code stores its design's coefficients: set "
                          "codegen.retune = false and regenerate for new parameters")
    if cfg.compensation.enabled:
        raise ConfigError(f"[compensation] is for the rigid axis (its laws assume J v' = u - Fv v - "
                          f"F(v)); the {cfg.plant.structure!r} plant's generated code has none: "
                          "remove the [compensation] table (feedforward = 'none', estimator = 'none')")
    return states


def controller_spec(design, *, name: str) -> dict[str, Any]:
    """Plain data of the digital controller of ``design``, for the templates.

    A described plant's design (its ``states`` not empty) adds ``"states"``: the
    feedback states ``K`` multiplies, in ``K``'s order, which the generated
    ``inner_step`` takes after ``c``.  The rigid axis's spec has no such key.
    """
    check_name(name)
    cfg = design.config
    states = tuple(getattr(design, "states", ()))
    if states:
        _check_described(design, cfg)
    deadbeat = design.N1 is not None
    spec: dict[str, Any] = {
        "name": name,
        "loop": cfg.design.loop,
        "controller": cfg.design.controller,
        "T": cfg.design.sample_time,
        "Ti": cfg.design.inner_period,
        "inner_ratio": cfg.design.inner_ratio,
        "inner_method": INNER_METHOD,
        # Pole placement: the outer law degenerates to c = r.
        "N1": list(design.N1) if deadbeat else [1.0],
        "N2": list(design.N2) if deadbeat else [0.0],
        "Dc": list(design.Dc) if deadbeat else [1.0],
        "K": list(design.K),
        "Pv": design.Pv,
        "Pp": design.Pp,
        "u_max": cfg.limits.u_max,
        "c_max": cfg.limits.c_max,
        "config": _design_config(cfg),
        "derivation_hash": source_hash(),
    }
    if states:
        # Only a described plant's: the rigid spec (and so every file) is unchanged.
        spec["states"] = list(states)
    if cfg.design.design_model == "lugre":
        # Only LuGre designs carry the note, so the specs of the others are unchanged.
        spec["design_model_note"] = LUGRE_NOTE
    note = unstable_compensator_note(design)
    if note is not None:
        # Only an unstable compensator carries the note: every other spec (and file) is unchanged.
        spec["compensator_note"] = note
    if cfg.compensation.enabled:
        # Only when on: the spec (and so every file) of an uncompensated design is unchanged.
        spec["compensation"] = compensation_spec(cfg)
    if not cfg.codegen.is_default:
        # Likewise: only a non-default [codegen] table enters the spec.
        spec["precision"] = cfg.codegen.precision
        spec["realization"] = cfg.codegen.realization
    if cfg.codegen.retune:
        # Only with retune on: set_parameters's closed forms (docs/retune.md).
        from symdesign.codegen.retune import retune_spec
        spec["retune"] = retune_spec(design)
    json.dumps(spec, sort_keys=True, allow_nan=False)   # the seam is plain data, or fails here
    return spec


def _design_config(cfg) -> dict[str, Any]:
    """The configuration a controller is designed from: without ``[true_plant]``, which
    only the simulators read (so a true plant never changes a generated file)."""
    out = cfg.to_dict()
    out.pop("true_plant", None)
    if out["design"].get("settling_rule") == "thesis":
        # The rule the generated files had before it was a key: left out, so they stay
        # byte-identical (what is written is the design's record, never read back).
        del out["design"]["settling_rule"]
    return out


def spec_hash(spec: dict[str, Any]) -> str:
    """SHA-256 of the spec's sorted JSON: equal hashes give byte-identical files."""
    return hashlib.sha256(json.dumps(spec, sort_keys=True).encode()).hexdigest()


def compensation_spec(cfg) -> dict[str, Any]:
    """Plain data of the friction compensation of ``cfg`` (``[compensation]`` on).

    ``Fc`` is the design's Coulomb friction (the feedforward's, and the adaptive
    estimate's starting value); ``obs_beta = 1 - exp(-L Ti)`` is the observer's pole
    step at bandwidth ``L``, ``obs_gain = obs_beta J / Ti`` its velocity gain.

    Examples
    --------
    >>> from symdesign.config import config_from_dict
    >>> cfg = config_from_dict({"plant": {"J": 0.0023, "Fc": 0.28, "Fv": 0.0176},
    ...                         "design": {"loop": "velocity", "Pv": 50.975},
    ...                         "compensation": {"estimator": "observer"}})
    >>> c = compensation_spec(cfg)
    >>> c["feedforward"], c["estimator"], round(c["obs_beta"], 6)
    ('none', 'observer', 0.632121)
    """
    comp, p, d = cfg.compensation, cfg.plant, cfg.design
    Ti = d.inner_period
    out: dict[str, Any] = {"feedforward": comp.feedforward, "shape": comp.shape,
                           "estimator": comp.estimator, "Fc": p.Fc, "Fv": p.Fv, "J": p.J, "Ti": Ti,
                           "lam": d.lam, "deadzone": comp.deadzone, "obs_beta": None,
                           "obs_gain": None, "gamma": comp.adaptation_gain,
                           "observer_bandwidth": comp.observer_bandwidth}
    if comp.feedforward == "trajectory":
        # Only for this feedforward, so the specs of the others are unchanged.
        out["trajectory"] = trajectory_spec(cfg)
    if comp.estimator == "observer":
        beta = -math.expm1(-comp.observer_bandwidth * Ti)
        out["obs_beta"] = beta
        out["obs_gain"] = beta * p.J / Ti
    return out


def trajectory_spec(cfg) -> dict[str, Any]:
    """The reference velocity ``v_ref(t) = amplitude * form(omega t)`` of the trajectory
    feedforward: ``r`` in the velocity loop, ``dr/dt`` in the position loop.

    ``form`` is ``"constant"`` (``v_ref = amplitude``), ``"ramp"`` (``amplitude t``),
    ``"sin"`` or ``"cos"``; ``lead`` is in inner samples.  A position step's ``dr/dt``
    is zero after ``t = 0``: ``amplitude`` 0.

    Examples
    --------
    >>> from symdesign.config import config_from_dict
    >>> cfg = config_from_dict({"plant": {"J": 0.0023, "Fc": 0.28, "Fv": 0.0176},
    ...     "design": {"loop": "position"}, "reference": {"kind": "sine", "amplitude": 3.0},
    ...     "compensation": {"feedforward": "trajectory", "lead": 2}})
    >>> trajectory_spec(cfg)
    {'form': 'cos', 'amplitude': 6.0, 'omega': 2.0, 'lead': 2}
    """
    ref, loop = cfg.reference, cfg.design.loop
    A, w = ref.amplitude, ref.omega
    if loop == "velocity":
        form, amp = {"step": ("constant", A), "ramp": ("ramp", A), "sine": ("sin", A)}[ref.kind]
    else:
        form, amp = {"step": ("constant", 0.0), "ramp": ("constant", A),
                     "sine": ("cos", A * w)}[ref.kind]
    return {"form": form, "amplitude": float(amp), "omega": float(w),
            "lead": int(cfg.compensation.lead or 0)}

