"""Performance specifications to damping ratio, natural frequency and target polynomial.

Settling time and overshoot (the thesis's eqs. 2.21, 2.22)::

    zeta = sqrt(ln(PO)^2 / (ln(PO)^2 + pi^2))
    wn   = -ln(PO sqrt(1 - zeta^2)) / (zeta Ts)

Eq. (2.22) is the envelope bound ``e^{-zeta wn t} / sqrt(1 - zeta^2) = delta`` with the
band ``delta`` set equal to the overshoot ``PO``, not the 2 % band the thesis states
(docs/method.md §2): its band is the overshoot itself (5 % only at 5 % overshoot).
Placed this way, the prototype settles (2 %) in 0.63 Ts at 1 % overshoot, 1.25 Ts at
5 % and 2.2 Ts at 20 %.  It is the settling rule ``"thesis"``, reproduced as printed.

The settling rule ``"exact"`` (the default of a configuration) places ``wn`` so that
the placed polynomial's step response settles in the 2 % band at ``Ts``.  That time has
no closed form in ``PO`` (it jumps where the last band exit moves from one peak to the
next), so under ``"exact"`` ``wn`` is the primary numeric input ``wn_spec``, computed in
:mod:`symdesign.designs.settling` from the closed-form step response.  The target is
``s^2 + 2 zeta wn s + wn^2`` (eq. 2.20 misprints ``zeta wn s``).

ITAE: :data:`ITAE_COEFFICIENTS` is the standard table of optimum step-response
coefficients, orders 1–8, normalised to ``wn = 1``: the characteristic polynomials
that minimise the integral of time times absolute error of a step, found on an analog
computer by D. Graham and R. C. Lathrop ("The synthesis of optimum transient
response: criteria and standard forms", Transactions of the AIEE, Part II, vol. 72,
1953, pp. 273–288) for orders 2 to 8 and reproduced in control textbooks (Dorf and
Bishop, *Modern Control Systems*) up to order 6; orders 7 and 8 are the paper's.
Under ``"thesis"``, ``wn`` follows from ``wn Ts = ITAE_NORMALIZED_SETTLING[order]`` (4
for order 1: four time constants; 8 for order 2, as in the thesis); under ``"exact"``
from the ITAE polynomial's own 2 % settling time.

Examples
--------
>>> round(float(damping_ratio(0.05)), 6), round(float(natural_frequency(0.05, 0.01)), 3)
(0.690107, 480.955)
>>> itae_polynomial(2, 800)
s**2 + 1120*s + 640000
"""

from __future__ import annotations

import sympy as sp

from symdesign.symbolic.symbols import PO, Ts, s, wn_spec

__all__ = ["damping_ratio", "natural_frequency", "ITAE_COEFFICIENTS", "ITAE_NORMALIZED_SETTLING",
           "itae_polynomial", "target_polynomial", "loop_specs", "SETTLING_RULES",
           "placed_polynomial"]

R = sp.Rational

#: Optimum ITAE coefficients for a step input, descending powers of s, wn = 1.
ITAE_COEFFICIENTS: dict[int, tuple[sp.Rational, ...]] = {
    1: (R(1), R(1)),
    2: (R(1), R(14, 10), R(1)),
    3: (R(1), R(175, 100), R(215, 100), R(1)),
    4: (R(1), R(21, 10), R(34, 10), R(27, 10), R(1)),
    5: (R(1), R(28, 10), R(5), R(55, 10), R(34, 10), R(1)),
    6: (R(1), R(325, 100), R(660, 100), R(860, 100), R(745, 100), R(395, 100), R(1)),
    7: (R(1), R(4475, 1000), R(1042, 100), R(1508, 100), R(1554, 100), R(1064, 100), R(458, 100), R(1)),
    8: (R(1), R(520, 100), R(1280, 100), R(2160, 100), R(2575, 100), R(2220, 100), R(1330, 100),
        R(515, 100), R(1)),
}

#: The settling rules :func:`loop_specs` knows (``[design] settling_rule``).
SETTLING_RULES = ("exact", "thesis")

#: ``wn Ts`` used to set ``wn`` from a settling time, by order (thesis conventions).
ITAE_NORMALIZED_SETTLING: dict[int, int] = {1: 4, 2: 8}


def damping_ratio(po: sp.Expr = PO) -> sp.Expr:
    """Damping ratio of a 2nd-order loop with overshoot ``po`` (a fraction)."""
    return sp.sqrt(sp.log(po) ** 2 / (sp.log(po) ** 2 + sp.pi**2))


