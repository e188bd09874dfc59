"""The symbolic derivation of one controller structure: the SymPy pipeline a cache miss runs.

:func:`payload` takes a :class:`~symdesign.config.Structure` (loop, design model,
method, controller, deadbeat model, reference kind, degrees), derives the closed forms of
every design quantity as SymPy expressions in the primary symbols
(:mod:`symdesign.symbolic.symbols`) with a chain of named intermediates, and prints the
numeric evaluator of those closed forms.  The cache (:mod:`symdesign.symbolic.cache`,
which holds :func:`~symdesign.symbolic.cache.derive` and
:class:`~symdesign.symbolic.cache.Derivation`) calls it on a miss and stores the result,
so a new parameter set never imports this module.

Examples
--------
>>> from symdesign.config import Structure
>>> p = payload(Structure("velocity", "tanh", "settling", "deadbeat", "design", "step"))
>>> sorted(p), p["evaluator"].splitlines()[0][:12]
(['definitions', 'evaluator', 'facts', 'quantities'], 'def loop(J, ')
"""

from __future__ import annotations

import re
from typing import Any

import sympy as sp
from sympy.printing.numpy import NumPyPrinter

from symdesign.config import Structure
from symdesign.symbolic import deadbeat, loops, placement, reference, specs, statespace
from symdesign.symbolic.definitions import Definitions
from symdesign.symbolic.discretize import zoh
from symdesign.symbolic.expressions import ARGUMENTS, map_expressions
from symdesign.symbolic.symbols import T

__all__ = ["payload"]

# ----------------------------------------------------------------------------- derivation

def _derive_exprs(st: Structure) -> tuple[Definitions, dict[str, Any], dict[str, Any]]:
    """Run the SymPy derivation: definitions, quantities and the linear-model facts."""
    defs = Definitions()
    lm = statespace.linearize(st.loop, st.friction)
    zeta_e, wn_e, _ = specs.loop_specs(st.loop, st.method, st.settling_rule)
    zeta = None if zeta_e is None else defs.add("zeta_s", zeta_e)
    wn = defs.add("wn", wn_e)     # under "exact" the primary symbol wn_spec itself
    target = sp.expand(specs.target_polynomial(st.loop, zeta, wn))
    K_state = placement.placement_gains(lm, target)
    # Report K as in the thesis: [K] or [K1 (on v), K2 (on q)].
    K = list(reversed(K_state)) if st.loop == "position" else K_state
    lm_tf = lm if st.deadbeat_model == "design" else statespace.linearize(st.loop, "omit")
    num, den = loops.closed_loop(lm_tf, K_state)
    if len(num) != 1 or sp.simplify(num[0] - den[-1]) != 0:
        raise AssertionError(f"closed loop is expected to have unit DC gain, got {num}/{den}")
    n = len(den) - 1
    a = [defs.add(f"a{n - 1 - k}", c) for k, c in enumerate(den[1:])]
    zdefs, Np_e, Dp_e = zoh(a[-1], a, T)
    defs.extend(zdefs)
    # The deadbeat closed forms are written in Np_k, Dp_k: define them even when atomic.
    Np = [Np_e[0]] + [defs.add(f"Np_{k}", Np_e[k], force=True) for k in range(1, n + 1)]
    Dp = [Dp_e[0]] + [defs.add(f"Dp_{k}", Dp_e[k], force=True) for k in range(1, n + 1)]
    Nr_e, Dr_e = reference.internal_model(st.reference)
    Nr = [defs.add(f"Nr_{k}", c) for k, c in enumerate(Nr_e)]
    Dr = [Dr_e[0]] + [defs.add(f"Dr_{k}", c) for k, c in enumerate(Dr_e) if k > 0]
    quantities: dict[str, Any] = {
        "zeta": zeta_e, "wn": wn_e, "K": K,
        "target": {"den": sp.Poly(target, sp.Symbol("s")).all_coeffs()},
        "Tf": {"num": num, "den": den},
        "Np": Np, "Dp": Dp, "Nr": Nr, "Dr": Dr,
        "N1": None, "Q1": None, "N2": None, "Dc": None,
    }
    if st.controller == "deadbeat":
        N1, Q1, N2, Dc = deadbeat.deadbeat_polynomials(
            n, len(Dr) - 1, tracking_degrees=st.tracking_degrees,
            feedback_degrees=st.feedback_degrees)
        # Coefficients that are constants (Dr of a step, say) enter as numbers.
        consts = {sp.Symbol(f"Dr_{k}", real=True): c for k, c in enumerate(Dr) if k and c.is_Atom
                  and not isinstance(c, sp.Symbol)}
        for key, poly in zip(("N1", "Q1", "N2", "Dc"), (N1, Q1, N2, Dc)):
            quantities[key] = [sp.factor(sp.cancel(c.xreplace(consts))) for c in poly]
        # The coprimality checks' closed forms: the two pairs' resultants (kept out of the
        # quantities, which are the keys of design --json; printed into checks()).
        facts_resultants = deadbeat.resultants(n, len(Dr) - 1)
    else:
        facts_resultants = None
    ctrb = statespace.controllability(st.loop, st.friction)
    obsv = statespace.observability(st.loop, st.friction)
    facts = {
        "A": lm.A, "B": lm.B, "C": lm.C, "D": lm.D,
        "controllability": {"matrix": ctrb.matrix, "determinant": ctrb.determinant,
                            "condition": ctrb.condition, "rank": sp.Integer(ctrb.rank)},
        "observability": {"matrix": obsv.matrix, "determinant": obsv.determinant,
                          "condition": obsv.condition, "rank": sp.Integer(obsv.rank)},
    }
    facts["resultants"] = facts_resultants
    return defs, quantities, facts


