"""The loop design of a described plant in closed form: what a cache miss of a non-rigid
:class:`~symdesign.config.Structure` derives (docs/plants.md, "The loop design of a
described plant").

The chain, for the plant's description (:mod:`symdesign.symbolic.plants`) and the loop
``[design] loop``:

1. **The loop's linear model.** The controlled output is the state ``q`` (position loop)
   or ``v`` (velocity loop); the linearization at rest under the design friction model,
   measuring that state, without the states nothing depends on
   (:meth:`~symdesign.symbolic.plants.linearization.StateSpace.reduced`).  Its ``n``
   states are the *feedback states* of ``K``.  A velocity loop whose model keeps a
   position state cannot hold a velocity (a stable loop with position feedback drives
   ``v`` to 0) and is refused.
2. **Placement.** With ``M = sI - A`` and ``N_j = [adj(M) B]_j`` (Cramer's rule: the
   determinant of ``M`` with column ``j`` replaced by ``B``), the matrix determinant
   lemma gives ``det(sI - A + B K) = det(M) + sum_j K_j N_j(s)``: linear in ``K``, so
   matching it to the placed polynomial (:func:`~symdesign.symbolic.specs.placed_polynomial`)
   is one linear system of order ``n``.
3. **The hierarchical loops** ``u = w - K x``, ``w' = Pv (rv - v)`` (and ``rv = Pp (rp - q)``).
   State feedback keeps the numerators, so ``x_j = N_j / P w`` with ``P`` the placed
   polynomial, and::

       velocity: Tf = Pv N_v / (s P + Pv N_v),
       position: Tf = Pv Pp N_q / (s P + Pv N_v + Pv Pp N_q),

   of order ``n + 1``, with the plant's zeros in the numerator.  Under
   ``deadbeat_model = "viscous"`` ``P`` and ``N`` are the ``omit`` linearization's, with
   the same ``K``.
4. **ZOH** of ``Tf`` by :func:`~symdesign.symbolic.zoh_poles.zoh_poles` (order up to 6),
   the reference's internal model, and the two Diophantine equations at
   ``deg Np = deg Dp = n + 1``: by :func:`~symdesign.symbolic.deadbeat.deadbeat_polynomials`
   up to degree 3, by ``symdesign.symbolic.deadbeat_program`` beyond.

The printed evaluator takes :data:`~symdesign.symbolic.expressions.ARGUMENTS`, then the
plant's parameters beyond ``J, Fc, Fv`` in the description's order, then
``pole_ratio`` (:func:`arguments`).

Examples
--------
>>> from symdesign.config.plant_description import builtin
>>> lm = loop_model(builtin("rigid_current"), "velocity", "omit")
>>> lm.states, lm.A
(('v', 'i'), Matrix([
[-Fv/J, Kt/J],
[-Ke/L, -R/L]]))
"""

from __future__ import annotations

from typing import Any

import sympy as sp

from symdesign.config import Structure
from symdesign.config.plant_description import PlantDescription, builtin
from symdesign.errors import ConfigError
from symdesign.symbolic import deadbeat, reference, specs
from symdesign.symbolic.definitions import Definitions
from symdesign.symbolic.expressions import ARGUMENTS
from symdesign.symbolic.plants.description import parse_description
from symdesign.symbolic.plants.linearization import StateSpace, generic_rank, linearize_system
from symdesign.symbolic.statespace import Rank
from symdesign.symbolic.symbols import PO, Pp, Pv, T, s, wn_spec
from symdesign.symbolic.zoh_poles import MAX_ORDER, zoh_poles

__all__ = ["POLE_RATIO", "MAX_STATES", "loop_model", "position_states", "arguments",
           "loop_polynomials", "placement_matrix", "derive_plant_loop"]

#: The symbol of ``[design] pole_ratio`` in the closed forms (the evaluator's last argument).
POLE_RATIO = sp.Symbol("pole_ratio", positive=True)
#: The most feedback states a loop may have: ``Tf`` of order ``n + 1 <= 6``.
MAX_STATES = MAX_ORDER - 1
#: The largest ``deg Np`` whose Diophantine solution is expanded (beyond: a straight-line program).
EXPANDED_DEGREE = 3


def description_of(st: Structure) -> PlantDescription:
    """The plant description of a non-rigid structure (the built-in named, or its own)."""
    return st.description if st.description is not None else builtin(st.plant)


def position_states(desc: PlantDescription, model: str = "omit") -> tuple[str, ...]:
    """The states whose rate is another state (``diff(x, t) = v``): the positions.

    Examples
    --------
    >>> position_states(builtin("two_mass"))
    ('q', 'q_l')
    """
    system = parse_description(desc, model)
    xs = set(system.x)
    return tuple(name for name, rate in zip(system.states, system.f, strict=True) if rate in xs)


