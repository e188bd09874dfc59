"""Reading a configuration: TOML, ``--set`` overrides, validation — the one place input is checked.

A configuration is a TOML file with the tables ``[plant]``, ``[design]``,
``[reference]``, ``[limits]`` and ``[compensation]`` (docs/configuration.md lists every
key).  :func:`load_config` reads it, applies ``--set table.key=value`` overrides, checks
every value once, and returns a frozen :class:`~symdesign.config.schema.Config`.  Both the
symbolic derivation and the numeric twin start from a ``Config``; this is the only code
they share.

Examples
--------
>>> cfg = config_from_dict({"plant": {"J": 0.0023, "Fc": 0.28, "Fv": 0.0176},
...                         "design": {"loop": "velocity", "Pv": 50.975}})
>>> cfg.design.loop, cfg.design.friction, cfg.numbers()["PO"]
('velocity', 'tanh', 0.05)
"""

from __future__ import annotations

import math
import os
import stat
import tomllib
from collections.abc import Mapping
from pathlib import Path
from typing import Any

from symdesign.config.checks import choice, number, positive, shown
from symdesign.config.plant_description import (
    BUILTIN_STRUCTURES,
    DESCRIPTION_KEYS,
    STRUCTURES,
    builtin,
    description_from_data,
    parameter_values,
)
from symdesign.config.schema import (
    TABLES,
    VALID_KEYS,
    Codegen,
    Compensation,
    Config,
    DesignOptions,
    Limits,
    Plant,
    Reference,
)
from symdesign.config.vocabulary import (
    ADAPTATION_GAIN_DEFAULT,
    CONTROLLERS,
    DEADBEAT_MODELS,
    DESIGN_MODEL_KEYS,
    ESTIMATORS,
    FEEDFORWARDS,
    FF_SHAPES,
    FRICTIONS,
    INNER_RATIO_DEFAULT,
    LOOPS,
    LUGRE_VELOCITY_LOOP,
    MAX_DIOPHANTINE_DEGREE,
    MAX_EXTRA_DEGREE_DEFAULT,
    MAX_FF_LEAD,
    MAX_INNER_RATIO,
    METHODS,
    OBSERVER_BANDWIDTH_DEFAULT,
    PLANT_MODEL_KEYS,
    PLANT_MODELS,
    PRECISIONS,
    REALIZATIONS,
    REFERENCE_KINDS,
    SETTLING_RULES,
)
from symdesign.errors import ConfigError, ParameterError, UnplaceableLoopError

__all__ = ["load_config", "config_from_dict", "apply_override"]


def load_config(path: str | Path, overrides: list[str] | tuple[str, ...] = ()) -> Config:
    """Read a TOML configuration, apply ``table.key=value`` overrides and validate it.

    Parameters
    ----------
    path
        The TOML file.
    overrides
        Strings ``"table.key=value"``; ``value`` is read as a TOML value, or as a
        bare string when it is not one (``design.loop=position``).

    Raises
    ------
    ConfigError
        The file is missing or not TOML, a key is unknown, a value has the wrong type.
    ParameterError
        A value is out of its valid range.
    """
    text, p = _read_text(path, "configuration file")
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise ConfigError(f"{str(p)!r} is not valid TOML: {exc}") from None
    if isinstance(overrides, (str, bytes)) or not isinstance(overrides, (list, tuple)):
        raise ConfigError(f"overrides = {shown(overrides)} must be a list of 'table.key=value' "
                          "strings (for example ['design.Pv=60'])")
    for item in overrides:
        apply_override(data, item)
    return config_from_dict(data)


#: The largest configuration file read (a configuration is a few hundred bytes).
MAX_CONFIG_BYTES = 1 << 20


