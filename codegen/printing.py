"""Print the control law's arithmetic with SymPy's code printers; templates only place it.

The law is built as SymPy expressions over symbols whose names are the target
language's own spelling of the state and the constants (``self._r1`` in Python,
``s->r1`` and ``NAME_N1_0`` in C: each backend's ``printer.py``, found in
:data:`PRINTERS`) — the inner loop's by
:class:`~symdesign.designs.inner_loop.InnerLoop` itself (the numeric twin,
:mod:`symdesign.twin.law`, states the whole law independently) — then printed with
:func:`sympy.pycode` / :func:`sympy.ccode`.  The printers put terms in SymPy's canonical
order, so the same spec always prints the same text.

Examples
--------
>>> spec = {"name": "v", "N1": [2.0], "N2": [1.0, 0.5], "Dc": [1.0, 0.25], "loop": "velocity"}
>>> outer_terms(spec, "python")
'r*self.N1_0 - self.Dc_1*self._c1 - self.N2_0*y - self.N2_1*self._y1'
"""

from __future__ import annotations

from typing import Any

# SymPy loads on first use: rendering from cached terms (terms_cache.py) needs none.
from symdesign.codegen.c import printer as c_printer
from symdesign.codegen.lazy import sympy as sp
from symdesign.codegen.python import printer as python_printer
from symdesign.designs.inner_loop import InnerLoop

__all__ = ["constants", "outer_terms", "inner_terms", "number", "compensation_terms",
           "compensation_constants", "compensation_fields", "PRINTERS", "printer"]

#: Each target language's printer class (its backend folder's ``printer.py``).
PRINTERS = {"python": python_printer.Printer, "c": c_printer.Printer}


def number(x: float) -> str:
    """The shortest text that reads back as exactly ``x`` (``repr`` of a float)."""
    return repr(float(x))


def printer(spec: dict[str, Any], lang: str):
    """The printer of ``lang`` for the controller of ``spec``.

    Examples
    --------
    >>> printer({"name": "vel"}, "c").const("Pv")
    'vel_Pv'
    """
    try:
        return PRINTERS[lang](spec["name"])
    except KeyError:
        raise ValueError(f"language {lang!r} is not one of {', '.join(PRINTERS)}") from None


def constants(spec: dict[str, Any]) -> list[tuple[str, str]]:
    """``(name, value)`` of every coefficient the law uses, in a fixed order."""
    out = [(f"N1_{i}", number(c)) for i, c in enumerate(spec["N1"])]
    out += [(f"N2_{i}", number(c)) for i, c in enumerate(spec["N2"])]
    out += [(f"Dc_{i}", number(c)) for i, c in enumerate(spec["Dc"]) if i > 0]
    out += [(f"K_{i}", number(k)) for i, k in enumerate(spec["K"])]
    out += [("Pv", number(spec["Pv"])), ("Ti", number(spec["Ti"]))]
    if spec.get("Pp") is not None:
        out.append(("Pp", number(spec["Pp"])))
    return out + compensation_constants(spec)


def _sum(terms: list[tuple[int, sp.Expr]]) -> sp.Expr:
    """The signed sum of ``terms``."""
    return sp.Add(*[t if sign > 0 else -t for sign, t in terms])


def outer_terms(spec: dict[str, Any], lang: str) -> str:
    """``sum N1_i r_{k-i} - sum N2_i y_{k-i} - sum Dc_i c_{k-i}`` as code."""
    pr = printer(spec, lang)
    sym = sp.Symbol
    terms = []
    for i in range(len(spec["N1"])):
        terms.append((1, sym(pr.const(f"N1_{i}")) * sym("r" if i == 0 else pr.state(f"r{i}"))))
    for i in range(len(spec["N2"])):
        terms.append((-1, sym(pr.const(f"N2_{i}")) * sym("y" if i == 0 else pr.state(f"y{i}"))))
    for i in range(1, len(spec["Dc"])):
        terms.append((-1, sym(pr.const(f"Dc_{i}")) * sym(pr.state(f"c{i}"))))
    return pr.code(_sum(terms))


