"""A plant described as data: equations of motion as text, states, input, outputs, parameters.

A ``[plant]`` table names a built-in structure (``structure = "rigid"``, the default,
``"two_mass"`` or ``"rigid_current"``) or gives its own equations
(``structure = "custom"``, which may be left out when ``equations`` is given)::

    [plant]
    J = 0.0023          # J, Fc, Fv: the driven (motor) body's inertia and friction
    Fc = 0.28
    Fv = 0.0176
    equations = ["diff(q, t) = v", "J*diff(q, t, 2) = u - Fv*v - k*q - friction(v)"]
    states = ["q", "v"]
    input = "u"
    outputs = ["q"]
    k = 4.0             # every further key is a parameter of the equations
    signs = {k = "nonnegative"}   # optional: positive, nonnegative or real (the default)

Each built-in structure is one TOML file of this folder's ``structures/`` with the same
keys (``equations``, ``states``, ``input``, ``outputs``, ``signs``) and a ``summary`` and a
``meaning`` per parameter; its parameters' values are then keys of ``[plant]``.  Adding a
structure is adding one such file (docs/plants.md).

This module checks everything that can be checked on the text alone (the grammar of
:mod:`symdesign.config.equation_text`, every symbol known, the input and every state
used, every parameter used and given a value of its sign).  Whether the equations can
be solved for their highest derivatives is for the symbolic side
(:mod:`symdesign.symbolic.plants.description`), which parses the same text with SymPy.

Examples
--------
>>> rigid = builtin("rigid")
>>> rigid.states, rigid.input, rigid.parameters
(('q', 'v'), 'u', ('J', 'Fc', 'Fv'))
>>> builtin("two_mass").extra_parameters
('J_l', 'k', 'c', 'Fv_l')
>>> STRUCTURES
('rigid', 'rigid_current', 'two_mass', 'custom')
"""

from __future__ import annotations

import functools
import hashlib
import json
import math
import tomllib
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from symdesign.config.checks import number, shown
from symdesign.config.equation_text import RESERVED, read_side, split_equation
from symdesign.errors import ConfigError, ParameterError

__all__ = ["PlantDescription", "STRUCTURES", "BUILTIN_STRUCTURES", "SIGNS", "RIGID_PARAMETERS",
           "DESCRIPTION_KEYS", "TAKEN_NAMES", "builtin", "description_from_data", "parameter_values",
           "loop_design_unavailable", "MAX_EQUATIONS", "plant_digest"]

#: The folder of the built-in structures, one TOML file each.
STRUCTURES_DIR = Path(__file__).parent / "structures"
#: The built-in structures: ``rigid`` first, then the others by name.
BUILTIN_STRUCTURES: tuple[str, ...] = tuple(
    sorted((p.stem for p in STRUCTURES_DIR.glob("*.toml")), key=lambda n: (n != "rigid", n)))
#: Every value of ``[plant] structure``: the built-ins, and ``custom`` (the table's own equations).
STRUCTURES: tuple[str, ...] = (*BUILTIN_STRUCTURES, "custom")
#: The signs a parameter may be declared with (the symbol's assumption and the value's check).
SIGNS = ("positive", "nonnegative", "real")
#: The parameters every plant has (the driven body's inertia, Coulomb and viscous friction).
RIGID_PARAMETERS = ("J", "Fc", "Fv")
#: The keys that describe the plant's structure in a ``[plant]`` table or a structure file.
DESCRIPTION_KEYS = ("equations", "states", "input", "outputs", "signs")
#: Names no state, input or parameter may take: the grammar's own names, the design's
#: symbols (the friction models' and the specs'), and the ``[plant]`` table's other keys.
TAKEN_NAMES = (*RESERVED, "lam", "sigma0", "sigma1", "Fs", "vs", "T", "Ts", "PO", "Pv", "Pp", "A",
               "omega", "s", "model", "structure", *DESCRIPTION_KEYS, "summary", "meaning")
#: The most equations a description may have.
MAX_EQUATIONS = 32

_SIGN_RULE = {"positive": "> 0", "nonnegative": ">= 0", "real": "finite"}