def _read_text(path: Any, what: str) -> tuple[str, Path]:
    """The UTF-8 text of the regular file ``path`` (at most :data:`MAX_CONFIG_BYTES`), or
    :class:`ConfigError` saying why it cannot be read.

    Only regular files are opened: a FIFO would block, a device (``/proc/self/mem``,
    ``/dev/zero``) would fail or never end.
    """
    if isinstance(path, bool) or not isinstance(path, (str, os.PathLike)):
        raise ConfigError(f"{what} path = {shown(path)} must be a str or os.PathLike naming a TOML file")
    p = Path(path)
    if str(p) in ("", "."):
        raise ConfigError(f"{what} path is empty; give the path of a TOML file")
    try:
        st = p.stat()
    except FileNotFoundError:
        raise ConfigError(f"{what} {str(p)!r} does not exist; pass the path of a TOML file "
                          "such as examples/velocity_settling.toml") from None
    except (OSError, ValueError) as exc:
        reason = getattr(exc, "strerror", None) or str(exc)
        raise ConfigError(f"cannot read {what} {str(p)!r}: {reason}") from None
    if not stat.S_ISREG(st.st_mode):
        kind = "a folder" if stat.S_ISDIR(st.st_mode) else "not a regular file"
        raise ConfigError(f"{what} {str(p)!r} is {kind}; give the path of a TOML file")
    if st.st_size > MAX_CONFIG_BYTES:
        raise ConfigError(f"{what} {str(p)!r} has {st.st_size} bytes, more than the "
                          f"{MAX_CONFIG_BYTES} a configuration may have")
    try:
        with open(p, "rb") as fh:
            raw = fh.read(MAX_CONFIG_BYTES + 1)
    except OSError as exc:
        raise ConfigError(f"cannot read {what} {str(p)!r}: {exc.strerror or exc}") from None
    try:
        return raw.decode("utf-8"), p
    except UnicodeDecodeError as exc:
        raise ConfigError(f"{what} {str(p)!r} is not UTF-8 text (byte {exc.start}); save it as "
                          "UTF-8") from None


def apply_override(data: dict[str, Any], item: str) -> None:
    """Apply one ``table.key=value`` override to raw configuration data, in place."""
    if not isinstance(item, str):
        raise ConfigError(f"override {shown(item)} is not a string of the form table.key=value "
                          "(for example design.Pv=60)")
    if "=" not in item or "." not in item.split("=", 1)[0]:
        raise ConfigError(f"override {item!r} is not of the form table.key=value "
                          "(for example design.Pv=60)")
    dotted, raw = item.split("=", 1)
    table, key = (s.strip() for s in dotted.split(".", 1))
    raw = raw.strip()
    try:
        value = tomllib.loads(f"v = {raw}")["v"]
    except tomllib.TOMLDecodeError:
        value = raw
    if not table or not key:
        raise ConfigError(f"override {item!r} is not of the form table.key=value "
                          "(for example design.Pv=60)")
    tbl = data.setdefault(table, {})
    if not isinstance(tbl, dict):
        raise ConfigError(f"override {item!r}: [{table}] in the file is not a table")
    tbl[key] = value