# ------------------------------------------------------------------------ numeric evaluator

class _Printer(NumPyPrinter):
    def __init__(self):
        super().__init__({"allow_unknown_functions": True, "fully_qualified_modules": True})


def _shared_denominators(polys: dict[str, list[sp.Expr]]
                         ) -> tuple[dict[str, list[sp.Expr]], list[tuple[sp.Symbol, sp.Expr]]]:
    """The deadbeat coefficients with each denominator (a sum, the same for every
    coefficient of one equation: the resultant) replaced by a symbol printed once.

    Only whole subexpressions are named, so the printed arithmetic is unchanged.
    """
    dens: dict[sp.Expr, sp.Symbol] = {}
    for coeffs in polys.values():
        for c in coeffs:
            for node in sp.preorder_traversal(c):
                if node.is_Pow and node.exp.is_negative and node.base.is_Add and node.base not in dens:
                    dens[node.base] = sp.Symbol(f"_den{len(dens)}", real=True)
    out = {key: [c.xreplace(dens) for c in coeffs] for key, coeffs in polys.items()}
    return out, [(sym, den) for den, sym in dens.items()]


_POWER = re.compile(r"\b((?:Np|Dp|Dr)_[0-9]+)\*\*([0-9]+)\b(?![.(])")


def _shared_powers(body: list[str]) -> list[str]:
    """``body`` (printed lines) with each integer power of a coefficient symbol computed
    once, before it (``Np_3**2`` -> ``Np_3_pow2``), with fewer array powers.

    A square is ``x**2`` (numpy squares exactly as a product); a higher power is the
    next lower one times ``x`` (``Np_3_pow3 = Np_3_pow2*Np_3``): numpy's general array
    power costs up to a few hundred times a product on some arguments, and the product
    differs from it by a rounding or two.
    """
    used = sorted(set(_POWER.findall("\n".join(body))))
    top: dict[str, int] = {}
    for name, k in used:
        top[name] = max(top.get(name, 0), int(k))
    head = []
    for name in sorted(top):
        for k in range(2, top[name] + 1):
            head.append(f"    {name}_pow2 = {name}**2" if k == 2 else
                        f"    {name}_pow{k} = {name}_pow{k - 1}*{name}")
    return head + [_POWER.sub(lambda m: f"{m.group(1)}_pow{m.group(2)}", line) for line in body]


