"""Linearization at rest, state space, controllability and observability.

The velocity loop has the state ``x = (v)``, the position loop ``x = (q, v)``; both
take the force ``u`` in.  ``A`` and ``B`` are Jacobians of the equation of motion at
the equilibrium ``v = 0``, ``u = 0``.

**LuGre** (design model ``"lugre"``) has the extra state ``z``, the bristle deflection.
:func:`presliding_jacobian` linearizes ``(q, v, z)`` at rest (``v = z = u = 0``):
``|v|`` has no derivative at 0, so it is differentiated with ``d|v|/dv`` replaced by a
free ``s0`` and the result is required not to depend on it (``|v| z`` is of second
order there).  To first order ``q' = z' = v``, so ``q - z`` is a constant of the
motion and ``(q, v, z)`` is not controllable.  The design model is its restriction to
the invariant subspace ``z = q`` — position measured from where the bristles were
unloaded, the presliding regime — which is the minimal realization, written in
``(q, v)``: a mass on the spring ``sigma0`` with damping ``Fv + sigma1``.  The velocity
loop cannot be placed on it (:class:`~symdesign.errors.UnplaceableLoopError`).

Examples
--------
>>> lm = linearize("position", "tanh")
>>> lm.A
Matrix([
[0,                1],
[0, (-Fc*lam - Fv)/J]])
>>> controllability("position", "tanh").condition
True
>>> linearize("position", "lugre").A
Matrix([
[        0,                1],
[-sigma0/J, (-Fv - sigma1)/J]])
>>> presliding_jacobian().A.rank()
2
"""

from __future__ import annotations

from dataclasses import dataclass

import sympy as sp

from symdesign.config import LUGRE_VELOCITY_LOOP
from symdesign.errors import UnplaceableLoopError
from symdesign.symbolic.plants.friction import bristle_rate, equation_of_motion

__all__ = ["LinearModel", "Rank", "linearize", "controllability", "observability",
           "jacobian_at_rest", "presliding_jacobian"]


@dataclass(frozen=True)
class LinearModel:
    """``x' = A x + B u``, ``y = C x + D u`` of one loop."""

    loop: str
    states: tuple[str, ...]
    A: sp.Matrix
    B: sp.Matrix
    C: sp.Matrix
    D: sp.Matrix

    @property
    def order(self) -> int:
        return self.A.shape[0]


@dataclass(frozen=True)
class Rank:
    """A controllability or observability matrix with its determinant and condition.

    ``condition`` is the symbolic condition for full rank (``det != 0``), simplified
    under the symbols' assumptions: ``True`` means it holds for every admissible plant.
    """

    matrix: sp.Matrix
    determinant: sp.Expr
    condition: sp.Basic
    rank: int


def jacobian_at_rest(f: sp.Matrix, x: sp.Matrix, u: sp.Symbol,
                     at_rest: dict[sp.Symbol, sp.Expr]) -> tuple[sp.Matrix, sp.Matrix]:
    """``(df/dx, df/du)`` at ``at_rest``, assuming no value of ``d|v|/dv`` at a kink.

    SymPy differentiates ``|v|`` to ``sign(v)``; every ``sign`` is replaced by a free
    ``s0`` (any element of the subdifferential ``[-1, 1]``) before substituting the rest
    point, and the Jacobian must not depend on ``s0``: if it did, the vector field would
    not be differentiable there and no linearization would exist.
    """
    s0 = sp.Symbol("s0", real=True)
    A = sp.simplify(f.jacobian(x).replace(sp.sign, lambda arg: s0).subs(at_rest))
    B = sp.simplify(f.jacobian(sp.Matrix([u])).replace(sp.sign, lambda arg: s0).subs(at_rest))
    if A.has(s0) or B.has(s0):
        raise ArithmeticError("the Jacobian at rest depends on the value of d|v|/dv at 0: "
                              "the vector field is not differentiable there")
    return A, B