def config_from_dict(data: Mapping[str, Any]) -> Config:
    """Validate raw configuration data (as read from TOML) into a :class:`Config`."""
    if not isinstance(data, Mapping):
        raise ConfigError(f"configuration data = {shown(data)} must be a mapping of tables, "
                          "such as {'plant': {...}, 'design': {...}}")
    for table in data:
        if table not in TABLES:
            raise ConfigError(f"unknown table [{table}]; valid tables are "
                              + ", ".join(f"[{t}]" for t in TABLES))
    for table, values in data.items():
        if not isinstance(values, Mapping):
            form = "an array of tables [[...]]" if isinstance(values, list) else type(values).__name__
            raise ConfigError(f"[{table}] must be a table of keys (for example [{table}] with "
                              f"one key = value per line), not {form} = {shown(values)}")
    raw = {name: dict(data.get(name, {})) for name in TABLES}
    for name, values in raw.items():
        # A plant's structure adds its parameters to the keys of [plant] (docs/plants.md).
        parameters = (_structure_parameters(values) if name == "plant" else
                      _structure_parameters(_true_structure(raw["plant"], values))
                      if name == "true_plant" else ())
        for key in values:
            if key not in VALID_KEYS[name] and key not in parameters:
                raise ConfigError(f"unknown key {name}.{key}; valid keys of [{name}] are "
                                  + ", ".join((*VALID_KEYS[name], *parameters)))
    # The design model's keys are allowed in [plant] whatever the true plant; an invalid
    # friction value is reported by _design below.
    plant = _plant(raw["plant"], raw["design"].get("friction"))
    design = _design(raw["design"])
    if design.friction == "lugre" and design.loop == "velocity":
        raise UnplaceableLoopError(LUGRE_VELOCITY_LOOP)
    reference = _reference(raw["reference"])
    limits = _limits(raw["limits"])
    compensation = _compensation(raw["compensation"], design)
    codegen = _codegen(raw["codegen"])
    true_plant = _true_plant(raw["plant"], raw["true_plant"]) if "true_plant" in data else None
    return Config(plant=plant, design=design, reference=reference, limits=limits,
                  compensation=compensation, codegen=codegen, true_plant=true_plant)


def _true_plant(plant: dict[str, Any], values: dict[str, Any]) -> Plant:
    """``[plant]`` overridden by ``[true_plant]``: the plant the simulators run.

    ``J``, ``Fc``, ``Fv`` come from ``[true_plant]`` where given, else from ``[plant]``;
    so do the dynamic-friction keys the true plant's ``model`` uses (a key of ``[plant]``
    that model does not use, such as the design model's ``sigma0``, is not inherited).
    Errors name ``true_plant.KEY``.
    """
    model = values.get("model", plant.get("model", "coulomb"))
    uses = PLANT_MODEL_KEYS.get(model, ()) if isinstance(model, str) else ()
    merged = {k: v for k, v in plant.items() if k in ("J", "Fc", "Fv") or k in uses}
    merged.update(_true_structure(plant, values))
    merged["model"] = model
    return _plant(merged, None, table="true_plant")


def _true_structure(plant: Mapping[str, Any], values: Mapping[str, Any]) -> dict[str, Any]:
    """``[true_plant]``'s structure keys and values: its own when it names a ``structure``
    (or gives ``equations``), with that structure's parameters as further keys, exactly as
    in ``[plant]``; else ``[plant]``'s structure and parameters, overridden by its keys."""
    if "structure" in values or "equations" in values:
        return dict(values)
    inherited = {k: v for k, v in plant.items()
                 if k in ("structure", *DESCRIPTION_KEYS) or k in _structure_parameters(plant)}
    return {**inherited, **values}


def _plant(values: dict[str, Any], friction: Any = None, *, table: str = "plant") -> Plant:
    for key in ("J", "Fc", "Fv"):
        if key not in values:
            raise ConfigError(f"{table}.{key} is missing; [{table}] needs J (> 0), Fc (>= 0) and Fv (>= 0)")
    J = positive(table, "J", values["J"], " (the inertia)")
    out = {"J": J}
    for key in ("Fc", "Fv"):
        v = number(table, key, values[key])
        if v < 0:
            raise ParameterError(f"{table}.{key} = {values[key]!r} is negative; friction must be >= 0")
        out[key] = v
    out.update(_plant_model(values, out["Fc"], friction, table=table))
    out.update(_structure(values, table))
    return Plant(**out)


def _structure_name(values: Mapping[str, Any]) -> Any:
    """``structure`` as given, or its default: ``custom`` with ``equations``, else ``rigid``."""
    return values.get("structure", "custom" if "equations" in values else "rigid")