def loop_model(desc: PlantDescription, loop: str, model: str) -> StateSpace:
    """The loop's linear model: the linearization under ``model`` measuring ``q`` (position
    loop) or ``v`` (velocity loop), reduced.

    Raises
    ------
    ConfigError
        The description has no state of that name; a velocity loop keeps a position state;
        the loop has more than :data:`MAX_STATES` states.
    """
    y = "q" if loop == "position" else "v"
    if y not in desc.states:
        raise ConfigError(f"design.loop = {loop!r} controls the state {y!r}, which plant "
                          f"{desc.name!r} does not have (its states: {', '.join(desc.states)}); name the "
                          f"driven body's {'position' if y == 'q' else 'velocity'} {y!r}")
    system = parse_description(desc, model)
    ss = linearize_system(system)
    i = ss.states.index(y)
    C = sp.zeros(1, ss.order)
    C[0, i] = 1
    lm = StateSpace(ss.name, ss.model, ss.states, ss.input, (y,), ss.A, ss.B, C,
                    sp.zeros(1, 1)).reduced()
    if loop == "velocity":
        kept = [x for x in position_states(desc) if x in lm.states]
        if kept:
            raise ConfigError(f"design.loop = 'velocity' on plant {desc.name!r}: its velocity loop keeps "
                              f"the position state(s) {', '.join(kept)} (through a spring), and a stable "
                              "loop with position feedback drives v to 0, so it cannot hold a velocity; "
                              "use design.loop = 'position', or a custom description written in the "
                              "deflection d = q - q_l")
    if lm.order > MAX_STATES:
        raise ConfigError(f"plant {desc.name!r}: the {loop} loop has {lm.order} states, so Tf has order "
                          f"{lm.order + 1}; the closed-form ZOH goes up to order {MAX_ORDER} "
                          f"(at most {MAX_STATES} states)")
    return lm


def loop_polynomials(lm: StateSpace) -> tuple[sp.Expr, list[sp.Expr]]:
    """``det(sI - A)`` and ``N_j = [adj(sI - A) B]_j`` (polynomials in ``s``), so that
    ``det(sI - A + B K) = det(sI - A) + sum_j K_j N_j``.

    Examples
    --------
    >>> char, N = loop_polynomials(loop_model(builtin("rigid"), "position", "omit"))
    >>> sp.factor(char), N
    (s*(Fv + J*s)/J, [1/J, s/J])
    """
    M = s * sp.eye(lm.order) - lm.A
    char = sp.expand(M.det(method="berkowitz"))
    N = []
    for j in range(lm.order):
        Mj = sp.Matrix(M)
        Mj[:, j] = lm.B
        N.append(sp.expand(Mj.det(method="berkowitz")))
    return char, N


def _coeffs(poly: sp.Expr, n: int) -> list[sp.Expr]:
    """Coefficients of ``s^0 .. s^(n-1)`` of ``poly``."""
    p = sp.Poly(sp.expand(poly), s)
    return [p.coeff_monomial(s**i) for i in range(n)]


def _cleared(values: list[sp.Expr]) -> tuple[list[sp.Expr], sp.Expr]:
    """``values`` times their common denominator (polynomials), and that denominator."""
    fracs = [sp.fraction(sp.cancel(sp.together(v))) for v in values]
    den = sp.lcm_list([d for _, d in fracs]) if fracs else sp.S.One
    return [sp.expand(n * sp.cancel(den / d)) for n, d in fracs], den


def placement_matrix(char: sp.Expr, N: list[sp.Expr], target: sp.Expr, n: int
                     ) -> tuple[sp.Matrix, sp.Matrix]:
    """``(M, r)`` with ``M K = r`` the placement's coefficient equations: ``M[i, j]`` the
    coefficient of ``s^i`` in ``N_j``, ``r_i`` that of ``target - det(sI - A)``.

    ``det M = (-1)^(n (n - 1) / 2) det [B, AB, ..., A^(n-1) B]``: ``N(s) = adj(sI - A) B``
    is the controllability matrix times a Hankel matrix of the characteristic
    polynomial's coefficients with ones on its anti-diagonal.
    """
    rows = [_coeffs(Nj, n) for Nj in N]
    M = sp.Matrix(n, n, lambda i, j: rows[j][i])
    return M, sp.Matrix(_coeffs(sp.expand(target - char), n))


