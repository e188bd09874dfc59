"""The numeric twin of a described plant: its linearization at rest and its loop design.

A plant described as data (docs/plants.md) is designed symbolically from SymPy's
reading of its equations.  This module computes the same design the plain numeric way,
sharing nothing with the symbolic path but the configuration's checked text:

1. **The equations as numbers.**  Each side of each equation is compiled by
   :func:`symdesign.config.equation_text.compile_side` (the grammar's checked syntax
   tree turned into closures; no text is run as Python).  Kinematic equations
   ``diff(x, t) = y`` name the velocity states; every other equation is an equation of
   motion, a residual ``E(x, h, u) = lhs - rhs`` in the states ``x``, the highest
   derivatives ``h`` and the input ``u``.
2. **The Jacobian at rest by complex step.**  ``dE/dx_j = Im E(x + i eps e_j) / eps``
   with ``eps = 1e-20`` is exact to rounding for the analytic terms (``tanh``,
   ``exp``, ...; no difference of nearby values cancels).  The sign rule of the rigid
   axis: ``sign`` is evaluated on the real part (its Coulomb part is left out of the
   linear part at rest, derivative 0), and ``Abs`` at 0 is ``s0 x`` with ``s0 = -1`` and
   ``s0 = +1`` in turn; the two Jacobians must agree (otherwise the field has no
   linearization there).  The equations are linear in their highest derivatives, so
   ``M = dE/dh`` is the mass matrix and ``h = -M^-1 (E_x x + E_u u)``, solved with numpy.
3. **The loop's model** (docs/method.md, the conventions of a described plant): the
   output ``q`` (position loop) or ``v`` (velocity loop), and the states nothing depends
   on dropped, repeatedly.  What depends on what is read off the Jacobians at the given
   parameters and at a second, generic point, so a parameter that happens to be 0 does
   not drop a state the structure has.
4. **The design**: the target polynomial of the loop's order (ITAE, or the settling
   form with the repeated poles ``(s + rho wn)``), its 2 % settling time from
   :func:`control.step_response` polished with :func:`scipy.optimize.brentq` on a matrix
   exponential, :func:`control.acker` for ``K``, the closed loop augmented with the
   integrator ``w`` and converted with :func:`control.ss2tf`, and the ZOH and
   Diophantine steps of the rigid twin (:mod:`symdesign.twin.discrete`).
"""

from __future__ import annotations

import ast
import cmath
import math
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from typing import Any

import control
import numpy as np

from symdesign.config import Config
from symdesign.config.equation_text import SideValues, compile_side, split_equation
from symdesign.config.plant_description import PlantDescription
from symdesign.errors import ConfigError, ParameterError
from symdesign.twin.discrete import _floats, explicit_gains, outer_design

__all__ = ["LinearPlant", "LoopModel", "linearize_at_rest", "target_polynomial", "settling_time",
           "ITAE", "MAX_LOOP_ORDER", "described_design"]

#: The complex step: small enough that ``eps^2`` terms vanish below rounding.
_EPS = 1e-20
#: The 2 % settling band.
_BAND = 0.02
#: Samples per unit of normalized time on the grid that brackets the last band exit.
_GRID_PER_UNIT = 400
#: The highest order of the inner closed loop ``Tf`` (``n + 1``) the design takes.
MAX_LOOP_ORDER = 6

#: Optimum ITAE characteristic polynomials at ``wn = 1``, descending powers of ``s``
#: (Graham and Lathrop's table, orders 1 to 8).
ITAE: dict[int, tuple[float, ...]] = {
    1: (1.0, 1.0),
    2: (1.0, 1.4, 1.0),
    3: (1.0, 1.75, 2.15, 1.0),
    4: (1.0, 2.1, 3.4, 2.7, 1.0),
    5: (1.0, 2.8, 5.0, 5.5, 3.4, 1.0),
    6: (1.0, 3.25, 6.60, 8.60, 7.45, 3.95, 1.0),
    7: (1.0, 4.475, 10.42, 15.08, 15.54, 10.64, 4.58, 1.0),
    8: (1.0, 5.20, 12.80, 21.60, 25.75, 22.20, 13.30, 5.15, 1.0),
}


# --------------------------------------------------------------------------- functions
def _sign(x: Any) -> float:
    r = x.real
    return float((r > 0) - (r < 0))