def natural_frequency(po: sp.Expr = PO, ts: sp.Expr = Ts) -> sp.Expr:
    """Natural frequency from overshoot ``po`` and settling time ``ts`` (eq. 2.22).

    The envelope bound with the band equal to the overshoot (not a 2 % band, and a 5 %
    band only at 5 % overshoot): the settling rule ``"thesis"``.
    """
    zeta = damping_ratio(po)
    return -sp.log(po * sp.sqrt(1 - zeta**2)) / (zeta * ts)


def itae_polynomial(order: int, wn: sp.Expr, var: sp.Symbol = s) -> sp.Expr:
    """The ITAE-optimal characteristic polynomial of ``order`` (1–8) at ``wn``."""
    if order not in ITAE_COEFFICIENTS:
        raise ValueError(f"ITAE order {order} is not tabulated; orders 1 to 8 are")
    coeffs = ITAE_COEFFICIENTS[order]
    return sp.expand(sum(c * wn ** k * var ** (order - k) for k, c in enumerate(coeffs)))


def target_polynomial(loop: str, zeta: sp.Expr | None, wn: sp.Expr) -> sp.Expr:
    """The placed characteristic polynomial: ``s + wn`` (velocity loop) or
    ``s^2 + 2 zeta wn s + wn^2`` (position loop; ITAE has ``zeta = 0.7``)."""
    if loop == "velocity":
        return s + wn
    return s**2 + 2 * zeta * wn * s + wn**2


def loop_specs(loop: str, method: str, rule: str = "thesis"
               ) -> tuple[sp.Expr | None, sp.Expr, sp.Expr]:
    """``(zeta, wn, target polynomial in s)`` of the pole placement of ``loop``.

    Under ``rule = "thesis"`` the velocity loop is first order: ``s + wn`` with
    ``wn = 4/Ts`` for both methods (four time constants, the ITAE first-order
    prototype), so it has no damping ratio (``None``); the position loop has ``wn`` of
    eq. 2.22 (settling) or ``8/Ts`` (ITAE).  Under ``rule = "exact"``, ``wn`` is the
    primary symbol ``wn_spec`` for every loop and method (a number the designs layer
    computes so that the placed polynomial settles, 2 % band, in ``Ts``).  For ITAE,
    ``zeta`` is half the tabulated ``1.4``.

    Examples
    --------
    >>> loop_specs("velocity", "settling")[1], loop_specs("velocity", "settling", "exact")[1]
    (4/Ts, wn_spec)
    """
    if rule not in SETTLING_RULES:
        raise ValueError(f"settling rule {rule!r} is not 'exact' or 'thesis'")
    if loop == "velocity":
        zeta, wn = None, ITAE_NORMALIZED_SETTLING[1] / Ts
    elif loop != "position":
        raise ValueError(f"loop {loop!r} is not 'velocity' or 'position'")
    elif method == "settling":
        zeta, wn = damping_ratio(PO), natural_frequency(PO, Ts)
    elif method == "itae":
        zeta, wn = ITAE_COEFFICIENTS[2][1] / 2, ITAE_NORMALIZED_SETTLING[2] / Ts
    else:
        raise ValueError(f"method {method!r} is not 'settling' or 'itae'")
    if rule == "exact":
        wn = wn_spec
    return zeta, wn, target_polynomial(loop, zeta, wn)


def placed_polynomial(loop: str, method: str, order: int, zeta: sp.Expr | None, wn: sp.Expr,
                      rho: sp.Expr) -> sp.Expr:
    """The placed polynomial ``eig(A - B K)`` of a described plant's loop of ``order`` states.

    ``method = "itae"``: the ITAE polynomial of ``order`` at ``wn``.  ``"settling"``: the
    velocity loop ``(s + wn) (s + rho wn)^(order - 1)``, the position loop
    ``(s^2 + 2 zeta wn s + wn^2) (s + rho wn)^(order - 2)``; the further poles are repeated
    on purpose.  For the rigid axis's orders (1 and 2) it is :func:`target_polynomial`.

    Examples
    --------
    >>> wn, rho = sp.symbols("wn rho", positive=True)
    >>> sp.factor(placed_polynomial("velocity", "settling", 2, None, wn, rho))
    (s + wn)*(rho*wn + s)
    >>> placed_polynomial("position", "settling", 2, sp.Rational(1, 2), wn, rho)
    s**2 + s*wn + wn**2
    """
    if method == "itae":
        return itae_polynomial(order, wn)
    if method != "settling":
        raise ValueError(f"method {method!r} is not 'settling' or 'itae'")
    if loop == "velocity":
        return sp.expand((s + wn) * (s + rho * wn) ** (order - 1))
    if order < 2:
        raise ValueError(f"a position loop has at least 2 states, not {order}")
    return sp.expand((s**2 + 2 * zeta * wn * s + wn**2) * (s + rho * wn) ** (order - 2))
