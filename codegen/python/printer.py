"""How the Python backend spells the law: names of constants and state, and its expressions.

Constants are class attributes (``self.N1_0``), state is private (``self._r1``), and
expressions are printed with :func:`sympy.pycode`.

Examples
--------
>>> p = Printer("vel")
>>> p.const("K_0"), p.state("w"), p.sgn("v")
('self.K_0', 'self._w', '((v > 0.0) - (v < 0.0))')
"""

from __future__ import annotations

from symdesign.codegen.lazy import sympy as sp

__all__ = ["Printer"]


class Printer:
    """The Python spelling of the controller ``name``'s law."""

    language = "python"

    def __init__(self, name: str):
        self.name = name

    def const(self, c: str) -> str:
        """A constant of the law: a class attribute."""
        return f"self.{c}"

    def state(self, v: str) -> str:
        """A state variable: a private attribute."""
        return f"self._{v}"

    def code(self, expr) -> str:
        """A SymPy expression as Python."""
        return sp.pycode(expr, fully_qualified_modules=False)

    def sgn(self, x: str) -> str:
        """``sgn(x)`` as a float."""
        return f"(({x} > 0.0) - ({x} < 0.0))"

    def tanh(self, arg: str) -> str:
        """``tanh(arg)`` (the module imports ``math``)."""
        return f"math.tanh({arg})"

    def zero_inside(self, x: str, bound: str, value: str) -> str:
        """``0`` while ``-bound < x < bound``, else ``value``."""
        return f"0.0 if -{bound} < {x} < {bound} else {value}"

    def same_sign(self, a: str, b: str) -> str:
        """Whether ``a`` and ``b`` are both positive or both negative."""
        return f"({a} > 0.0 and {b} > 0.0) or ({a} < 0.0 and {b} < 0.0)"