def _complex_functions(s0: float) -> dict[str, Callable[[Any], Any]]:
    """The grammar's functions on complex numbers for the complex step, with the sign rule."""
    def absolute(x: Any) -> Any:
        r = x.real
        return x if r > 0 else -x if r < 0 else s0 * x

    return {"sin": cmath.sin, "cos": cmath.cos, "tan": cmath.tan, "sinh": cmath.sinh,
            "cosh": cmath.cosh, "tanh": cmath.tanh, "atan": cmath.atan, "exp": cmath.exp,
            "log": cmath.log, "sqrt": cmath.sqrt, "Abs": absolute, "sign": _sign}


# --------------------------------------------------------------------------- structure
def _is_first_diff(node: ast.AST) -> str | None:
    """The state ``x`` of a bare ``diff(x, t)`` (or ``diff(x, t, 1)``), else ``None``."""
    if (isinstance(node, ast.Call) and isinstance(node.func, ast.Name) and node.func.id == "diff"
            and isinstance(node.args[0], ast.Name)):
        if len(node.args) == 2 or (len(node.args) == 3 and getattr(node.args[2], "value", None) == 1):
            return node.args[0].id
    return None


def _derivatives(node: ast.AST) -> list[tuple[str, int]]:
    """Every ``diff(x, t, n)`` of a checked tree, as ``(x, n)``."""
    out = []
    for n in ast.walk(node):
        if isinstance(n, ast.Call) and isinstance(n.func, ast.Name) and n.func.id == "diff":
            out.append((n.args[0].id, n.args[2].value if len(n.args) == 3 else 1))  # type: ignore[attr-defined]
    return out


@dataclass(frozen=True)
class _Structure:
    """Which state is which derivative, and the equations of motion."""

    of: dict[str, tuple[str, int]]          # state -> (root, k): the state is diff(root, t, k)
    order: dict[str, int]                   # root -> highest derivative order
    roots: tuple[str, ...]
    motion: tuple[tuple[int, Callable, Callable], ...]   # (index, lhs, rhs) compiled

    @property
    def named(self) -> dict[tuple[str, int], str]:
        return {rk: st for st, rk in self.of.items()}


def _structure(desc: PlantDescription, where: str) -> _Structure:
    """The kinematics of ``desc``: the rule of docs/plants.md, read off the syntax trees."""
    of: dict[str, tuple[str, int]] = {st: (st, 0) for st in desc.states}
    motion, trees = [], []
    for i, text in enumerate(desc.equations):
        at = f"{where}.equations[{i}]"
        sides = split_equation(text, at)
        compiled = tuple(compile_side(side, at) for side in sides)    # checks the grammar
        lhs, rhs = (ast.parse(side, mode="eval").body for side in sides)
        pair = None
        for d, y in ((lhs, rhs), (rhs, lhs)):
            x = _is_first_diff(d)
            if x is not None and isinstance(y, ast.Name) and y.id in desc.states:
                pair = (x, y.id)
        if pair is not None:
            x, y = pair
            root, k = of[x]
            if of[y] == (y, 0) and root != y:
                of[y] = (root, k + 1)
                for st, (r, kk) in list(of.items()):
                    if r == y and st != y:
                        of[st] = (root, k + 1 + kk)
                continue
        motion.append((i, *compiled))
        trees.append((lhs, rhs))
    roots = tuple(st for st in desc.states if of[st] == (st, 0))
    order = dict.fromkeys(roots, 0)
    for r, k in of.values():
        order[r] = max(order[r], k + 1 if k else 0)
    for lhs, rhs in trees:
        for x, n in _derivatives(lhs) + _derivatives(rhs):
            r, k = of[x]
            order[r] = max(order[r], k + n)
    named = {rk: st for st, rk in of.items()}
    for r in roots:
        if order[r] == 0:
            raise ConfigError(f"{where}: the state {r!r} is never differentiated (an algebraic "
                              "variable, not a state); give it an equation with diff({r}, t)")
        for k in range(1, order[r]):
            if (r, k) not in named:
                raise ConfigError(f"{where}: the equations are of order {order[r]} in {r}, so its "
                                  f"derivative of order {k} is part of the state; name it in states")
    if len(motion) != len(roots):
        raise ConfigError(f"{where}: {len(motion)} equation(s) of motion for {len(roots)} highest "
                          f"derivative(s) ({', '.join(roots)}); the equations are not solvable for "
                          "the highest derivatives")
    return _Structure(of=of, order=order, roots=roots, motion=tuple(motion))


