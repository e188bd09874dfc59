"""How the C backend spells the law: names of constants and state, and its expressions.

Constants carry the controller's name as a prefix (``vel_N1_0``), so that two generated
controllers link into one firmware; state lives in a struct (``s->r1``); expressions are
printed with :func:`sympy.ccode` for C99.

Examples
--------
>>> p = Printer("vel")
>>> p.const("K_0"), p.state("w"), p.same_sign("s->v1", "v")
('vel_K_0', 's->w', '(s->v1 > 0.0 && v > 0.0) || (s->v1 < 0.0 && v < 0.0)')
"""

from __future__ import annotations

from symdesign.codegen.lazy import sympy as sp

__all__ = ["Printer"]


class Printer:
    """The C99 spelling of the controller ``name``'s law."""

    language = "c"

    def __init__(self, name: str):
        self.name = name

    def const(self, c: str) -> str:
        """A constant of the law, prefixed with the controller's name."""
        return f"{self.name}_{c}"

    def state(self, v: str) -> str:
        """A state variable: a member of the state struct ``s``."""
        return f"s->{v}"

    def code(self, expr) -> str:
        """A SymPy expression as C99."""
        return sp.ccode(expr, standard="c99")

    def sgn(self, x: str) -> str:
        """``sgn(x)`` as a double."""
        return f"(double)(({x} > 0.0) - ({x} < 0.0))"

    def tanh(self, arg: str) -> str:
        """``tanh(arg)`` from ``<math.h>``."""
        return f"tanh({arg})"

    def zero_inside(self, x: str, bound: str, value: str) -> str:
        """``0`` while ``-bound < x < bound``, else ``value``."""
        return f"({x} > -{bound} && {x} < {bound}) ? 0.0 : {value}"

    def same_sign(self, a: str, b: str) -> str:
        """Whether ``a`` and ``b`` are both positive or both negative."""
        return f"({a} > 0.0 && {b} > 0.0) || ({a} < 0.0 && {b} < 0.0)"