def _placement(char: sp.Expr, N: list[sp.Expr], target: sp.Expr, n: int) -> list[sp.Expr]:
    """``K`` with ``char + sum K_j N_j = target``: one linear system in ``K``, solved by
    Cramer's rule on the system with its denominators cleared (polynomial determinants)."""
    M, rhs = placement_matrix(char, N, target, n)
    cols = [_cleared(list(M.col(j))) for j in range(n)]
    Mp = sp.Matrix.hstack(*[sp.Matrix(c) for c, _ in cols])
    rp, r = _cleared(list(rhs))
    det = sp.expand(Mp.det(method="berkowitz"))
    if det == 0:
        raise ConfigError("the loop's model is not controllable for any parameter values, so its "
                          "poles cannot be placed")
    out = []
    for j in range(n):
        Mj = sp.Matrix(Mp)
        Mj[:, j] = sp.Matrix(rp)
        out.append(sp.cancel(sp.expand(Mj.det(method="berkowitz")) * cols[j][1] / (r * det)))
    return out


def _rank(matrix: sp.Matrix, det: sp.Expr | None = None) -> Rank:
    """The rank facts of a square controllability or observability matrix: its determinant
    (factored; ``det`` when known), the condition that it does not vanish (a factor the
    parameters' signs keep from vanishing drops out) and the generic rank."""
    det = sp.factor(sp.cancel(matrix.det(method="berkowitz") if det is None else det))
    num, _ = sp.fraction(det)
    if num == 0:
        cond: sp.Basic = sp.false
    else:
        _, factors = sp.factor_list(num)
        cond = sp.And(*[sp.Ne(base, 0) for base, _ in factors if not base.is_nonzero])
    return Rank(matrix=matrix, determinant=det, condition=cond, rank=generic_rank(matrix))


def arguments(desc: PlantDescription) -> tuple[str, ...]:
    """The printed evaluator's arguments for ``desc``.

    Examples
    --------
    >>> arguments(builtin("rigid_current"))[-5:]
    ('L', 'R', 'Kt', 'Ke', 'pole_ratio')
    """
    return (*ARGUMENTS, *desc.extra_parameters, POLE_RATIO.name)


def _descending(poly: sp.Expr) -> list[sp.Expr]:
    return sp.Poly(sp.expand(poly), s).all_coeffs()


def _closed_loop(loop: str, P: sp.Expr, N_v: sp.Expr, N_q: sp.Expr | None
                 ) -> tuple[list[sp.Expr], list[sp.Expr]]:
    """``Tf`` as descending ``(num, den)``, ``den`` monic (``P`` monic)."""
    if loop == "velocity":
        num, den = Pv * N_v, s * P + Pv * N_v
    else:
        num, den = Pv * Pp * N_q, s * P + Pv * N_v + Pv * Pp * N_q
    den_c = [sp.factor(sp.cancel(c)) for c in _descending(den)]
    lc = den_c[0]
    num_c = [sp.factor(sp.cancel(c / lc)) for c in _descending(num)]
    den_c = [sp.factor(sp.cancel(c / lc)) for c in den_c]
    return num_c, den_c


def _deadbeat(degree: int, dr_degree: int, st: Structure, Dr: list[sp.Expr]):
    """``N1, Q1, N2, Dc``, the resultants and the program's definitions (or ``None``)."""
    if degree <= EXPANDED_DEGREE:
        polys = deadbeat.deadbeat_polynomials(degree, dr_degree, tracking_degrees=st.tracking_degrees,
                                              feedback_degrees=st.feedback_degrees)
        consts = {sp.Symbol(f"Dr_{k}", real=True): c for k, c in enumerate(Dr) if k and c.is_Atom
                  and not isinstance(c, sp.Symbol)}
        out = [[sp.factor(sp.cancel(c.xreplace(consts))) for c in poly] for poly in polys]
        return out, deadbeat.resultants(degree, dr_degree), None
    try:
        from symdesign.symbolic.deadbeat_program import deadbeat_program
    except ImportError:
        raise ConfigError(f"the loop needs the Diophantine equations at deg Np = {degree}; their "
                          f"closed form beyond degree {EXPANDED_DEGREE} is a straight-line program "
                          "(symdesign.symbolic.deadbeat_program), not available in this version") from None
    pdefs, N1, Q1, N2, Dc, res = deadbeat_program(degree, dr_degree, tracking_degrees=st.tracking_degrees,
                                                  feedback_degrees=st.feedback_degrees)
    return [list(N1), list(Q1), list(N2), list(Dc)], dict(res), pdefs