# --------------------------------------------------------------------------- linearization
@dataclass(frozen=True)
class LinearPlant:
    """``x' = A x + B u`` of a described plant at rest, every state and the input 0.

    ``states`` are the description's, then an internal friction state ``z_v`` per
    ``friction(v)`` site under ``lugre``; ``depends[i, j]`` says whether the rate of state
    ``i`` depends on state ``j`` for generic parameters; ``positions`` are the states whose
    derivative is itself a state (``q`` and ``q_l`` of ``two_mass``).
    """

    states: tuple[str, ...]
    A: np.ndarray
    B: np.ndarray
    depends: np.ndarray
    positions: tuple[str, ...]

    def loop(self, output: str) -> LoopModel:
        """The model of the loop measuring the state ``output``, without the states nothing
        depends on (repeatedly), as the symbolic ``.output(y).reduced()``.

        Raises
        ------
        ConfigError
            No state is named ``output``.
        """
        if output not in self.states:
            raise ConfigError(f"the loop's output is the state {output!r}, which this plant does not "
                              f"have (its states are {', '.join(self.states)}); name the driven body's "
                              "position q and velocity v")
        y = self.states.index(output)
        keep = list(range(len(self.states)))
        while True:
            drop = [j for j in keep if j != y and not any(self.depends[i, j] for i in keep)]
            if not drop:
                break
            keep = [j for j in keep if j not in drop]
        C = np.zeros((1, len(keep)))
        C[0, keep.index(y)] = 1.0
        return LoopModel(states=tuple(self.states[j] for j in keep), A=self.A[np.ix_(keep, keep)],
                         B=self.B[keep, :], C=C,
                         positions=tuple(self.states[j] for j in keep if self.states[j] in self.positions))


@dataclass(frozen=True)
class LoopModel:
    """The loop's linear model: its feedback ``states``, ``A``, ``B``, ``C`` (one output)."""

    states: tuple[str, ...]
    A: np.ndarray
    B: np.ndarray
    C: np.ndarray
    positions: tuple[str, ...]


