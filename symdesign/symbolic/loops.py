"""The hierarchical loops and their closed-loop transfer function ``Tf(s)``.

Velocity loop (docs/method.md §3)::

    u = w - K v,   w' = Pv (rv - v)          Tf = v / rv

Position loop::

    u = w - K1 v - K2 q,   w' = Pv (rv - v),   rv = Pp (rp - q)      Tf = q / rp

This is the symbolic statement of the inner loop, the one the closed forms are derived
from; the numeric one that the simulator, the effort search and the code printers use is
:class:`symdesign.designs.inner_loop.InnerLoop` (tests/designs/test_inner_loop.py checks
that both give the same closed loop).

The gains ``K`` come from the design model.  The plant that forms ``Tf`` is a choice
(``deadbeat_model``): the design model itself (``"design"``), or the viscous-only
linear part ``Fv`` with the design model's gains (``"viscous"``) — which is what the
thesis's position loop uses, and which shows what the real plant does while slipping.

Examples
--------
>>> import sympy as sp
>>> from symdesign.symbolic.statespace import linearize
>>> from symdesign.symbolic.symbols import J, Pv
>>> K = sp.Symbol("K")
>>> num, den = closed_loop(linearize("velocity", "omit"), [K])
>>> num, den
([Pv/J], [1, (Fv + K)/J, Pv/J])
"""

from __future__ import annotations

import sympy as sp

from symdesign.symbolic.statespace import LinearModel
from symdesign.symbolic.symbols import Pp, Pv, s

__all__ = ["closed_loop", "closed_loop_matrices"]


def closed_loop_matrices(lm: LinearModel, K: list[sp.Expr]) -> tuple[sp.Matrix, sp.Matrix, sp.Matrix]:
    """State matrices ``(Acl, Bcl, Ccl)`` of the closed loop with the integrator state ``w``.

    The state is ``(v, w)`` for the velocity loop and ``(q, v, w)`` for the position
    loop; the input is ``rv`` resp. ``rp``.
    """
    n = lm.order
    Kr = sp.Matrix([K])
    Acl = sp.zeros(n + 1, n + 1)
    Acl[:n, :n] = lm.A - lm.B * Kr
    Acl[:n, n] = lm.B
    Bcl = sp.zeros(n + 1, 1)
    v_index = lm.states.index("v")
    # w' = Pv (rv - v), and in the position loop rv = Pp (rp - q).
    Acl[n, v_index] = -Pv
    if lm.loop == "velocity":
        Bcl[n] = Pv
    else:
        Acl[n, lm.states.index("q")] = -Pv * Pp
        Bcl[n] = Pv * Pp
    Ccl = sp.zeros(1, n + 1)
    Ccl[0, :n] = lm.C
    return Acl, Bcl, Ccl


def closed_loop(lm: LinearModel, K: list[sp.Expr]) -> tuple[list[sp.Expr], list[sp.Expr]]:
    """``Tf(s)`` as ``(num, den)`` coefficient lists, descending powers of ``s``, den monic."""
    Acl, Bcl, Ccl = closed_loop_matrices(lm, K)
    n = Acl.shape[0]
    M = s * sp.eye(n) - Acl
    den = sp.Poly(sp.expand(M.det(method="berkowitz")), s)
    num = sp.Poly(sp.expand((Ccl * M.adjugate() * Bcl)[0]), s)
    lc = den.LC()
    den_c = [sp.simplify(c / lc) for c in den.all_coeffs()]
    num_c = [sp.simplify(c / lc) for c in num.all_coeffs()]
    return num_c, den_c