def _structure_parameters(values: Mapping[str, Any]) -> tuple[str, ...]:
    """The keys of ``[plant]`` that are parameters of its structure (none for ``rigid``).

    A built-in structure's are its declared parameters; a ``custom`` plant's are every
    key that is not a key of :class:`Plant` (an unused one is refused by
    :func:`_structure`, which names it).
    """
    name = _structure_name(values)
    if name == "custom":
        return tuple(k for k in values if k not in VALID_KEYS["plant"])
    if isinstance(name, str) and name in BUILTIN_STRUCTURES:
        return builtin(name).extra_parameters
    return ()


def _structure(values: dict[str, Any], table: str) -> dict[str, Any]:
    """The ``Plant`` fields of the structure: nothing for ``rigid``; a built-in's name and
    parameter values; a custom plant's checked description and values."""
    name = choice(table, "structure", _structure_name(values), STRUCTURES)
    if name != "custom":
        for key in DESCRIPTION_KEYS:
            if key in values:
                raise ConfigError(f"{table}.{key} is only used with {table}.structure = 'custom' (a "
                                  f"plant given by its equations); {table}.structure = {name!r} has "
                                  "its equations built in (docs/plants.md)")
        if name == "rigid":
            return {}
        return {"structure": name,
                "parameter_values": parameter_values(builtin(name), values, table=table)}
    desc = description_from_data(values, where=table, extra=_structure_parameters(values))
    params = parameter_values(desc, values, table=table)
    return {"structure": "custom", "equations": desc.equations, "states": desc.states,
            "input": desc.input, "outputs": desc.outputs, "signs": desc.signs or None,
            "parameter_values": params or None}


def _plant_model(values: dict[str, Any], Fc: float, friction: Any = None, *,
                 table: str = "plant") -> dict[str, Any]:
    """``model`` and the dynamic-friction keys it needs (``PLANT_MODEL_KEYS``), checked.

    A key is required, and allowed, when the true plant (``model``) or the design model
    (``[design] friction``, ``DESIGN_MODEL_KEYS``) uses it.
    """
    model = choice(table, "model", values.get("model", "coulomb"), PLANT_MODELS)
    design_keys = DESIGN_MODEL_KEYS.get(friction, ()) if isinstance(friction, str) else ()
    needed = PLANT_MODEL_KEYS[model] + tuple(k for k in design_keys
                                              if k not in PLANT_MODEL_KEYS[model])
    uses = ", ".join(PLANT_MODEL_KEYS[model]) or "none of Fs, vs, sigma0, sigma1"
    if design_keys:
        uses += f" (and design.friction = {friction!r} uses {', '.join(design_keys)})"
    out: dict[str, Any] = {"model": model}
    for key in ("Fs", "vs", "sigma0", "sigma1"):
        if key in values and key not in needed:
            raise ConfigError(f"{table}.{key} is not used by {table}.model = {model!r}, which uses "
                              f"{uses}; leave it out or choose a model that uses it")
    for key in needed:
        if key not in values:
            if key in PLANT_MODEL_KEYS[model]:
                who, keys = f"{table}.model = {model!r}", PLANT_MODEL_KEYS[model]
            else:
                who, keys = f"design.friction = {friction!r} (the design model)", design_keys
            raise ConfigError(f"{table}.{key} is missing; {who} needs {', '.join(keys)}")
    if "Fs" in values:
        Fs = number(table, "Fs", values["Fs"])
        if Fs < Fc:
            raise ParameterError(f"static friction below Coulomb friction: {table}.Fs = {values['Fs']!r} "
                                 f"< {table}.Fc = {Fc!r}; give Fs >= Fc")
        out["Fs"] = Fs
    if "vs" in values:
        out["vs"] = positive(table, "vs", values["vs"], " (the Stribeck velocity)")
    if "sigma0" in values:
        out["sigma0"] = positive(table, "sigma0", values["sigma0"], " (the bristle stiffness)")
    if "sigma1" in values:
        s1 = number(table, "sigma1", values["sigma1"])
        if s1 < 0:
            raise ParameterError(f"{table}.sigma1 = {values['sigma1']!r} is negative; the bristle "
                                 "damping must be >= 0")
        out["sigma1"] = s1
    if model == "dahl" and Fc <= 0:
        raise ParameterError(f"{table}.Fc = {Fc!r} must be > 0 with {table}.model = 'dahl' "
                             "(the Dahl model divides by Fc)")
    if friction == "lugre" and Fc <= 0:
        raise ParameterError(f"{table}.Fc = {Fc!r} must be > 0 with design.friction = 'lugre' (the "
                             "bristle law divides by Fc + (Fs - Fc) exp(-(v/vs)^2), which tends to Fc)")
    if model == "lugre" and Fc <= 0:
        raise ParameterError(f"{table}.Fc = {Fc!r} must be > 0 with {table}.model = 'lugre' (the "
                             "bristle law divides by Fc + (Fs - Fc) exp(-(v/vs)^2), which tends to Fc)")
    return out