def _jacobians(desc: PlantDescription, st: _Structure, values: Mapping[str, float], model: str,
               s0: float, where: str) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``(f0, A, B)``: the rate at rest and its Jacobians, by complex step."""
    fric_states = [v for v in desc.states if v in _friction_sites(desc)]
    internal = [f"z_{v}" for v in fric_states] if model == "lugre" else []
    for z in internal:
        if z in desc.states:
            raise ConfigError(f"{where}: friction with design model 'lugre' adds the state {z!r}, a "
                              "name the plant already uses; rename it")
    states = (*desc.states, *internal)
    nx, nr = len(states), len(st.roots)
    functions = _complex_functions(s0)
    named = st.named
    Fc, lam = values["Fc"], values.get("lam", 0.0)
    sigma0, sigma1 = values.get("sigma0", 0.0), values.get("sigma1", 0.0)

    def bristle(x: Mapping[str, Any], v: str) -> Any:
        return x[v] - sigma0 * functions["Abs"](x[v]) * x[f"z_{v}"] / Fc

    def evaluate(x: Mapping[str, Any], h: Mapping[str, Any], u: Any) -> tuple[list, list]:
        """Residuals of the equations of motion, and the internal states' rates."""
        def diff(name: str, n: int) -> Any:
            r, k = st.of[name]
            return h[r] if k + n == st.order[r] else x[named[(r, k + n)]]

        def friction(v: str) -> Any:
            if model == "tanh":
                return Fc * cmath.tanh(lam * x[v])
            if model == "lugre":
                return sigma0 * x[f"z_{v}"] + sigma1 * bristle(x, v)
            return 0.0

        env = SideValues({**values, **x, desc.input: u}, diff=diff, friction=friction,
                         functions=functions)
        res = [lhs(env) - rhs(env) for _, lhs, rhs in st.motion]
        return res, [bristle(x, v) for v in fric_states] if internal else []

    zero_x = dict.fromkeys(states, 0.0)
    zero_h = dict.fromkeys(st.roots, 0.0)
    try:
        E0, Z0 = evaluate(zero_x, zero_h, 0.0)
        M = np.zeros((nr, nr))
        for c, r in enumerate(st.roots):
            M[:, c] = [e.imag / _EPS for e in evaluate(zero_x, {**zero_h, r: 1j * _EPS}, 0.0)[0]]
        Ex, Zx = np.zeros((nr, nx)), np.zeros((len(internal), nx))
        for j, name in enumerate(states):
            e, z = evaluate({**zero_x, name: 1j * _EPS}, zero_h, 0.0)
            Ex[:, j] = [v.imag / _EPS for v in e]
            Zx[:, j] = [v.imag / _EPS for v in z]
        e, z = evaluate(zero_x, zero_h, 1j * _EPS)
        Eu = np.array([v.imag / _EPS for v in e])
        Zu = np.array([v.imag / _EPS for v in z])
    except (ValueError, ZeroDivisionError, OverflowError) as exc:
        raise ConfigError(f"{where}: the equations cannot be evaluated at rest (every state and the "
                          f"input 0): {exc}; write them about a point where they are defined") from None
    if not (np.all(np.isfinite(M)) and np.all(np.isfinite(Ex)) and np.all(np.isfinite(Eu))):
        raise ConfigError(f"{where}: the equations are not differentiable at rest (a derivative is "
                          "not finite there)")
    if abs(np.linalg.det(M)) <= 1e-300 or np.linalg.cond(M) > 1e13:
        raise ConfigError(f"{where}: the equations are not solvable for the highest derivatives "
                          f"({', '.join(st.roots)}): their coefficient matrix is singular at rest")
    Minv = np.linalg.inv(M)
    high_A, high_B = -Minv @ Ex, -Minv @ Eu
    high_0 = -Minv @ np.array([complex(e).real for e in E0])
    A, B = np.zeros((nx, nx)), np.zeros(nx)
    f0 = np.zeros(nx)
    for i, name in enumerate(desc.states):
        r, k = st.of[name]
        if k + 1 == st.order[r]:
            row = st.roots.index(r)
            A[i], B[i], f0[i] = high_A[row], high_B[row], high_0[row]
        else:
            A[i, states.index(named[(r, k + 1)])] = 1.0
    for m in range(len(internal)):
        i = len(desc.states) + m
        A[i], B[i], f0[i] = Zx[m], Zu[m], complex(Z0[m]).real
    return f0, A, B.reshape(nx, 1)


def _friction_sites(desc: PlantDescription) -> set[str]:
    sites: set[str] = set()
    for text in desc.equations:
        for side in split_equation(text, desc.name):
            for n in ast.walk(ast.parse(side, mode="eval").body):
                if isinstance(n, ast.Call) and isinstance(n.func, ast.Name) and n.func.id == "friction":
                    sites.add(n.args[0].id)                                # type: ignore[attr-defined]
    return sites


def _generic(values: Mapping[str, float]) -> dict[str, float]:
    """A second parameter point, same signs, no value 0: where a structural zero stays 0."""
    return {name: (abs(v) * 1.37 + 0.61 * (i + 1) / (len(values) + 1))
            for i, (name, v) in enumerate(values.items())}