def inner_terms(spec: dict[str, Any], lang: str) -> dict[str, str]:
    """The inner law's right-hand sides: ``rv``, ``u*`` and the integrator increment.

    They are :class:`~symdesign.designs.inner_loop.InnerLoop`'s law, evaluated on the
    target language's symbols of the gains and the state.

    Examples
    --------
    >>> inner_terms({"name": "p", "loop": "position", "K": [1.0, 2.0]}, "c")
    {'rv': 'p_Pp*(c - q)', 'u': '-p_K_0*v - p_K_1*q + s->w', 'dw': 'p_Pv*p_Ti*(rv - v)'}

    A described plant's spec names the states ``K`` multiplies (``"states"``):

    >>> inner_terms({"name": "p", "loop": "position", "K": [1.0, 2.0, 3.0, 4.0],
    ...              "states": ["q", "v", "q_l", "v_l"]}, "python")["u"]
    '-q*self.K_0 - q_l*self.K_2 - self.K_1*v - self.K_3*v_l + self._w'
    """
    pr = printer(spec, lang)
    sym = sp.Symbol
    const = pr.const
    position = spec["loop"] == "position"
    law = InnerLoop(loop=spec["loop"], K=tuple(sym(const(f"K_{i}")) for i in range(len(spec["K"]))),
                    Pv=sym(const("Pv")), Pp=sym(const("Pp")) if position else None, Ti=sym(const("Ti")),
                    states=tuple(spec.get("states", ())))
    c, q, v, w = sym("c"), sym("q"), sym("v"), sym(pr.state("w"))
    rv = law.velocity_demand(c, q)
    u = law.state_force(w, {s: sym(s) for s in law.feedback_states})
    incr = law.integrator_increment(sym("rv"), v)
    comp = spec.get("compensation")
    if comp is not None:
        u = u + _compensation_force(comp, pr)
    return {"rv": pr.code(rv), "u": pr.code(u), "dw": pr.code(incr)}


# ---------------------------------------------------------------- friction compensation
# The compensation adds to the inner law (docs/compensation.md):
#   dfc   = max(-Fc, dfc + Ti gamma (sv (u1 - Fv_half (v + v1) - J_Ti (v - v1)) - Fc - dfc))
#           only while slipping one way over the last Ti (sgn v1 = sgn v = sv != 0): the
#           adaptive Coulomb estimate Fc + dfc follows the friction force the velocity
#           model J v' = u - Fv v - Fc sgn(v) implies, at the rate gamma (1/s)
#   s_ff  = sgn(x) or tanh(lam x), x = rv ("reference"), v ("measured": 0 while |v| < deadzone)
#           or v_ref ("trajectory": the reference's velocity at (n + lead) Ti, n the inner
#           samples since reset; r in the velocity loop, dr/dt in the position loop)
#   d_hat = p - obs_gain v                                (disturbance observer)
#   u*   += (Fc + dfc) s_ff + d_hat                       (dfc = 0 unless adaptive)
#   p    += obs_beta (u - Fv v - d_hat)                   (observer, from the applied u)
#   v1, u1 = v, u                                         (adaptive: the last v and applied u)
#   n    += 1                                             (trajectory: the inner-sample counter)
# The states dfc (the estimate's deviation from the design's Fc), v1, u1, p and n start at zero.

def compensation_constants(spec: dict[str, Any]) -> list[tuple[str, str]]:
    """``(name, value)`` of the compensation's constants; none without compensation."""
    comp = spec.get("compensation")
    if comp is None:
        return []
    out = []
    if comp["feedforward"] != "none":
        out.append(("Fc", number(comp["Fc"])))
        if comp["shape"] == "tanh":
            out.append(("lam", number(comp["lam"])))
        if comp["feedforward"] == "measured":
            out.append(("deadzone", number(comp["deadzone"])))
    if comp["feedforward"] == "trajectory":
        tr = comp["trajectory"]
        out.append(("ff_A", number(tr["amplitude"])))
        if tr["form"] in ("sin", "cos"):
            out.append(("ff_omega", number(tr["omega"])))
        if tr["form"] != "constant":
            out.append(("ff_lead", number(tr["lead"])))
    if comp["estimator"] == "adaptive":
        out += [("gamma", number(comp["gamma"])), ("Fv_half", number(comp["Fv"] / 2.0)),
                ("J_Ti", number(comp["J"] / comp["Ti"]))]
    if comp["estimator"] == "observer":
        out += [("Fv", number(comp["Fv"])), ("obs_beta", number(comp["obs_beta"])),
                ("obs_gain", number(comp["obs_gain"]))]
    return out


def compensation_fields(spec: dict[str, Any]) -> list[str]:
    """State fields the compensation adds after ``w``: ``dfc, v1, u1`` (adaptive), ``p`` (observer)."""
    comp = spec.get("compensation")
    if comp is None:
        return []
    return (["dfc", "v1", "u1"] if comp["estimator"] == "adaptive" else []) + (
        ["p"] if comp["estimator"] == "observer" else []) + (
        ["n"] if _counts_samples(comp) else [])


