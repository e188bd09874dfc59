"""The LuGre friction model in SymPy: equations of motion, linearization at rest, loops.

State ``x = (q, v, z)`` (position, velocity, mean bristle deflection), input ``u``::

    q' = v
    z' = v - sigma0 |v| z / g(v),            g(v) = Fc + (Fs - Fc) exp(-(v/vs)^2)
    v' = (u - sigma0 z - sigma1 z' - Fv v) / J

**Linearization at rest** (``v = 0``, ``z = 0``, ``u = 0``).  ``|v|`` has no derivative
at ``v = 0``, but the only term holding it, ``h = sigma0 |v| z / g(v)``, is bounded by
``(sigma0 / min g) |v| |z| <= C (v^2 + z^2) / 2`` (``g >= min(Fc, Fs) > 0``): it is
of second order at the rest point, so the LuGre vector field *is* differentiable
there and ``h`` contributes nothing to the Jacobian.  :func:`linearize_lugre`
verifies this symbolically: it differentiates with ``sign(v)`` replaced by an
arbitrary ``s0`` in ``[-1, 1]`` and checks that the result does not depend on it.
(At a loaded rest state ``z != 0`` the kink is first order and no linearization
exists; the presliding linearization is at the unloaded bristles.)  The result is the
presliding dynamics, a mass on a spring-damper::

    A = [[0, 1, 0], [0, -(Fv + sigma1)/J, -sigma0/J], [0, 1, 0]],   B = [0, 1/J, 0]^T

``Fc``, ``Fs`` and ``vs`` drop out (they act at second order only).

**Controllability.**  ``q' = z' = v`` to first order, so ``q - z`` (the sliding
displacement) is a constant of the linearization: ``(q, v, z)`` has controllability
rank 2 for every plant.  The minimal realization is ``(z, v)`` — with the output
``q = z`` (position measured from where the bristles were unloaded) or ``v`` — and is
controllable for every plant, observable from ``q`` always and from ``v`` iff
``sigma0 != 0``.

**The velocity loop.**  ``u = w - K1 v - K2 z``, ``w' = Pv (rv - v)``: the plant
``V/U = s / (J s^2 + (Fv + sigma1) s + sigma0)`` has a zero at ``s = 0`` (a constant
force only deflects the bristles), which the integrator cancels: the closed loop's
characteristic polynomial has the factor ``s`` for *every* gain
(:func:`velocity_loop_polynomial`), so that structure cannot be placed; the design model
``[design] friction = "lugre"`` therefore takes the position loop only
(:func:`symdesign.symbolic.statespace.linearize`, ``z = q``).

Examples
--------
>>> lm = linearize_lugre("position")
>>> lm.states, lm.A
(('q', 'v', 'z'), Matrix([
[0,                1,         0],
[0, (-Fv - sigma1)/J, -sigma0/J],
[0,                1,         0]]))
>>> lugre_controllability("position", minimal=False).rank
2
>>> lugre_controllability("position").condition, lugre_observability("velocity").condition
(True, True)
>>> velocity_loop_polynomial().subs(s, 0)        # a pole at 0 whatever K1, K2, Pv
0
"""

from __future__ import annotations

from dataclasses import dataclass

import sympy as sp

from symdesign.symbolic.plants.friction import bristle_rate, friction_force, stribeck_curve
from symdesign.symbolic.statespace import LinearModel, Rank, presliding_jacobian
from symdesign.symbolic.symbols import Fc, Fs, Fv, J, s, sigma0, sigma1, vs

__all__ = ["Fs", "vs", "sigma0", "sigma1", "LUGRE_SYMBOLS", "stribeck_curve", "LuGreDynamics",
           "lugre_dynamics", "linearize_lugre", "lugre_controllability", "lugre_observability",
           "velocity_loop_polynomial"]

#: name -> symbol of the LuGre plant's parameters.
LUGRE_SYMBOLS: dict[str, sp.Symbol] = {"J": J, "Fc": Fc, "Fv": Fv, "Fs": Fs, "vs": vs,
                                       "sigma0": sigma0, "sigma1": sigma1}
_q, _v, _z, _u = sp.symbols("q v z u", real=True)