def linearize_at_rest(desc: PlantDescription, values: Mapping[str, float], model: str = "tanh",
                      *, where: str = "plant") -> LinearPlant:
    """The linearization at rest of ``desc`` at the parameter ``values``, numerically.

    Parameters
    ----------
    desc : PlantDescription
        The checked description (``cfg.plant.description``).
    values : mapping of str to float
        Every parameter by name (``cfg.plant.parameters``), and the friction model's
        ``lam`` (``tanh``), ``sigma0``, ``sigma1`` (``lugre``).
    model : {"omit", "tanh", "lugre"}
        The design friction model ``friction(v)`` takes: 0, ``Fc tanh(lam v)``, or
        ``sigma0 z_v + sigma1 z_v'`` with the internal state ``z_v``.

    Returns
    -------
    LinearPlant

    Raises
    ------
    ConfigError
        The rest point is not an equilibrium, the field is not differentiable there, or
        the equations are not solvable for their highest derivatives.

    Examples
    --------
    >>> from symdesign.config.plant_description import builtin
    >>> lp = linearize_at_rest(builtin("rigid_current"),
    ...                        {"J": 2.0, "Fc": 0.0, "Fv": 0.5, "L": 0.1, "R": 1.0, "Kt": 0.4, "Ke": 0.3},
    ...                        "omit")
    >>> lp.states, lp.A.round(6).tolist(), lp.B.ravel().tolist()
    (('q', 'v', 'i'), [[0.0, 1.0, 0.0], [0.0, -0.25, 0.2], [0.0, -3.0, -10.0]], [0.0, 0.0, 10.0])
    >>> lp.loop("v").states
    ('v', 'i')
    """
    if model not in ("omit", "tanh", "lugre"):
        raise ConfigError(f"friction model {model!r} is not a design model of the numeric twin; "
                          "choose 'omit', 'tanh' or 'lugre'")
    st = _structure(desc, where)
    f0, A, B = _jacobians(desc, st, values, model, 1.0, where)
    _, A2, B2 = _jacobians(desc, st, values, model, -1.0, where)
    if not (np.array_equal(A, A2) and np.array_equal(B, B2)):
        raise ConfigError(f"plant {desc.name!r}: the Jacobian at rest depends on the value of d|v|/dv "
                          "at 0, so the vector field is not differentiable there and has no "
                          "linearization")
    scale = max(1.0, float(np.max(np.abs(A))), float(np.max(np.abs(B))))
    if np.any(np.abs(f0) > 1e-12 * scale):
        bad = int(np.flatnonzero(np.abs(f0) > 1e-12 * scale)[0])
        states = (*desc.states, *(f"z_{v}" for v in desc.states
                                  if model == "lugre" and v in _friction_sites(desc)))
        raise ConfigError(f"plant {desc.name!r}: the rest point (every state 0, input 0) is not an "
                          f"equilibrium: the rate of {states[bad]} there is {f0[bad]:.6g}; write the "
                          "equations about an equilibrium")
    depends = A != 0
    try:
        _, Ag, _ = _jacobians(desc, st, _generic(values), model, 1.0, where)
        depends = depends | (Ag != 0)
    except ConfigError:                         # the generic point is outside the equations' domain
        pass
    n = A.shape[0]
    states = tuple(desc.states) + tuple(f"z_{v}" for v in desc.states
                                        if model == "lugre" and v in _friction_sites(desc))
    positions = tuple(s for s in desc.states if st.of[s][1] + 1 < st.order[st.of[s][0]])
    assert len(states) == n
    return LinearPlant(states=states, A=A, B=B, depends=depends, positions=positions)


# --------------------------------------------------------------------------- specs
def target_polynomial(loop: str, method: str, n: int, wn: float, zeta: float | None,
                      rho: float) -> np.ndarray:
    """The placed characteristic polynomial of order ``n``, descending powers of ``s``.

    ``method = "itae"``: the ITAE polynomial of order ``n`` at ``wn``.  ``"settling"``:
    velocity ``(s + wn) (s + rho wn)^(n-1)``, position
    ``(s^2 + 2 zeta wn s + wn^2) (s + rho wn)^(n-2)``.

    Examples
    --------
    >>> target_polynomial("position", "settling", 3, 2.0, 0.5, 5.0).tolist()
    [1.0, 12.0, 24.0, 40.0]
    >>> target_polynomial("velocity", "itae", 2, 10.0, None, 5.0).tolist()
    [1.0, 14.0, 100.0]
    """
    if method == "itae":
        if n not in ITAE:
            raise ConfigError(f"the loop has {n} feedback states; the ITAE table has orders 1 to 8")
        return np.array([c * wn ** k for k, c in enumerate(ITAE[n])])
    if loop == "velocity":
        head, rest = np.array([1.0, wn]), n - 1
    else:
        if n < 2:
            raise ConfigError("a position loop needs the position and the velocity among its states")
        assert zeta is not None
        head, rest = np.array([1.0, 2.0 * zeta * wn, wn * wn]), n - 2
    out = head
    for _ in range(rest):
        out = np.convolve(out, [1.0, rho * wn])
    return out


def _step_error(A: np.ndarray, B: np.ndarray, C: np.ndarray, t: float) -> float:
    """``y(t) - 1`` of the unit-DC system ``(A, B, C)``: ``y = C A^-1 (e^{At} - I) B``."""
    from scipy.linalg import expm
    n = A.shape[0]
    return float((C @ np.linalg.solve(A, (expm(A * t) - np.eye(n)) @ B))[0, 0]) - 1.0


