"""An ordered chain of named intermediate expressions.

Closed forms stay readable when they are written in a few named intermediates
(``a1``, ``Delta``, ``Ad_11``, ...) instead of one page-long expression.  A
:class:`Definitions` holds them in an order where each uses only the primary symbols
and the earlier names, which is the order ``symdesign derive --json`` prints them in
and the order the numeric evaluator computes them in.

Examples
--------
>>> import sympy as sp
>>> x = sp.Symbol("x")
>>> defs = Definitions()
>>> y = defs.add("y", x**2 + 1)
>>> z = defs.add("z", 2*y)
>>> defs.expand(z)
2*x**2 + 2
"""

from __future__ import annotations

from dataclasses import dataclass, field

import sympy as sp

__all__ = ["Definitions"]


@dataclass
class Definitions:
    """Ordered ``name -> expression`` pairs, each a real-valued intermediate symbol."""

    items: list[tuple[sp.Symbol, sp.Expr]] = field(default_factory=list)

    def add(self, name: str, expr: sp.Expr, *, force: bool = False) -> sp.Symbol:
        """Define ``name = expr`` and return the symbol standing for it.

        A number is returned as it is, and so is a bare symbol unless ``force``.
        ``name`` must read back as a plain symbol under :func:`sympy.sympify`
        (not ``E``, ``S``, ``zeta``, ...).
        """
        expr = sp.sympify(expr)
        if expr.is_Number or (expr.is_Atom and not force):
            return expr
        if any(sym.name == name for sym, _ in self.items):
            raise ValueError(f"definition {name!r} exists already")
        if not isinstance(sp.sympify(name), sp.Symbol):
            raise ValueError(f"definition name {name!r} means something else to sympify")
        sym = sp.Symbol(name, real=True)
        self.items.append((sym, expr))
        return sym

    def names(self) -> list[str]:
        """Names in definition order."""
        return [sym.name for sym, _ in self.items]

    def substitutions(self) -> dict[sp.Symbol, sp.Expr]:
        """Each symbol mapped to its expression in primary symbols only."""
        out: dict[sp.Symbol, sp.Expr] = {}
        for sym, expr in self.items:
            out[sym] = expr.xreplace(out)
        return out

    def expand(self, expr: sp.Expr) -> sp.Expr:
        """``expr`` with every intermediate replaced by its primary-symbol form."""
        return sp.sympify(expr).xreplace(self.substitutions())

    def extend(self, other: Definitions) -> None:
        """Append the definitions of ``other`` (names must not clash)."""
        for sym, expr in other.items:
            if any(s.name == sym.name for s, _ in self.items):
                raise ValueError(f"definition {sym.name!r} exists already")
            self.items.append((sym, expr))