@dataclass(frozen=True)
class PlantDescription:
    """A plant's equations of motion and their names, checked on the text.

    ``signs`` holds every parameter beyond :data:`RIGID_PARAMETERS`, in order, with its
    sign (:data:`SIGNS`); ``J``, ``Fc``, ``Fv`` keep the signs of the rigid axis
    (``J > 0``, ``Fc, Fv >= 0``).  ``meanings`` documents the parameters of a built-in.
    """

    name: str
    equations: tuple[str, ...]
    states: tuple[str, ...]
    input: str
    outputs: tuple[str, ...]
    signs: tuple[tuple[str, str], ...] = ()
    summary: str = ""
    meanings: tuple[tuple[str, str], ...] = ()

    @property
    def extra_parameters(self) -> tuple[str, ...]:
        """The parameters beyond ``J, Fc, Fv``, in their declared order."""
        return tuple(name for name, _ in self.signs)

    @property
    def parameters(self) -> tuple[str, ...]:
        """Every parameter: ``J, Fc, Fv``, then :attr:`extra_parameters`."""
        return (*RIGID_PARAMETERS, *self.extra_parameters)

    def sign(self, name: str) -> str:
        """The sign of parameter ``name`` (``J`` positive, ``Fc`` and ``Fv`` nonnegative)."""
        fixed = {"J": "positive", "Fc": "nonnegative", "Fv": "nonnegative"}
        return fixed.get(name) or dict(self.signs)[name]

    @property
    def friction_states(self) -> tuple[str, ...]:
        """The states a ``friction(v)`` term takes, in the order of :attr:`states`."""
        used = {v for eq in self.equations for side in split_equation(eq, self.name)
                for v in read_side(side, self.name).friction}
        return tuple(st for st in self.states if st in used)

    def to_dict(self) -> dict[str, Any]:
        """The description's keys as in a ``[plant]`` table (no values)."""
        out: dict[str, Any] = {"equations": list(self.equations), "states": list(self.states),
                               "input": self.input, "outputs": list(self.outputs)}
        if self.signs:
            out["signs"] = dict(self.signs)
        return out


def plant_digest(desc: PlantDescription) -> str:
    """SHA-256 (hex) of the description's canonical text: its equations, states, input,
    outputs and signs (not its name, summary or meanings), the plant part of a derivation's key.

    Examples
    --------
    >>> d = builtin("two_mass")
    >>> len(plant_digest(d)), plant_digest(d) == plant_digest(builtin("two_mass"))
    (64, True)
    """
    text = json.dumps({"equations": list(desc.equations), "states": list(desc.states),
                       "input": desc.input, "outputs": list(desc.outputs),
                       "signs": [list(p) for p in desc.signs]},
                      sort_keys=True, separators=(",", ":"), ensure_ascii=True)
    return hashlib.sha256(text.encode()).hexdigest()


def loop_design_unavailable(structure: str, what: str = "this command") -> str:
    """The one-line message for a command that is not available for a non-rigid plant yet."""
    return (f"plant.structure = {structure!r}: {what} is not available yet for this structure, so "
            f"{what} cannot run on it; 'symdesign design', 'check', 'generate', 'simulate', 'validate', "
            "'margins' and 'derive' run on it; use plant.structure = 'rigid' (the default) for the other commands")


@functools.cache
def builtin(name: str) -> PlantDescription:
    """The built-in structure ``name`` (one of :data:`BUILTIN_STRUCTURES`), read and checked."""
    if name not in BUILTIN_STRUCTURES:
        raise ConfigError(f"plant.structure = {shown(name)} is not valid; choose one of "
                          + ", ".join(repr(n) for n in STRUCTURES))
    path = STRUCTURES_DIR / f"{name}.toml"
    data = tomllib.loads(path.read_text(encoding="utf-8"))
    meanings = data.pop("meaning", {})
    summary = data.pop("summary", "")
    desc = description_from_data(data, name=name, where=f"structure {name!r} ({path.name})",
                                 extra=tuple(data.get("signs", {})))
    missing = [p for p in desc.extra_parameters if p not in meanings]
    if missing or set(meanings) - set(desc.parameters):          # pragma: no cover (a shipped file)
        raise ConfigError(f"{path.name}: [meaning] must describe exactly the parameters "
                          f"{', '.join(desc.extra_parameters)}")
    return PlantDescription(**{**desc.__dict__, "summary": summary,
                               "meanings": tuple((p, meanings[p]) for p in desc.extra_parameters)})


