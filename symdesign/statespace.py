"""Linearization at rest, state space, controllability and observability.

The velocity loop has the state ``x = (v)``, the position loop ``x = (q, v)``; both
take the force ``u`` in.  ``A`` and ``B`` are Jacobians of the equation of motion at
the equilibrium ``v = 0``, ``u = 0``.

Examples
--------
>>> lm = linearize("position", "tanh")
>>> lm.A
Matrix([
[0,                1],
[0, (-Fc*lam - Fv)/J]])
>>> controllability("position", "tanh").condition
True
"""

from __future__ import annotations

from dataclasses import dataclass

import sympy as sp

from .friction import equation_of_motion

__all__ = ["LinearModel", "Rank", "linearize", "controllability", "observability"]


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


def linearize(loop: str, model: str) -> LinearModel:
    """Jacobian linearization of the equation of motion at rest, for ``loop``."""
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