def _degrees(key: str, value: Any) -> tuple[int, int] | None:
    if value is None:
        return None
    if (not isinstance(value, list) or len(value) != 2
            or not all(isinstance(v, int) and not isinstance(v, bool) and v >= 0 for v in value)):
        raise ConfigError(f"design.{key} = {shown(value)} must be a list of two non-negative integers "
                          "[deg X, deg Y]; leave it out for the minimal degrees")
    if max(value) > MAX_DIOPHANTINE_DEGREE:
        raise ParameterError(f"design.{key} = {value!r}: each degree may be at most "
                             f"{MAX_DIOPHANTINE_DEGREE} (the symbolic solution's cost grows steeply "
                             "with the degree); leave it out for the minimal degrees, or set "
                             "design.peak_command / peak_force to search higher degrees numerically")
    return (value[0], value[1])


def _design(values: dict[str, Any]) -> DesignOptions:
    if "loop" not in values:
        raise ConfigError("design.loop is missing; choose 'velocity' or 'position'")
    d = DesignOptions(loop=choice("design", "loop", values["loop"], LOOPS))
    out: dict[str, Any] = {"loop": d.loop}
    out["friction"] = choice("design", "friction", values.get("friction", d.friction), FRICTIONS)
    out["method"] = choice("design", "method", values.get("method", d.method), METHODS)
    out["settling_rule"] = choice("design", "settling_rule",
                                  values.get("settling_rule", d.settling_rule), SETTLING_RULES)
    out["controller"] = choice("design", "controller", values.get("controller", d.controller),
                                CONTROLLERS)
    out["deadbeat_model"] = choice("design", "deadbeat_model",
                                    values.get("deadbeat_model", d.deadbeat_model), DEADBEAT_MODELS)
    lam = number("design", "lam", values.get("lam", d.lam))
    if out["friction"] == "tanh" and lam <= 0:
        raise ParameterError(f"design.lam = {values.get('lam')!r} must be > 0 with friction = 'tanh'")
    out["lam"] = lam
    for key in ("settling_time", "sample_time"):
        out[key] = positive("design", key, values.get(key, getattr(d, key)), " (a time in seconds)")
    po = number("design", "overshoot", values.get("overshoot", d.overshoot))
    if not 0 < po < 100:
        raise ParameterError(f"design.overshoot = {values.get('overshoot')!r} must lie in (0, 100) "
                             "percent (5 for 5 %)")
    out["overshoot"] = po
    for key in ("Pv", "Pp"):
        if key in values:
            out[key] = positive("design", key, values[key], "; leave it out to choose it automatically")
    if "pole_ratio" in values:
        rho = number("design", "pole_ratio", values["pole_ratio"])
        if not rho > 1.0:
            raise ParameterError(f"design.pole_ratio = {values['pole_ratio']!r} must be a number > 1 "
                                 "(the further placed poles at rho wn, beyond wn); default 5.0")
        out["pole_ratio"] = rho
    out["tracking_degrees"] = _degrees("tracking_degrees", values.get("tracking_degrees"))
    out["feedback_degrees"] = _degrees("feedback_degrees", values.get("feedback_degrees"))
    if "inner_sample_time" in values:
        ti = positive("design", "inner_sample_time", values["inner_sample_time"], " (seconds)")
        ratio = out["sample_time"] / ti
        if ti > out["sample_time"] or abs(ratio - round(ratio)) > 1e-9 * ratio:
            raise ParameterError(
                f"design.inner_sample_time = {values['inner_sample_time']!r} must divide "
                f"design.sample_time = {out['sample_time']!r} a whole number of times "
                f"(for example {out['sample_time'] / INNER_RATIO_DEFAULT:g})")
        if round(ratio) > MAX_INNER_RATIO:
            raise ParameterError(
                f"design.inner_sample_time = {values['inner_sample_time']!r} gives {ratio:.3g} inner "
                f"samples per outer sample; at most {MAX_INNER_RATIO} are allowed (give at least "
                f"{out['sample_time'] / MAX_INNER_RATIO:g} s)")
        out["inner_sample_time"] = ti
    out.update(_effort(values, out))
    return DesignOptions(**out)