def settling_time(poly: np.ndarray) -> float:
    """The 2 % settling time of ``P(0) / P(s)``, ``P`` given in descending powers of ``s``.

    The last sample outside the band on a grid of :func:`control.step_response`, then
    :func:`scipy.optimize.brentq` on the matrix-exponential step response between it and
    the next sample.

    Examples
    --------
    >>> round(settling_time(np.array([1.0, 1.0])), 9) == round(float(np.log(50.0)), 9)
    True
    """
    from scipy.optimize import brentq
    poly = np.asarray(poly, dtype=float)
    sys = control.tf2ss(control.tf([poly[-1]], poly))
    A, B, C = (np.asarray(M, dtype=float) for M in (sys.A, sys.B, sys.C))
    sigma = float(np.min(-np.real(np.roots(poly))))
    if sigma <= 0:
        raise ConfigError("the placed polynomial is not stable, so it has no settling time")
    horizon = (math.log(1.0 / _BAND) + 2.0 + 2.0 * len(poly)) / sigma
    while True:
        t = np.linspace(0.0, horizon, int(horizon * _GRID_PER_UNIT) + 1)
        _, y = control.step_response(sys, T=t)
        outside = np.flatnonzero(np.abs(np.asarray(y).ravel() - 1.0) > _BAND)
        if outside.size and outside[-1] < len(t) - 1 - _GRID_PER_UNIT:
            break
        horizon *= 2.0                                        # pragma: no cover (slow tails)
    i = int(outside[-1])
    lo, hi = float(t[i]), float(t[i + 1])
    sign = 1.0 if _step_error(A, B, C, lo) > 0 else -1.0
    return float(brentq(lambda x: sign * _step_error(A, B, C, x) - _BAND, lo, hi,
                        xtol=1e-14, rtol=4 * np.finfo(float).eps))


# --------------------------------------------------------------------------- design
def _values(cfg: Config) -> dict[str, float]:
    p, d = cfg.plant, cfg.design
    out = dict(p.parameters)
    out["lam"] = float(d.lam)
    if d.friction == "lugre":
        out["sigma0"], out["sigma1"] = float(p.sigma0), float(p.sigma1)       # type: ignore[arg-type]
    return out