@dataclass(frozen=True)
class LuGreDynamics:
    """``x' = f(x, u)`` of the LuGre plant, ``x = (q, v, z)``, with its friction force."""

    x: sp.Matrix
    u: sp.Symbol
    f: sp.Matrix
    friction: sp.Expr

    def jacobian(self) -> tuple[sp.Matrix, sp.Matrix]:
        """``(df/dx, df/du)`` anywhere off the kink ``v = 0`` (``d|v|/dv = sign(v)``)."""
        return self.f.jacobian(self.x), self.f.jacobian(sp.Matrix([self.u]))


def lugre_dynamics() -> LuGreDynamics:
    """The LuGre plant's equations of motion in ``(q, v, z)``."""
    zdot = bristle_rate(_v, _z)
    friction = friction_force("lugre", _v, _z)
    f = sp.Matrix([_v, (_u - friction) / J, zdot])
    return LuGreDynamics(x=sp.Matrix([_q, _v, _z]), u=_u, f=f, friction=friction)


def linearize_lugre(output: str = "position") -> LinearModel:
    """Jacobian linearization at rest (``v = z = u = 0``) in ``(q, v, z)``.

    ``output`` is ``"position"`` (``y = q``) or ``"velocity"`` (``y = v``).  The
    non-differentiable ``|v|`` is differentiated as ``s0 v`` with a free ``s0`` in
    ``[-1, 1]`` (any element of the subdifferential); the Jacobian at rest must not
    depend on ``s0``, which is checked (see the module docstring for why it does not).
    """
    # The same derivation as the design model "lugre" (symdesign.symbolic.statespace).
    return presliding_jacobian(output)


def _output_row(output: str, states: tuple[str, ...]) -> sp.Matrix:
    name = {"position": "q", "velocity": "v"}.get(output)
    if name is None:
        raise ValueError(f"output {output!r} is not 'position' or 'velocity'")
    if name not in states:                              # minimal form: q = z
        name = "z"
    return sp.Matrix([[1 if st == name else 0 for st in states]])


def _minimal(output: str) -> LinearModel:
    """The minimal realization in ``(z, v)``: ``q - z`` is constant to first order."""
    full = linearize_lugre(output)
    idx = [2, 1]                                       # z, v
    A = full.A.extract(idx, idx)
    B = full.B.extract(idx, [0])
    return LinearModel(loop=output, states=("z", "v"), A=A, B=B,
                       C=_output_row(output, ("z", "v")), D=sp.zeros(1, 1))


def _rank(matrix: sp.Matrix) -> Rank:
    n = matrix.shape[0]
    det = sp.simplify(matrix.det()) if matrix.shape == (n, n) else sp.S.Zero
    return Rank(matrix=matrix, determinant=det, condition=sp.simplify(sp.Ne(det, 0)),
                rank=matrix.rank())


def lugre_controllability(output: str = "position", *, minimal: bool = True) -> Rank:
    """``[B, AB, ...]`` of the minimal ``(z, v)`` realization, or of ``(q, v, z)``."""
    lm = _minimal(output) if minimal else linearize_lugre(output)
    cols = [lm.B]
    for _ in range(lm.order - 1):
        cols.append(lm.A * cols[-1])
    return _rank(sp.Matrix.hstack(*cols))


def lugre_observability(output: str = "position", *, minimal: bool = True) -> Rank:
    """``[C; CA; ...]`` of the minimal ``(z, v)`` realization, or of ``(q, v, z)``."""
    lm = _minimal(output) if minimal else linearize_lugre(output)
    rows = [lm.C]
    for _ in range(lm.order - 1):
        rows.append(rows[-1] * lm.A)
    return _rank(sp.Matrix.vstack(*rows))


def velocity_loop_polynomial() -> sp.Expr:
    """Characteristic polynomial of ``u = w - K1 v - K2 z``, ``w' = Pv (rv - v)`` on the
    linearization, state ``(v, z, w)``: it has the factor ``s`` for every gain."""
    K1, K2, Pv = sp.symbols("K1 K2 Pv")
    lm = _minimal("velocity")                          # (z, v)
    A = sp.zeros(3, 3)
    A[:2, :2] = lm.A
    # u = w - K1 v - K2 z enters v' through B; w' = -Pv v (+ Pv rv).
    A[:2, :2] -= lm.B * sp.Matrix([[K2, K1]])
    A[:2, 2] = lm.B
    A[2, 1] = -Pv
    return sp.expand((s * sp.eye(3) - A).det())