def _evaluator_source(defs: Definitions, quantities: dict[str, Any], facts: dict[str, Any],
                      arguments: tuple[str, ...] = ARGUMENTS,
                      outer_definitions: Definitions | None = None) -> str:
    """Python source of ``loop(...)`` and ``outer(...)`` evaluating the closed forms.

    ``arguments`` are ``loop``'s (a described plant's parameters follow
    :data:`ARGUMENTS`); ``outer_definitions``, the named intermediates of a deadbeat
    program, are printed in ``outer`` and ``checks`` before their results.
    """
    pr = _Printer()
    code = lambda e: pr.doprint(sp.sympify(e))  # noqa: E731
    lines = [f"def loop({', '.join(arguments)}, round_reference=None):"]
    for sym, expr in defs.items:
        lines.append(f"    {sym.name} = {code(expr)}")
        if sym.name.startswith(("Dr_", "Nr_")):
            lines.append(f"    if round_reference is not None: {sym.name} = round_reference({sym.name})")
    def lst(v):
        return "[" + ", ".join(code(e) for e in v) + "]"
    zeta = "None" if quantities["zeta"] is None else code(quantities["zeta"])
    ctrb = code(facts["controllability"]["determinant"])
    obsv = code(facts["observability"]["determinant"])
    lines.append("    return {")
    lines.append(f"        'zeta': {zeta}, 'wn': {code(quantities['wn'])}, 'K': {lst(quantities['K'])},")
    lines.append(f"        'target': {lst(quantities['target']['den'])},")
    lines.append(f"        'Tf_num': {lst(quantities['Tf']['num'])}, 'Tf_den': {lst(quantities['Tf']['den'])},")
    for key in ("Np", "Dp", "Nr", "Dr"):
        lines.append(f"        '{key}': {lst(quantities[key])},")
    lines.append(f"        'ctrb_det': {ctrb}, 'obsv_det': {obsv},")
    for mat in ("A", "B", "C", "D"):
        rows = ", ".join(lst(list(facts[mat].row(i))) for i in range(facts[mat].rows))
        lines.append(f"        '{mat}': [{rows}],")
    lines.append("    }")
    lines.append("")
    lines.append("def outer(Np, Dp, Dr):")
    if quantities["N1"] is None:
        lines.append("    return None")
    else:
        for name, v in (("Np", quantities["Np"]), ("Dp", quantities["Dp"]), ("Dr", quantities["Dr"])):
            for k in range(1, len(v)):
                lines.append(f"    {name}_{k} = {name}[{k}]")
        polys, dens = _shared_denominators({key: quantities[key] for key in ("N1", "Q1", "N2", "Dc")})
        body = [f"    {sym.name} = {code(den)}" for sym, den in dens]
        if outer_definitions is not None:
            body = [f"    {sym.name} = {code(e)}" for sym, e in outer_definitions.items] + body
        body.append("    return {" + ", ".join(
            f"'{key}': {lst(polys[key])}" for key in ("N1", "Q1", "N2", "Dc")) + "}")
        lines.extend(_shared_powers(body))
    lines.append("")
    lines.append("def checks(Np, Dp, Dr):")
    res = facts.get("resultants")
    if res is None:
        lines.append("    return None")
    else:
        for name, v in (("Np", quantities["Np"]), ("Dp", quantities["Dp"]), ("Dr", quantities["Dr"])):
            for k in range(1, len(v)):
                lines.append(f"    {name}_{k} = {name}[{k}]")
        head = ([] if outer_definitions is None else
                [f"    {sym.name} = {code(e)}" for sym, e in outer_definitions.items])
        lines.extend(_shared_powers(head + ["    return {" + ", ".join(
            f"'{key}': {code(res[key])}" for key in ("tracking", "feedback")) + "}"]))
    return "\n".join(lines) + "\n"


def _store(defs: Definitions, quantities: dict[str, Any], facts: dict[str, Any],
           extra: dict[str, Any] | None = None) -> dict[str, Any]:
    facts_plain = {
        k: (map_expressions(v, sp.srepr) if not isinstance(v, dict) else
            {kk: (map_expressions(vv, sp.srepr)) for kk, vv in v.items()})
        for k, v in facts.items() if k != "resultants"
    }
    if extra is None:
        return {
            "definitions": [[sym.name, sp.srepr(expr)] for sym, expr in defs.items],
            "quantities": map_expressions(quantities, sp.srepr),
            "facts": facts_plain,
            "evaluator": _evaluator_source(defs, quantities, facts),
        }
    # A described plant: its evaluator's arguments and the feedback states of K.
    return {
        "definitions": [[sym.name, sp.srepr(expr)] for sym, expr in defs.items],
        "quantities": map_expressions(quantities, sp.srepr),
        "facts": facts_plain,
        "evaluator": _evaluator_source(defs, quantities, facts, extra["arguments"],
                                       extra["outer_definitions"]),
        "states": list(extra["states"]),
    }


def payload(structure: Structure) -> dict[str, Any]:
    """Run the SymPy derivation of ``structure``: what a cache entry stores.

    ``definitions`` (``[name, srepr]`` in dependency order), ``quantities`` and ``facts``
    (closed forms as :func:`sympy.srepr` text) and ``evaluator`` (the printed numeric
    evaluator).  :func:`derive` calls it on a miss and counts it in
    :data:`DERIVATIONS_RUN`.

    Examples
    --------
    >>> p = payload(Structure("velocity", "omit", "settling", "deadbeat", "design", "step"))
    >>> sorted(p), p["evaluator"].splitlines()[0][:9]
    (['definitions', 'evaluator', 'facts', 'quantities'], 'def loop(')
    """
    if not structure.is_rigid:
        from symdesign.symbolic.plant_loop import derive_plant_loop
        return _store(*derive_plant_loop(structure))
    return _store(*_derive_exprs(structure))
