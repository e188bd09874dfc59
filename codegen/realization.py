"""The numbers a generated controller stores: precision and the outer law's realization.

``[codegen] precision`` chooses the number type (``"double"`` or ``"float"``: IEEE
binary64 or binary32); ``[codegen] realization`` the outer law's form (docs/embedded.md):

- ``"direct"``: ``Dc(q) c = N1(q) r - N2(q) y`` with the coefficients of the
  polynomials in ``q = z^-1``, as the design gives them;
- ``"delta"``: the numerators in the delta operator's differences,
  ``N(q) = sum n_j Delta^j`` with ``Delta = 1 - q`` (``T`` times the backward delta
  operator ``(1 - q)/T = q (z - 1)/T``), and ``Dc`` in ``q``:
  ``c = sum n1_j Delta^j r - sum n2_j Delta^j y - sum Dc_i c_(k-i)``.  The differences
  of successive samples are computed exactly in floating point (Sterbenz) and the
  ``n_j`` do not cancel as ``T`` shrinks, where the direct form's ``N2`` coefficients
  grow and cancel (docs/embedded.md says why this form and not the delta operator's
  state space).

:func:`delta_coefficients` converts exactly (rational arithmetic on the design's
doubles); :func:`stored_outer` rounds to the precision; :func:`equivalent_direct` maps
stored coefficients back to the polynomials in ``q`` they realize (exactly), which is
what the quantization analysis (:mod:`~symdesign.codegen.quantization`) needs.

Examples
--------
>>> f32(0.1), f32(0.1) == 0.1
(0.10000000149011612, False)
>>> d = delta_coefficients([2.0], [1.0, -0.5], [1.0, 0.25])
>>> [float(x) for x in d["n2"]]
[0.5, 0.5]
"""

from __future__ import annotations

import math
import struct
from fractions import Fraction
from math import comb
from typing import Any

__all__ = ["f32", "stored_value", "float_literal", "delta_coefficients", "equivalent_direct",
           "stored_outer", "precision", "realization", "to_differences", "from_differences"]

_F32 = struct.Struct("<f")


def f32(x: float) -> float:
    """``x`` rounded to the nearest binary32 value (as C's ``(float)x``); overflow gives inf.

    >>> f32(1e39), f32(-1e39)
    (inf, -inf)
    """
    try:
        return _F32.unpack(_F32.pack(x))[0]
    except OverflowError:
        return math.copysign(math.inf, x)


def precision(spec: dict[str, Any]) -> str:
    """The spec's ``precision`` (``"double"`` when the spec does not name it)."""
    return spec.get("precision", "double")


def realization(spec: dict[str, Any]) -> str:
    """The spec's ``realization`` (``"direct"`` when the spec does not name it)."""
    return spec.get("realization", "direct")


def stored_value(x: float, prec: str) -> float:
    """``x`` as a controller of precision ``prec`` stores it."""
    return f32(x) if prec == "float" else float(x)


def float_literal(x: float) -> str:
    """The shortest decimal that reads back as the binary32 value ``f32(x)``, C-suffixed.

    >>> float_literal(0.1), float_literal(1500.0), float_literal(5e-4)
    ('0.1f', '1500.0f', '0.0005f')
    """
    v = f32(x)
    for digits in range(1, 10):
        text = f"{v:.{digits}g}"
        if f32(float(text)) == v:
            break
    if "e" in text:
        mant, exp = text.split("e")
        text = (mant if "." in mant else mant + ".0") + "e" + str(int(exp))
        if -5 <= int(exp) < 16:
            text = repr(float(text))
    elif "." not in text:
        text += ".0"
    return text + "f"


def to_differences(p: list[float | Fraction]) -> list[Fraction]:
    """Coefficients ``n_j`` of ``p(q) = sum n_j (1 - q)^j`` (``p`` ascending in ``q``), exactly.

    >>> [float(x) for x in to_differences([168.5, -221.5, 80.25])]
    [27.25, 61.0, 80.25]
    """
    out = [Fraction(0)] * len(p)
    for i, pi in enumerate(p):          # q^i = (1 - w)^i = sum C(i, j) (-w)^j
        for j in range(i + 1):
            out[j] += Fraction(pi) * comb(i, j) * (-1) ** j
    return out


def from_differences(c: list[float | Fraction]) -> list[Fraction]:
    """The inverse of :func:`to_differences`: ascending coefficients in ``q``, exactly.

    >>> [float(x) for x in from_differences(to_differences([1.0, 2.0, 3.0]))]
    [1.0, 2.0, 3.0]
    """
    out = [Fraction(0)] * len(c)
    for j, cj in enumerate(c):          # (1 - q)^j = sum C(j, i) (-q)^i
        for i in range(j + 1):
            out[i] += Fraction(cj) * comb(j, i) * (-1) ** i
    return out


def delta_coefficients(N1: list[float], N2: list[float], Dc: list[float]) -> dict[str, Any]:
    """The outer law's delta form, exactly: the numerators in differences, ``Dc`` as it is.

    ``n1``, ``n2``: :func:`to_differences` of ``N1`` and ``N2`` (so ``N2(q) y = sum n2_j
    Delta^j y`` with ``Delta = 1 - q`` the backward difference, ``T`` times the delta
    operator's ``(1 - q)/T``); ``Dc`` unchanged (its coefficients in ``q`` do not cancel).
    """
    return {"n1": to_differences(N1), "n2": to_differences(N2), "Dc": [Fraction(x) for x in Dc]}


def stored_outer(spec: dict[str, Any]) -> dict[str, Any]:
    """The outer law's coefficients exactly as the controller of ``spec`` stores them.

    ``{"realization": "direct", "N1", "N2", "Dc"}`` or ``{"realization": "delta", "n1",
    "n2", "Dc"}``, each number a float rounded to the spec's precision.
    """
    prec = precision(spec)
    if realization(spec) == "direct":
        return {"realization": "direct",
                **{k: [stored_value(x, prec) for x in spec[k]] for k in ("N1", "N2", "Dc")}}
    d = delta_coefficients(spec["N1"], spec["N2"], spec["Dc"])
    return {"realization": "delta", **{k: [stored_value(float(x), prec) for x in d[k]]
                                        for k in ("n1", "n2", "Dc")}}


def equivalent_direct(stored: dict[str, Any]) -> dict[str, list[Fraction]]:
    """The polynomials in ``q`` (ascending, exact) that stored coefficients realize.

    >>> st = {"realization": "delta", "n1": [2.0], "n2": [0.5, 0.5], "Dc": [1.0, 0.25]}
    >>> {k: [float(x) for x in v] for k, v in equivalent_direct(st).items()}
    {'N1': [2.0], 'N2': [1.0, -0.5], 'Dc': [1.0, 0.25]}
    """
    if stored["realization"] == "direct":
        return {k: [Fraction(x) for x in stored[k]] for k in ("N1", "N2", "Dc")}
    return {"N1": from_differences(stored["n1"]), "N2": from_differences(stored["n2"]),
            "Dc": [Fraction(x) for x in stored["Dc"]]}