def _counts_samples(comp: dict[str, Any]) -> bool:
    """Whether the trajectory feedforward needs the time: the inner-sample counter ``n``."""
    return comp["feedforward"] == "trajectory" and comp["trajectory"]["form"] != "constant"


def _trajectory_velocity(comp: dict[str, Any], pr) -> str:
    """``v_ref`` at the inner sample's time ``(n + lead) Ti`` as code (README, "Friction
    compensation"): ``ff_A``, ``ff_A t``, ``ff_A sin(ff_omega t)`` or ``ff_A cos(ff_omega t)``."""
    sym = sp.Symbol
    tr = comp["trajectory"]
    amp = sym(pr.const("ff_A"))
    if tr["form"] == "constant":
        return pr.code(amp)
    t = sym(pr.const("Ti")) * (sym(pr.state("n")) + sym(pr.const("ff_lead")))
    if tr["form"] == "ramp":
        return pr.code(amp * t)
    arg = pr.code(sym(pr.const("ff_omega")) * t)
    call = f"math.{tr['form']}({arg})" if pr.language == "python" else f"{tr['form']}({arg})"
    return f"{pr.code(amp)}*{call}"


def _compensation_force(comp: dict[str, Any], pr) -> sp.Expr:
    sym = sp.Symbol
    force = sp.S.Zero
    if comp["feedforward"] != "none":
        fc = sym(pr.const("Fc"))
        if comp["estimator"] == "adaptive":
            fc = fc + sym(pr.state("dfc"))
        force += fc * sym("s_ff")
    if comp["estimator"] == "observer":
        force += sym("d_hat")
    return force


def compensation_terms(spec: dict[str, Any], lang: str) -> dict[str, str | None]:
    """The compensation's code: ``s_ff``, ``d_hat``, the ``dfc`` update and its condition
    ``slipping`` and sign ``sv``, the ``p`` update.

    Each is ``None`` when its part is off.

    Examples
    --------
    >>> comp = {"feedforward": "measured", "shape": "sgn", "estimator": "adaptive"}
    >>> t = compensation_terms({"name": "v", "compensation": comp}, "python")
    >>> t["s_ff"]
    '0.0 if -self.deadzone < v < self.deadzone else ((v > 0.0) - (v < 0.0))'
    >>> t["slipping"]
    '(self._v1 > 0.0 and v > 0.0) or (self._v1 < 0.0 and v < 0.0)'
    """
    comp = spec["compensation"]
    pr = printer(spec, lang)
    sym = sp.Symbol
    const, state = pr.const, pr.state
    out: dict[str, str | None] = {"s_ff": None, "d_hat": None, "dfc": None, "p": None,
                                  "dfc_floor": None, "slipping": None, "sv": None,
                                  "v_ref": None, "n_step": None}
    ff = comp["feedforward"]
    if ff == "trajectory":
        out["v_ref"] = _trajectory_velocity(comp, pr)
        if _counts_samples(comp):
            out["n_step"] = state("n")
    if ff != "none":
        x = {"reference": "rv", "measured": "v", "trajectory": "v_ref"}[ff]
        if comp["shape"] == "tanh":
            shape = pr.tanh(pr.code(sym(const("lam")) * sym(x)))
        else:
            shape = pr.sgn(x)
        if ff == "measured":
            shape = pr.zero_inside("v", const("deadzone"), shape)
        out["s_ff"] = shape
    if comp["estimator"] == "adaptive":
        v, v1, u1, dfc = sym("v"), sym(state("v1")), sym(state("u1")), sym(state("dfc"))
        friction = sym("sv") * (u1 - sym(const("Fv_half")) * (v + v1) - sym(const("J_Ti")) * (v - v1))
        step = sym(const("Ti")) * sym(const("gamma")) * (friction - sym(const("Fc")) - dfc)
        out["dfc"] = pr.code(dfc + step)
        out["dfc_floor"] = f"-{const('Fc')}"
        out["sv"] = pr.sgn("v")
        out["slipping"] = pr.same_sign(state("v1"), "v")
    if comp["estimator"] == "observer":
        v = sym("v")
        out["d_hat"] = pr.code(sym(state("p")) - sym(const("obs_gain")) * v)
        out["p"] = pr.code(sym(const("obs_beta")) * (sym("u") - sym(const("Fv")) * v - sym("d_hat")))
    return out

# ---------------------------------------------------------------- end of friction compensation
