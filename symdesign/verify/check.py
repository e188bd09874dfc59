"""Symbolic design against the numeric twin, quantity by quantity.

Each quantity's difference is normwise relative: ``max|a - b| / max|b|`` over its
coefficients, so a coefficient that is zero in one design and 1e-18 in the other
does not count as a 100 % difference.  The deadbeat polynomials are the solution of a
linear system whose condition number ``kappa`` bounds how many digits either side can
have; their tolerance is ``max(tol, kappa * 1e-14)`` and the report says so.

Examples
--------
>>> from symdesign.config import config_from_dict
>>> cfg = config_from_dict({"plant": {"J": 0.0023, "Fc": 0.28, "Fv": 0.0176},
...                         "design": {"loop": "velocity", "Pv": 50.975}})
>>> report = compare(cfg)
>>> report.ok, report.worst < 1e-9
(True, True)
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from typing import Any

import numpy as np

from symdesign.config import Config
from symdesign.designs.evaluate import Design, design
from symdesign.twin.design import numeric_design

__all__ = ["Difference", "Report", "compare", "relative_difference", "COMPARED"]

COMPARED = ("zeta", "wn", "K", "target", "Tf.num", "Tf.den", "Np", "Dp", "Nr", "Dr",
            "N1", "Q1", "N2", "Dc", "controllable", "observable")
_DEADBEAT = ("N1", "Q1", "N2", "Dc")
_EPS_FACTOR = 1e-14


#: The quantities in descending powers of ``s``: of two lengths, the shorter is padded at
#: its front (its missing leading powers are zero), the others at their end.
_DESCENDING = ("target", "Tf.num", "Tf.den")


def relative_difference(a: Any, b: Any, *, descending: bool = False) -> float:
    """Normwise relative difference ``max|a - b| / max|b|`` (0 when both are None).

    Of two lengths the shorter is padded with zeros, at its end (ascending powers) or,
    with ``descending``, at its front.

    Examples
    --------
    >>> relative_difference([1.0, 2.0], [1.0, 2.0, 0.0]), relative_difference([2.0], [0.0, 2.0], descending=True)
    (0.0, 0.0)
    """
    if a is None and b is None:
        return 0.0
    if a is None or b is None:
        return float("inf")
    a = np.atleast_1d(np.asarray(a, dtype=float))
    b = np.atleast_1d(np.asarray(b, dtype=float))
    if a.shape != b.shape:
        n = max(a.size, b.size)
        if descending:
            a, b = np.pad(a, (n - a.size, 0)), np.pad(b, (n - b.size, 0))
        else:
            a, b = np.pad(a, (0, n - a.size)), np.pad(b, (0, n - b.size))
    scale = float(np.max(np.abs(b)))
    diff = float(np.max(np.abs(a - b)))
    if scale == 0.0:
        return diff
    return diff / scale


@dataclass(frozen=True)
class Difference:
    """One quantity's symbolic and numeric values, their difference and its tolerance."""

    quantity: str
    symbolic: Any
    numeric: Any
    difference: float
    tolerance: float

    @property
    def ok(self) -> bool:
        return bool(self.difference <= self.tolerance)


@dataclass(frozen=True)
class Report:
    """The comparison of one configuration."""

    design: Design
    differences: tuple[Difference, ...]

    @property
    def ok(self) -> bool:
        return all(d.ok for d in self.differences)

    @property
    def worst(self) -> float:
        return max(d.difference for d in self.differences)

    def to_dict(self) -> dict[str, Any]:
        return {"ok": self.ok,
                "quantities": {d.quantity: {"difference": d.difference, "tolerance": d.tolerance,
                                            "ok": d.ok} for d in self.differences},
                "sylvester_condition": self.design.sylvester_condition}


def _pick(values: dict[str, Any], key: str) -> Any:
    if key.startswith("Tf."):
        return values["Tf"][key[3:]]
    if key == "target":
        return values["target"]["den"]
    return values[key]


def compare(cfg: Config, *, tol: float = 1e-9) -> Report:
    """Design ``cfg`` symbolically and numerically and compare every quantity.

    Gains chosen automatically on the symbolic side are handed to the twin, so both
    designs use the same ``Pv``/``Pp``.  With ``[design] peak_command``/``peak_force``
    the minimal-degree design is compared (the effort-limited ``N1``, ``Q1`` add free
    parameters chosen numerically, :mod:`symdesign.designs.effort`; ``tests/test_effort.py``
    checks them independently).
    """
    if cfg.design.peak_command is not None or cfg.design.peak_force is not None:
        cfg = replace(cfg, design=replace(cfg.design, peak_command=None, peak_force=None))
    sym = design(cfg)
    twin = numeric_design(cfg.with_gains(Pv=sym.Pv, Pp=sym.Pp))
    return _compare(sym, twin, tol)


def _compare(sym: Design, twin: dict[str, Any], tol: float) -> Report:
    """The differences of every quantity, the same for every plant: ``K`` is compared in
    the order of its feedback states, which must be the same on both sides (``states``,
    compared when either side gives them: a described plant's)."""
    values = sym.to_dict()
    kappa = max(sym.sylvester_condition.values(), default=1.0)
    out = []
    states = (tuple(getattr(sym, "states", None) or values.get("states") or ()),
              tuple(twin.get("states") or ()))
    if any(states):
        same = states[0] == states[1]
        out.append(Difference("states", list(states[0]), list(states[1]),
                              0.0 if same else float("inf"), 0.0))
    for key in COMPARED:
        a, b = _pick(values, key), _pick(twin, key)
        t = max(tol, kappa * _EPS_FACTOR) if key in _DEADBEAT else tol
        out.append(Difference(key, a, b, relative_difference(a, b, descending=key in _DESCENDING), t))
    return Report(design=sym, differences=tuple(out))