def _names(where: str, key: str, value: Any, *, single: bool = False) -> tuple[str, ...]:
    items = [value] if single else value
    form = "a name such as 'u'" if single else "a non-empty list of names such as ['q', 'v']"
    if (not single and (not isinstance(value, list) or not value)) or not all(
            isinstance(n, str) and n.isidentifier() and n.isascii() for n in items):
        raise ConfigError(f"{where}.{key} = {shown(value)} must be {form} (letters, digits, _)")
    taken = [n for n in items if n in TAKEN_NAMES or n.startswith("_")]
    if taken:
        raise ConfigError(f"{where}.{key}: {taken[0]!r} is a reserved name (the grammar's, the "
                          "design's or a [plant] key's); choose another name")
    if len(set(items)) != len(items):
        dup = next(n for n in items if items.count(n) > 1)
        raise ConfigError(f"{where}.{key} names {dup!r} twice; each name once")
    return tuple(items)


def description_from_data(data: Mapping[str, Any], *, name: str = "custom", where: str = "plant",
                          extra: tuple[str, ...] = ()) -> PlantDescription:
    """Check the description keys of ``data`` and return the :class:`PlantDescription`.

    ``extra`` names the parameters beyond ``J, Fc, Fv`` (for a ``[plant]`` table, its
    further keys); ``signs`` may give their signs (default ``real``).

    Raises
    ------
    ConfigError
        A key is missing or of the wrong form, an equation is outside the grammar, a
        symbol is unknown, the input or a state never appears, a parameter is unused.

    Examples
    --------
    >>> d = description_from_data({"equations": ["diff(x, t) = -a*x + u"], "states": ["x"],
    ...                            "input": "u", "outputs": ["x"]}, extra=("a",))
    >>> d.parameters, d.sign("a")
    (('J', 'Fc', 'Fv', 'a'), 'real')
    >>> description_from_data({"equations": ["diff(x, t) = -b*x + u"], "states": ["x"],
    ...                        "input": "u", "outputs": ["x"]})
    Traceback (most recent call last):
    ...
    symdesign.errors.ConfigError: plant.equations[0] uses the unknown symbol 'b'; ...
    """
    for key in ("equations", "states", "input", "outputs"):
        if key not in data:
            raise ConfigError(f"{where}.{key} is missing; a plant given by its equations needs "
                              "equations, states, input and outputs (docs/plants.md)")
    eqs = data["equations"]
    if (not isinstance(eqs, list) or not eqs or len(eqs) > MAX_EQUATIONS
            or not all(isinstance(e, str) for e in eqs)):
        raise ConfigError(f"{where}.equations = {shown(eqs)} must be a list of 1 to {MAX_EQUATIONS} "
                          "strings 'lhs = rhs', such as ['J*diff(q, t, 2) = u - Fv*v']")
    states = _names(where, "states", data["states"])
    inp = _names(where, "input", data["input"], single=True)[0]
    outputs = data["outputs"]
    if not isinstance(outputs, list) or not outputs or not all(isinstance(o, str) for o in outputs):
        raise ConfigError(f"{where}.outputs = {shown(outputs)} must be a non-empty list of measured "
                          "states or expressions of them, such as ['q']")
    signs_in = data.get("signs", {})
    if not isinstance(signs_in, Mapping):
        raise ConfigError(f"{where}.signs = {shown(signs_in)} must be a table name = sign, such as "
                          "{k = 'nonnegative'}")
    params = _names(where, "parameters", list(extra), single=False) if extra else ()
    for p, sign in signs_in.items():
        if p not in params:
            raise ConfigError(f"{where}.signs.{p}: {p!r} is not a parameter of this plant "
                              f"({', '.join(params) or 'it has none beyond J, Fc, Fv'}); give its value "
                              f"as {where}.{p} = ...")
        if sign not in SIGNS:
            raise ConfigError(f"{where}.signs.{p} = {shown(sign)} is not valid; choose one of "
                              + ", ".join(repr(s) for s in SIGNS))
    clash = [n for n in (*states, inp) if n in (*params, *RIGID_PARAMETERS)] + (
        [inp] if inp in states else [])
    if clash:
        raise ConfigError(f"{where}: {clash[0]!r} names two things (a state, the input or a "
                          "parameter); give each its own name")
    desc = PlantDescription(name=name, equations=tuple(eqs), states=states, input=inp,
                            outputs=tuple(outputs),
                            signs=tuple((p, signs_in.get(p, "real")) for p in params))
    _check_names(desc, where)
    return desc


