"""References and their internal models ``R(q) = Nr(q)/Dr(q)``.

``R(q)`` is the q-transform of the reference's samples ``r_k = r(kT)``; only its
denominator ``Dr`` (the internal model) enters the Diophantine equation.

=======  ==================  =================  ==============================
kind     ``r(t)``            ``Nr``             ``Dr``
=======  ==================  =================  ==============================
step     ``A``               ``A``              ``1 - q``
ramp     ``A t``             ``A T q``          ``(1 - q)^2``
sine     ``A sin(omega t)``  ``A sin(wT) q``    ``1 - 2 cos(omega T) q + q^2``
=======  ==================  =================  ==============================

The thesis rounds ``2 cos(0.02) = 1.9996`` to 2, which turns the sinusoid's internal
model into a ramp's (docs/method.md §5); the evaluation
(:meth:`~symdesign.symbolic.cache.Derivation.evaluate`) reproduces that only when
asked (``[reference] round_digits``).

Examples
--------
>>> internal_model("sine")[1]
[1, -2*cos(T*omega), 1]
"""

from __future__ import annotations

import sympy as sp

from symdesign.symbolic.symbols import A, T, omega

__all__ = ["KINDS", "internal_model"]

KINDS = ("step", "ramp", "sine")


def internal_model(kind: str) -> tuple[list[sp.Expr], list[sp.Expr]]:
    """``(Nr, Dr)`` of the reference ``kind``, ascending powers of ``q``."""
    if kind == "step":
        return [A], [sp.S.One, -sp.S.One]
    if kind == "ramp":
        return [sp.S.Zero, A * T], [sp.S.One, -2 * sp.S.One, sp.S.One]
    if kind == "sine":
        return [sp.S.Zero, A * sp.sin(omega * T)], [sp.S.One, -2 * sp.cos(omega * T), sp.S.One]
    raise ValueError(f"reference kind {kind!r} is not one of {', '.join(KINDS)}")