def _effort(values: dict[str, Any], out: dict[str, Any]) -> dict[str, Any]:
    """The effort-limited deadbeat keys: ``peak_command``, ``peak_force``, ``max_extra_degree``."""
    eff: dict[str, Any] = {}
    for key in ("peak_command", "peak_force"):
        if key in values:
            eff[key] = positive("design", key, values[key], "; leave it out for no limit")
    if "max_extra_degree" in values:
        k = values["max_extra_degree"]
        if isinstance(k, bool) or not isinstance(k, int) or not 0 <= k <= 20:
            raise ConfigError(f"design.max_extra_degree = {k!r} must be an integer from 0 to 20 "
                              f"(default {MAX_EXTRA_DEGREE_DEFAULT})")
        eff["max_extra_degree"] = k
    if eff.keys() & {"peak_command", "peak_force"}:
        if out["controller"] != "deadbeat":
            raise ConfigError(f"design.peak_command/peak_force limit a deadbeat command, but "
                              f"design.controller = {out['controller']!r}; set it to 'deadbeat'")
        if out["tracking_degrees"] is not None:
            raise ConfigError(f"design.tracking_degrees = {list(out['tracking_degrees'])} and "
                              "design.peak_command/peak_force both choose the tracking degrees; leave "
                              "design.tracking_degrees out (the search starts at the minimal degrees)")
    return eff


def _limits(values: dict[str, Any]) -> Limits:
    out = {}
    for key in ("u_max", "c_max"):
        if key in values:
            out[key] = positive("limits", key, values[key], "; leave it out for no limit")
    return Limits(**out)


def _reference(values: dict[str, Any]) -> Reference:
    r = Reference()
    kind = choice("reference", "kind", values.get("kind", r.kind), REFERENCE_KINDS)
    amplitude = number("reference", "amplitude", values.get("amplitude", r.amplitude))
    if amplitude == 0:
        raise ParameterError("reference.amplitude = 0 gives no reference; give a non-zero amplitude")
    omega = positive("reference", "omega", values.get("omega", r.omega), " (rad/s)")
    digits = values.get("round_digits")
    if digits is not None and (isinstance(digits, bool) or not isinstance(digits, int) or digits < 1):
        raise ConfigError(f"reference.round_digits = {digits!r} must be an integer >= 1 "
                          "(significant digits), or left out for the exact internal model")
    return Reference(kind=kind, amplitude=amplitude, omega=omega, round_digits=digits)