def derive_plant_loop(st: Structure) -> tuple[Definitions, dict[str, Any], dict[str, Any], dict[str, Any]]:
    """The closed forms of a described plant's loop: definitions, quantities, facts, and
    what the printer needs besides (``arguments``, ``states``, the deadbeat program's
    definitions ``outer_definitions`` or ``None``).

    Raises
    ------
    ConfigError
        As :func:`loop_model`; a name of the plant's parameters is one of the
        derivation's intermediates.
    """
    desc = description_of(st)
    lm = loop_model(desc, st.loop, st.friction)
    n = lm.order
    defs = Definitions()
    zeta: sp.Expr | None = None
    zeta_e: sp.Expr | None = None
    if st.loop == "position" and st.method == "settling":
        zeta_e = specs.damping_ratio(PO)
        zeta = defs.add("zeta_s", zeta_e)
    elif st.loop == "position" and n == 2:
        zeta_e = zeta = specs.ITAE_COEFFICIENTS[2][1] / 2
    target = sp.expand(specs.placed_polynomial(st.loop, st.method, n, zeta, wn_spec, POLE_RATIO))
    char, N = loop_polynomials(lm)
    K_e = _placement(char, N, target, n)
    K = [defs.add(f"K_{x}", k, force=True) for x, k in zip(lm.states, K_e, strict=True)]
    iv = lm.states.index("v") if "v" in lm.states else None
    if iv is None:
        raise ConfigError(f"plant {desc.name!r}: the {st.loop} loop's model has no velocity state 'v' "
                          f"(its states: {', '.join(lm.states)}), which the velocity loop integrates")
    iq = lm.states.index("q") if st.loop == "position" else None
    if st.deadbeat_model == "design":
        P, N_tf = target, N
    else:
        lm0 = loop_model(desc, st.loop, "omit")
        if lm0.states != lm.states:
            raise ConfigError(f"deadbeat_model = 'viscous': the omit model's states {lm0.states} differ "
                              f"from the design model's {lm.states}")
        char0, N_tf = loop_polynomials(lm0)
        P = sp.expand(char0 + sum(k * Nj for k, Nj in zip(K, N_tf, strict=True)))
    num, den = _closed_loop(st.loop, P, N_tf[iv], None if iq is None else N_tf[iq])
    order = len(den) - 1
    a = [defs.add(f"a{order - 1 - k}", c) for k, c in enumerate(den[1:])]
    b = [defs.add(f"b{len(num) - 1 - k}", c) for k, c in enumerate(num)]
    zdefs, Np_e, Dp_e = zoh_poles(b, a, T)
    defs.extend(zdefs)
    Np = [Np_e[0]] + [defs.add(f"Np_{k}", Np_e[k], force=True) for k in range(1, order + 1)]
    Dp = list(Dp_e)
    Nr_e, Dr_e = reference.internal_model(st.reference)
    Nr = [defs.add(f"Nr_{k}", c) for k, c in enumerate(Nr_e)]
    Dr = [Dr_e[0]] + [defs.add(f"Dr_{k}", c) for k, c in enumerate(Dr_e) if k > 0]
    quantities: dict[str, Any] = {
        "zeta": zeta_e, "wn": wn_spec, "K": K,
        "target": {"den": sp.Poly(target, s).all_coeffs()},
        "Tf": {"num": num, "den": den},
        "Np": Np, "Dp": Dp, "Nr": Nr, "Dr": Dr,
        "N1": None, "Q1": None, "N2": None, "Dc": None,
    }
    res = pdefs = None
    if st.controller == "deadbeat":
        polys, res, pdefs = _deadbeat(order, len(Dr) - 1, st, Dr)
        for key, poly in zip(("N1", "Q1", "N2", "Dc"), polys, strict=True):
            quantities[key] = poly
    n_ = lm.order
    # det of the controllability matrix from the placement's (placement_matrix): far cheaper.
    sign = -1 if (n_ * (n_ - 1) // 2) % 2 else 1
    ctrb = _rank(sp.Matrix.hstack(*[lm.A ** k * lm.B for k in range(n_)]),
                 sign * placement_matrix(char, N, target, n_)[0].det(method="berkowitz"))
    obsv = _rank(sp.Matrix.vstack(*[lm.C * lm.A ** k for k in range(n_)]))
    facts = {
        "A": lm.A, "B": lm.B, "C": lm.C, "D": lm.D,
        "controllability": {"matrix": ctrb.matrix, "determinant": ctrb.determinant,
                            "condition": ctrb.condition, "rank": sp.Integer(ctrb.rank)},
        "observability": {"matrix": obsv.matrix, "determinant": obsv.determinant,
                          "condition": obsv.condition, "rank": sp.Integer(obsv.rank)},
        "resultants": res,
    }
    names = set(defs.names()) | ({sym.name for sym, _ in pdefs.items} if pdefs is not None else set())
    clash = sorted(names & set(desc.extra_parameters))
    if clash:
        raise ConfigError(f"plant {desc.name!r}: the parameter name(s) {', '.join(clash)} are names of "
                          "the derivation's intermediates; rename them")
    extra = {"arguments": arguments(desc), "states": lm.states, "outer_definitions": pdefs}
    return defs, quantities, facts, extra
