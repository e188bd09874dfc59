"""How far the stored coefficients move the closed loop's poles: the quantization report.

A generated controller stores its outer law's coefficients in its precision (binary64 or
binary32) and realization (direct or delta, :mod:`~symdesign.codegen.realization`).
:func:`quantization_report` forms the closed loop's characteristic polynomial
``Dp Dc + Np N2`` (in ``q``) twice, exactly in rational arithmetic: with the design's
coefficients, and with the polynomials the stored coefficients realize; it finds both
polynomials' roots (the poles, in ``z``) to 30 digits with mpmath, pairs them, and
reports the largest displacement and whether every stored pole lies inside the unit
circle.  The plant model ``Np/Dp`` is the design's (the inner loop closed and sampled at
``T``); the inner loop's gains are not part of the analysis.

Pole placement's outer law is ``c = r`` (no coefficient): its report is the design's
poles, displaced by 0.

Examples
--------
>>> spec = {"N1": [2.0], "N2": [0.5], "Dc": [1.0, 0.25], "T": 0.01,
...         "controller": "deadbeat", "precision": "float", "realization": "direct"}
>>> rep = quantization_report(spec, Np=[0.0, 1.0], Dp=[1.0, -1.0])
>>> rep["stable"], rep["max_pole_displacement"] < 1e-7, rep["threshold"]
(True, True, 0.01)
"""

from __future__ import annotations

import itertools
from fractions import Fraction
from typing import Any

from symdesign.codegen.realization import equivalent_direct, precision, realization, stored_outer

__all__ = ["quantization_report", "closed_loop_poles", "THRESHOLD"]

#: Pole displacement (in the z-plane) above which ``generate`` warns: a hundredth of
#: the unit circle's radius (docs/embedded.md, "Quantization").
THRESHOLD = 0.01
#: Digits of the root finding.
DIGITS = 30


def _mul(a: list[Fraction], b: list[Fraction]) -> list[Fraction]:
    out = [Fraction(0)] * (len(a) + len(b) - 1)
    for i, x in enumerate(a):
        for j, y in enumerate(b):
            out[i + j] += x * y
    return out


def _add(a: list[Fraction], b: list[Fraction]) -> list[Fraction]:
    n = max(len(a), len(b))
    return [(a[i] if i < len(a) else 0) + (b[i] if i < len(b) else 0) for i in range(n)]


def _roots(coeffs: list[Fraction]) -> list[complex]:
    """Roots in ``z`` of ``sum c_i z^(m-i)`` (``c_0 != 0``) at :data:`DIGITS` digits (mpmath's
    Durand-Kerner iteration; the companion matrix's eigenvalues if it does not converge)."""
    import mpmath
    m = len(coeffs) - 1
    if m == 0:
        return []
    with mpmath.workdps(DIGITS):
        mp = [mpmath.mpf(c.numerator) / c.denominator for c in coeffs]
        try:
            return [complex(r) for r in mpmath.polyroots(mp, maxsteps=200, extraprec=2 * DIGITS)]
        except mpmath.libmp.NoConvergence:
            pass
        lead = mpmath.mpf(coeffs[0].numerator) / coeffs[0].denominator
        comp = mpmath.zeros(m, m)
        for j in range(m):
            c = coeffs[j + 1]
            comp[0, j] = -(mpmath.mpf(c.numerator) / c.denominator) / lead
        for i in range(1, m):
            comp[i, i - 1] = 1
        ev = mpmath.eig(comp, left=False, right=False)
        return [complex(e) for e in ev]


def closed_loop_poles(N2, Dc, Np, Dp, length: int | None = None) -> list[complex]:
    """The z-poles of ``Dp Dc + Np N2`` (coefficients ascending in ``q``), computed exactly.

    ``length`` pads the polynomial with zero coefficients (poles at 0) to that many
    coefficients, so that two realizations of different order compare pole for pole.

    >>> sorted(abs(p) for p in closed_loop_poles([0.5], [1.0], [0.0, 1.0], [1.0, -1.0]))
    [0.5]
    """
    frac = [[Fraction(x) for x in p] for p in (N2, Dc, Np, Dp)]
    char = _add(_mul(frac[3], frac[1]), _mul(frac[2], frac[0]))
    if length is not None:
        char = char + [Fraction(0)] * (length - len(char))
    while len(char) > 1 and char[0] == 0:       # a vanishing q^0 term lowers the z-degree
        char = char[1:]
    return _roots(char)


def _pair(design: list[complex], stored: list[complex]) -> float:
    """The largest distance of the pairing of the two pole sets that makes it least.

    Every pairing is tried up to 7 poles; beyond, each design pole (in order) takes the
    nearest stored pole left.  (No SciPy: ``generate`` loads none.)
    """
    if not design:
        return 0.0
    if len(design) <= 7:
        return min(max(abs(a - b) for a, b in zip(design, perm))
                   for perm in itertools.permutations(stored))
    left, worst = list(stored), 0.0
    for a in design:
        i = min(range(len(left)), key=lambda j: abs(a - left[j]))
        worst = max(worst, abs(a - left.pop(i)))
    return worst


def _sig(x: float) -> float:
    """``x`` to 6 significant digits, so the manifest's text does not follow the last ulp."""
    return float(f"{x:.6g}")


def quantization_report(spec: dict[str, Any], *, Np: list[float], Dp: list[float]) -> dict[str, Any]:
    """The closed loop's poles with the coefficients as the controller of ``spec`` stores them.

    Returns ``precision``, ``realization``, ``poles`` (how many), ``max_pole_displacement``
    (z-plane distance to the design's poles, paired), ``max_pole_radius`` (the stored
    loop's largest ``|z|``), ``design_max_pole_radius``, ``stable`` (every stored pole
    strictly inside the unit circle) and ``threshold`` (:data:`THRESHOLD`).
    """
    out: dict[str, Any] = {"precision": precision(spec), "realization": realization(spec),
                           "threshold": THRESHOLD}
    if spec.get("controller") == "pole_placement":
        design = closed_loop_poles([0.0], [1.0], Np, Dp)
        stored = design
    else:
        eq = equivalent_direct(stored_outer(spec))
        N2, Dc = eq["N2"], eq["Dc"]
        length = max(len(Dp) + len(Dc), len(Np) + len(N2)) - 1
        design = closed_loop_poles(spec["N2"], spec["Dc"], Np, Dp, length=length)
        same = ([Fraction(x) for x in spec["N2"]] == list(N2)
                and [Fraction(x) for x in spec["Dc"]] == list(Dc))
        # Stored exactly as designed (double, direct): the same poles, found once.
        stored = design if same else closed_loop_poles(N2, Dc, Np, Dp, length=length)
    radius = max((abs(p) for p in stored), default=0.0)
    out.update({"poles": len(stored), "max_pole_displacement": _sig(_pair(design, stored)),
                "max_pole_radius": _sig(radius),
                "design_max_pole_radius": _sig(max((abs(p) for p in design), default=0.0)),
                "stable": bool(radius < 1.0)})
    return out