def _check_names(desc: PlantDescription, where: str) -> None:
    """Every symbol known; the input and each state used; each parameter used; no ``t``."""
    known = {*desc.states, desc.input, *desc.parameters}
    valid = (f"states {', '.join(desc.states)}, the input {desc.input}, parameters "
             f"{', '.join(desc.parameters)}")
    used: set[str] = set()
    for i, eq in enumerate(desc.equations):
        at = f"{where}.equations[{i}]"
        for side in split_equation(eq, at):
            names = read_side(side, at)
            for n in names.names:
                if n == "t":
                    raise ConfigError(f"{at} = {eq!r} uses t outside diff(x, t): the equations must "
                                      "not depend on time explicitly (the plant is time-invariant)")
                if n not in known:
                    raise ConfigError(f"{at} uses the unknown symbol {n!r}; valid symbols are {valid}"
                                      + ("" if where != "plant" else
                                         f" (give a parameter's value as plant.{n} = ...)"))
            for x, _ in names.derivatives:
                if x not in desc.states:
                    raise ConfigError(f"{at}: diff({x}, t) differentiates {x!r}, which is not a "
                                      f"state; only states ({', '.join(desc.states)}) have derivatives")
            for v in names.friction:
                if v not in desc.states:
                    raise ConfigError(f"{at}: friction({v}) takes {v!r}, which is not a state; "
                                      f"friction acts on a velocity state ({', '.join(desc.states)})")
            used.update(names.names)
    if desc.input not in used:
        raise ConfigError(f"{where}: the input {desc.input!r} appears in no equation; the plant "
                          "needs an input (write it into the equation it drives)")
    for st in desc.states:
        if st not in used:
            raise ConfigError(f"{where}.states: the state {st!r} appears in no equation; every state "
                              "needs its equation (or leave it out of states)")
    for i, out in enumerate(desc.outputs):
        at = f"{where}.outputs[{i}]"
        names = read_side(out, at)
        if names.derivatives or names.friction:
            raise ConfigError(f"{at} = {out!r}: an output is a state or an expression of states and "
                              "parameters, without diff() or friction()")
        bad = [n for n in names.names if n not in (*desc.states, *desc.parameters)]
        if bad:
            raise ConfigError(f"{at} = {out!r} uses {bad[0]!r}, which is not a state or a parameter; "
                              f"outputs are measured states ({', '.join(desc.states)})")
        if not any(n in desc.states for n in names.names):
            raise ConfigError(f"{at} = {out!r} measures no state; name a state such as "
                              f"{desc.states[0]!r}")
        used.update(names.names)
    for p in desc.extra_parameters:
        if p not in used:
            raise ConfigError(f"{where}.{p} is a parameter that no equation or output uses; leave it "
                              "out, or use it in the equations")


def parameter_values(desc: PlantDescription, values: Mapping[str, Any], *,
                     table: str = "plant") -> tuple[tuple[str, float], ...]:
    """The values of the parameters beyond ``J, Fc, Fv``, each checked against its sign.

    Examples
    --------
    >>> parameter_values(builtin("two_mass"), {"J_l": 0.0069, "k": 50.0, "c": 0.01, "Fv_l": 0})
    (('J_l', 0.0069), ('k', 50.0), ('c', 0.01), ('Fv_l', 0.0))
    >>> parameter_values(builtin("two_mass"), {"J_l": 0.0069, "k": -50.0, "c": 0.01, "Fv_l": 0})
    Traceback (most recent call last):
    ...
    symdesign.errors.ParameterError: plant.k = -50.0 must be >= 0 (sign 'nonnegative' of structure 'two_mass')
    """
    out = []
    for p in desc.extra_parameters:
        if p not in values:
            meaning = dict(desc.meanings).get(p)
            raise ConfigError(f"{table}.{p} is missing; plant.structure = {desc.name!r} needs "
                              f"{', '.join(desc.extra_parameters)}"
                              + (f" ({p}: {meaning})" if meaning else ""))
        v = number(table, p, values[p])
        sign = desc.sign(p)
        if (sign == "positive" and not v > 0) or (sign == "nonnegative" and v < 0) or not math.isfinite(v):
            raise ParameterError(f"{table}.{p} = {shown(values[p])} must be {_SIGN_RULE[sign]} (sign "
                                 f"{sign!r} of structure {desc.name!r})")
        out.append((p, v))
    return tuple(out)