def presliding_jacobian(output: str = "position") -> LinearModel:
    """LuGre's linearization at rest in ``(q, v, z)``, output ``q`` or ``v``.

    ``A = [[0, 1, 0], [0, -(Fv + sigma1)/J, -sigma0/J], [0, 1, 0]]``,
    ``B = [0, 1/J, 0]``; ``Fc``, ``Fs``, ``vs`` act at second order only.
    """
    q, v, z, u = sp.symbols("q v z u", real=True)
    f = sp.Matrix([v, equation_of_motion("lugre", v, u, z=z), bristle_rate(v, z)])
    x = sp.Matrix([q, v, z])
    A, B = jacobian_at_rest(f, x, u, {q: 0, v: 0, z: 0, u: 0})
    name = {"position": 0, "velocity": 1}.get(output)
    if name is None:
        raise ValueError(f"output {output!r} is not 'position' or 'velocity'")
    C = sp.Matrix([[1 if i == name else 0 for i in range(3)]])
    return LinearModel(loop=output, states=("q", "v", "z"), A=A, B=B, C=C, D=sp.zeros(1, 1))


def _presliding(loop: str) -> LinearModel:
    """The LuGre design model: :func:`presliding_jacobian` restricted to ``z = q``."""
    if loop == "velocity":
        raise UnplaceableLoopError(LUGRE_VELOCITY_LOOP)
    full = presliding_jacobian(loop)
    iq, iv, iz = 0, 1, 2
    # q' and z' have the same linear part: q - z is constant, and z = q is invariant.
    if full.A.row(iq) != full.A.row(iz) or full.B[iq] != full.B[iz]:   # pragma: no cover
        raise ArithmeticError("q - z is not a constant of the LuGre linearization")
    A = sp.Matrix(full.A.extract([iq, iv], [iq, iv]))
    A[:, 0] += full.A.extract([iq, iv], [iz])          # z = q: the z column acts on q
    B = sp.Matrix(full.B.extract([iq, iv], [0]))
    return LinearModel(loop=loop, states=("q", "v"), A=sp.simplify(A), B=B,
                       C=sp.Matrix([[1, 0]]), D=sp.zeros(1, 1))


def linearize(loop: str, model: str) -> LinearModel:
    """Jacobian linearization of the equation of motion at rest, for ``loop``.

    Raises
    ------
    UnplaceableLoopError
        ``model = "lugre"`` with the velocity loop (see the module docstring).
    """
    if model == "lugre":
        return _presliding(loop)
    q, v, u = sp.symbols("q v u", real=True)
    acc = equation_of_motion(model, v, u)
    if loop == "velocity":
        f = sp.Matrix([acc])
        x = sp.Matrix([v])
        C = sp.Matrix([[1]])
        states: tuple[str, ...] = ("v",)
    elif loop == "position":
        f = sp.Matrix([v, acc])
        x = sp.Matrix([q, v])
        C = sp.Matrix([[1, 0]])
        states = ("q", "v")
    else:
        raise ValueError(f"loop {loop!r} is not 'velocity' or 'position'")
    at_rest = {q: 0, v: 0, u: 0}
    A = sp.simplify(f.jacobian(x).subs(at_rest))
    B = sp.simplify(f.jacobian(sp.Matrix([u])).subs(at_rest))
    return LinearModel(loop=loop, states=states, A=A, B=B, C=C, D=sp.zeros(1, 1))


def _rank(matrix: sp.Matrix) -> Rank:
    det = sp.simplify(matrix.det())
    condition = sp.simplify(sp.Ne(det, 0))
    return Rank(matrix=matrix, determinant=det, condition=condition, rank=matrix.rank())


def controllability(loop: str, model: str) -> Rank:
    """``[B, AB, ..., A^{n-1} B]`` with its full-rank condition."""
    lm = linearize(loop, model)
    cols = [lm.B]
    for _ in range(lm.order - 1):
        cols.append(lm.A * cols[-1])
    return _rank(sp.Matrix.hstack(*cols))


def observability(loop: str, model: str) -> Rank:
    """``[C; CA; ...; C A^{n-1}]`` with its full-rank condition."""
    lm = linearize(loop, model)
    rows = [lm.C]
    for _ in range(lm.order - 1):
        rows.append(rows[-1] * lm.A)
    return _rank(sp.Matrix.vstack(*rows))