def _compensation(values: dict[str, Any], design: DesignOptions) -> Compensation:
    """The ``[compensation]`` table, checked against the design it compensates."""
    ff = choice("compensation", "feedforward", values.get("feedforward", "none"), FEEDFORWARDS)
    est = choice("compensation", "estimator", values.get("estimator", "none"), ESTIMATORS)
    out: dict[str, Any] = {"feedforward": ff, "estimator": est}

    def unused(key: str, needs: str) -> None:
        if key in values:
            raise ConfigError(f"compensation.{key} is only used with {needs}; leave it out or "
                              f"set {needs}")

    if ff == "none":
        unused("shape", "compensation.feedforward = 'reference', 'measured' or 'trajectory'")
    else:
        out["shape"] = choice("compensation", "shape", values.get("shape", "sgn"), FF_SHAPES)
        if out["shape"] == "tanh" and design.lam <= 0:
            raise ParameterError(f"compensation.shape = 'tanh' uses design.lam = {design.lam!r}, "
                                 "which must be > 0")
    if ff == "measured":
        if "deadzone" not in values:
            raise ConfigError("compensation.deadzone is missing; feedforward = 'measured' needs "
                              "the velocity below which no friction is compensated (>= 0)")
        dz = number("compensation", "deadzone", values["deadzone"])
        if dz < 0:
            raise ParameterError(f"compensation.deadzone = {values['deadzone']!r} is negative; give "
                                 "a velocity >= 0")
        out["deadzone"] = dz
    else:
        unused("deadzone", "compensation.feedforward = 'measured'")
    if ff == "trajectory":
        lead = values.get("lead", 0)
        if isinstance(lead, bool) or not isinstance(lead, int) or not 0 <= lead <= MAX_FF_LEAD:
            raise ConfigError(f"compensation.lead = {shown(lead)} must be a whole number of inner "
                              f"samples from 0 to {MAX_FF_LEAD} (how far ahead the feedforward reads "
                              "the reference velocity; default 0)")
        out["lead"] = lead
    else:
        unused("lead", "compensation.feedforward = 'trajectory'")
    nyquist = math.pi / design.inner_period
    if est == "observer":
        bw = number("compensation", "observer_bandwidth",
                     values.get("observer_bandwidth", OBSERVER_BANDWIDTH_DEFAULT))
        if not 0 < bw <= nyquist:
            raise ParameterError(
                f"compensation.observer_bandwidth = {bw!r} must lie in (0, pi/Ti] = (0, {nyquist:.6g}] "
                f"rad/s (Ti = {design.inner_period!r} s, the inner sample time)")
        out["observer_bandwidth"] = bw
    else:
        unused("observer_bandwidth", "compensation.estimator = 'observer'")
    if est == "adaptive":
        if ff == "none":
            raise ConfigError("compensation.estimator = 'adaptive' adapts the feedforward's Coulomb "
                              "estimate, but compensation.feedforward = 'none'; set it to "
                              "'reference', 'measured' or 'trajectory'")
        out["adaptation_gain"] = positive(
            "compensation", "adaptation_gain", values.get("adaptation_gain", ADAPTATION_GAIN_DEFAULT),
            " (the adaptive estimate's rate, 1/s)")
    else:
        unused("adaptation_gain", "compensation.estimator = 'adaptive'")
    return Compensation(**out)

# ---------------------------------------------------------------- end of friction compensation


def _codegen(values: dict[str, Any]) -> Codegen:
    """The ``[codegen]`` table: how the generated controllers store their numbers."""
    precision = choice("codegen", "precision", values.get("precision", "double"), PRECISIONS)
    realization = choice("codegen", "realization", values.get("realization", "direct"), REALIZATIONS)
    retune = values.get("retune", False)
    if not isinstance(retune, bool):
        raise ConfigError(f"codegen.retune = {shown(retune)} is not a boolean; use true (the "
                          "coefficients live in the state and set_parameters re-evaluates them) "
                          "or false (the default)")
    return Codegen(precision=precision, realization=realization, retune=retune)