def described_design(cfg: Config) -> dict:
    """The numeric twin's design of a described plant (``not cfg.plant.is_rigid``).

    The keys of :func:`symdesign.twin.design.numeric_design`, with ``K`` over the
    feedback ``states`` (one more key, in ``K``'s order).

    Raises
    ------
    ConfigError
        The plant has no state ``q`` (position loop) or ``v`` (velocity loop), or does not
        name it among its outputs; a velocity
        loop keeps a position state; ``settling_rule = "thesis"``; the closed loop's order
        ``n + 1`` exceeds :data:`MAX_LOOP_ORDER`.
    ParameterError
        The loop's model is not controllable at the parameter values (``two_mass`` with
        ``k = 0``).

    Examples
    --------
    >>> from symdesign.config import config_from_dict
    >>> cfg = config_from_dict({"plant": {"J": 0.0023, "Fc": 0.28, "Fv": 0.0176,
    ...     "structure": "rigid_current", "L": 0.001, "R": 1.0, "Kt": 0.5, "Ke": 0.5},
    ...     "design": {"loop": "velocity", "Pv": 50.0}})
    >>> out = described_design(cfg)
    >>> out["states"], len(out["K"]), len(out["Tf"]["den"]), len(out["Np"])
    (('v', 'i'), 2, 4, 4)
    """
    d, p = cfg.design, cfg.plant
    if d.settling_rule != "exact":
        raise ConfigError(f"design.settling_rule = {d.settling_rule!r}: a described plant "
                          f"(plant.structure = {p.structure!r}) supports settling_rule = 'exact' only "
                          "(the thesis formulas are for the rigid axis's loops)")
    Pv, Pp = explicit_gains(cfg)
    T = float(d.sample_time)
    desc = p.description
    values = _values(cfg)
    y = "q" if d.loop == "position" else "v"
    if y not in desc.outputs:
        raise ConfigError(f"design.loop = {d.loop!r} controls the output {y!r}, which is not one of "
                          f"plant.outputs ({', '.join(desc.outputs)}); measure the state {y} (add it "
                          "to outputs)")
    plant = linearize_at_rest(desc, values, d.friction)
    model = plant.loop(y)
    if d.loop == "velocity" and model.positions:
        raise ConfigError(
            f"design.loop = 'velocity' on plant.structure = {p.structure!r}: its velocity loop keeps the "
            f"position state(s) {', '.join(model.positions)} (through the equations), and a stable loop "
            "with position feedback drives v to 0, so it cannot hold a velocity; use design.loop = "
            "'position', or a custom description written in the deflection d = q - q_l")
    if "v" not in model.states:
        raise ConfigError(f"plant.structure = {p.structure!r}: the {d.loop} loop's model has the states "
                          f"{', '.join(model.states)}, without the velocity v its integral loop closes "
                          "on; name the driven body's velocity v")
    n = len(model.states)
    if n + 1 > MAX_LOOP_ORDER:
        raise ConfigError(f"the inner closed loop of plant.structure = {p.structure!r} has order {n + 1} "
                          f"({n} feedback states and the integrator); the ZOH is derived up to order "
                          f"{MAX_LOOP_ORDER}")
    zeta: float | None = None
    if d.loop == "position":
        if d.method == "itae":
            zeta = 0.7
        else:
            lp2 = math.log(d.overshoot / 100.0) ** 2
            zeta = math.sqrt(lp2 / (lp2 + math.pi ** 2))
    rho = float(d.rho)
    tau = settling_time(target_polynomial(d.loop, d.method, n, 1.0, zeta, rho))
    wn = tau / float(d.settling_time)
    target = target_polynomial(d.loop, d.method, n, wn, zeta, rho)
    rank = int(np.linalg.matrix_rank(control.ctrb(model.A, model.B)))
    if rank < n:
        raise ParameterError(
            f"the {d.loop} loop's model of plant.structure = {p.structure!r} (states "
            f"{', '.join(model.states)}) is not controllable at these parameter values (rank {rank} of "
            f"{n}), so no K places its poles; 'symdesign derive CONFIG' shows the conditions")
    controllable = True
    K = np.asarray(control.acker(model.A, model.B, np.roots(target)), dtype=float).ravel()
    observable = bool(np.linalg.matrix_rank(control.obsv(model.A, model.C)) == n)

    if d.deadbeat_model == "design":
        A_loop, B_loop = model.A, model.B
    else:
        viscous = linearize_at_rest(desc, values, "omit").loop(y)
        if viscous.states != model.states:
            raise ConfigError(f"design.deadbeat_model = 'viscous' with design.friction = {d.friction!r}: "
                              f"the viscous model's states ({', '.join(viscous.states)}) are not the design "
                              f"model's ({', '.join(model.states)}); use deadbeat_model = 'design'")
        A_loop, B_loop = viscous.A, viscous.B
    cl = _augmented(model, A_loop, B_loop, K, Pv, Pp)
    return {
        "zeta": zeta,
        "wn": float(wn),
        "K": _floats(K),
        "Pv": Pv,
        "Pp": Pp,
        "target": {"den": _floats(target)},
        **outer_design(cl, cfg),
        "controllable": controllable,
        "observable": observable,
        "T": T,
        "states": model.states,
    }


def _augmented(model: LoopModel, A: np.ndarray, B: np.ndarray, K: np.ndarray, Pv: float,
               Pp: float | None) -> control.StateSpace:
    """The inner closed loop ``u = w - K x``, ``w' = Pv (rv - v)`` (and ``rv = Pp (rp - q)``),
    from its command to its output, states ``(x, w)``."""
    n = len(model.states)
    cv = np.zeros((1, n))
    cv[0, model.states.index("v")] = 1.0
    Acl = np.zeros((n + 1, n + 1))
    Acl[:n, :n] = A - B @ K.reshape(1, n)
    Acl[:n, n:] = B
    Bcl = np.zeros((n + 1, 1))
    Ccl = np.zeros((1, n + 1))
    if Pp is None:
        Acl[n, :n] = -Pv * cv
        Bcl[n, 0] = Pv
        Ccl[0, :n] = cv
    else:
        cq = np.zeros((1, n))
        cq[0, model.states.index("q")] = 1.0
        Acl[n, :n] = -Pv * cv - Pv * Pp * cq
        Bcl[n, 0] = Pv * Pp
        Ccl[0, :n] = cq
    return control.ss(Acl, Bcl, Ccl, np.zeros((1, 1)))
