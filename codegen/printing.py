"""Print the control law's arithmetic with SymPy's code printers; templates only place it.

The law (:mod:`symdesign.twin_law` states it) is built as SymPy expressions over
symbols whose names are the target language's own spelling of the state and the
constants (``self._r1`` in Python, ``s->r1`` and ``NAME_N1_0`` in C), then printed
with :func:`sympy.pycode` / :func:`sympy.ccode`.  The printers put terms in SymPy's
canonical order, so the same spec always prints the same text.

Examples
--------
>>> spec = {"name": "v", "N1": [2.0], "N2": [1.0, 0.5], "Dc": [1.0, 0.25], "loop": "velocity"}
>>> outer_terms(spec, "python")
'r*self.N1_0 - self.Dc_1*self._c1 - self.N2_0*y - self.N2_1*self._y1'
"""

from __future__ import annotations

from typing import Any

import sympy as sp

__all__ = ["constants", "outer_terms", "inner_terms", "number"]


def number(x: float) -> str:
    """The shortest text that reads back as exactly ``x`` (``repr`` of a float)."""
    return repr(float(x))


def _names(spec: dict[str, Any], lang: str) -> dict[str, Any]:
    name = spec["name"]
    if lang == "python":
        const = lambda c: f"self.{c}"  # noqa: E731
        state = lambda v: f"self._{v}"  # noqa: E731
    elif lang == "c":
        const = lambda c: f"{name}_{c}"  # noqa: E731
        state = lambda v: f"s->{v}"  # noqa: E731
    else:
        raise ValueError(f"language {lang!r} is not 'python' or 'c'")
    return {"const": const, "state": state}


def constants(spec: dict[str, Any]) -> list[tuple[str, str]]:
    """``(name, value)`` of every coefficient the law uses, in a fixed order."""
    out = [(f"N1_{i}", number(c)) for i, c in enumerate(spec["N1"])]
    out += [(f"N2_{i}", number(c)) for i, c in enumerate(spec["N2"])]
    out += [(f"Dc_{i}", number(c)) for i, c in enumerate(spec["Dc"]) if i > 0]
    out += [(f"K_{i}", number(k)) for i, k in enumerate(spec["K"])]
    out += [("Pv", number(spec["Pv"])), ("Ti", number(spec["Ti"]))]
    if spec.get("Pp") is not None:
        out.append(("Pp", number(spec["Pp"])))
    return out


def _print(expr: sp.Expr, lang: str) -> str:
    if lang == "python":
        return sp.pycode(expr, fully_qualified_modules=False)
    return sp.ccode(expr, standard="c99")


def _sum(terms: list[tuple[int, sp.Expr]]) -> sp.Expr:
    """The signed sum of ``terms``."""
    return sp.Add(*[t if sign > 0 else -t for sign, t in terms])


def outer_terms(spec: dict[str, Any], lang: str) -> str:
    """``sum N1_i r_{k-i} - sum N2_i y_{k-i} - sum Dc_i c_{k-i}`` as code."""
    n = _names(spec, lang)
    sym = sp.Symbol
    terms = []
    for i in range(len(spec["N1"])):
        terms.append((1, sym(n["const"](f"N1_{i}")) * sym("r" if i == 0 else n["state"](f"r{i}"))))
    for i in range(len(spec["N2"])):
        terms.append((-1, sym(n["const"](f"N2_{i}")) * sym("y" if i == 0 else n["state"](f"y{i}"))))
    for i in range(1, len(spec["Dc"])):
        terms.append((-1, sym(n["const"](f"Dc_{i}")) * sym(n["state"](f"c{i}"))))
    return _print(_sum(terms), lang)


def inner_terms(spec: dict[str, Any], lang: str) -> dict[str, str]:
    """The inner law's right-hand sides: ``rv``, ``u*`` and the integrator increment."""
    n = _names(spec, lang)
    sym = sp.Symbol
    c, q, v, w = sym("c"), sym("q"), sym("v"), sym(n["state"]("w"))
    rv_name = sym("rv")
    if spec["loop"] == "velocity":
        rv = c
        u = _sum([(1, w), (-1, sym(n["const"]("K_0")) * v)])
    else:
        rv = sym(n["const"]("Pp")) * (c - q)
        u = _sum([(1, w), (-1, sym(n["const"]("K_0")) * v), (-1, sym(n["const"]("K_1")) * q)])
    incr = sym(n["const"]("Ti")) * sym(n["const"]("Pv")) * (rv_name - v)
    return {"rv": _print(rv, lang), "u": _print(u, lang), "dw": _print(incr, lang)}
