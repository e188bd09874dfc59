"""expdd3/expdd4's direct formulas against the recursion they stand in for.

The direct formula is kept only where its rounding-error estimate is within
``DIRECT_TOL`` roundoffs; every other element takes :func:`divided_difference`. Random
nodes over many scales (both paths taken), double nodes ``x^2 = w``, ``w = 0``, complex
pairs and exponents beyond ``exp``'s range: the functions equal the recursion to
``1e-14 (1 + max |x|)``, 50-digit mpmath where the recursion is not the reference, and
arrays give the scalar calls' results bit for bit.
"""

from __future__ import annotations

import mpmath
import numpy as np
import pytest
from zoh_reference import divided_difference_reference

from symdesign.symbolic import numeric
from symdesign.symbolic.numeric import NUMERIC, divided_difference


def _nodes(rng, n):
    scale = 10.0 ** rng.uniform(-3, 1.7, n)
    xa, xb = rng.normal(size=n) * scale, rng.normal(size=n) * scale
    w = rng.normal(size=n) * scale * scale
    s = np.where(rng.random(n) < 0.5, rng.uniform(-8, 8, n), 0.0)
    # Edge rows: double nodes x^2 = w (both signs of x), w = 0, xa = xb, tiny w.
    k = n // 8
    w[:k] = xa[:k] * xa[:k]
    xa[k:2 * k] = -xa[k:2 * k]
    w[k:2 * k] = xa[k:2 * k] * xa[k:2 * k] * (1 + 1e-9)
    w[2 * k:3 * k] = 0.0
    xb[3 * k:4 * k] = xa[3 * k:4 * k]
    w[4 * k:5 * k] = 1e-30
    return xa, xb, w, s


def _recursion(nodes_real, w, s):
    y = numeric._root(w)
    return divided_difference([*nodes_real, y, -y], s).real


def _direct_taken(xa, xb, w, s):
    """Which elements take the direct formula, by the same estimate the functions use."""
    with np.errstate(all="ignore"):
        Cs, Ss = NUMERIC["coshsqrt"](w, s), NUMERIC["sinhcsqrt"](w, s)
        v3, e3 = numeric._direct3(xa, w, s, Cs, Ss)
        Fb, eb = numeric._direct3(xb, w, s, Cs, Ss)
        e4 = (e3 * np.abs(v3) + eb * np.abs(Fb)) / np.abs(v3 - Fb) + 2.0
    return e3 <= numeric.DIRECT_TOL, e4 <= numeric.DIRECT_TOL


def test_direct_formulas_equal_the_recursion():
    rng = np.random.default_rng(7)
    xa, xb, w, s = _nodes(rng, 4000)
    fast3, fast4 = _direct_taken(xa, xb, w, s)
    assert 0.2 < fast3.mean() < 0.95 and 0.1 < fast4.mean() < 0.95     # both paths are exercised
    got3, got4 = NUMERIC["expdd3"](xa, w, s), NUMERIC["expdd4"](xa, xb, w, s)
    ref3, ref4 = _recursion([xa], w, s), _recursion([xa, xb], w, s)
    tol = 1e-14 * (1.0 + np.maximum(np.abs(xa), np.abs(xb)))
    for got, ref in ((got3, ref3), (got4, ref4)):
        ok = np.isfinite(ref) & (ref != 0)
        assert np.all(np.abs(got[ok] - ref[ok]) <= tol[ok] * np.abs(ref[ok]))
        assert np.array_equal(np.isfinite(got), np.isfinite(ref))
    # Where the direct formula is not taken the recursion's numbers are returned as they are.
    assert np.array_equal(got3[~fast3], ref3[~fast3]) and np.array_equal(got4[~fast4], ref4[~fast4])


def _mp_dd(nodes, s) -> float:
    return float(mpmath.re(divided_difference_reference(nodes, s)))


def test_direct_formulas_against_mpmath():
    rng = np.random.default_rng(3)
    xa, xb, w, s = _nodes(rng, 160)
    fast3, fast4 = _direct_taken(xa, xb, w, s)
    got3, got4 = NUMERIC["expdd3"](xa, w, s), NUMERIC["expdd4"](xa, xb, w, s)
    checked = 0
    with mpmath.workdps(50):
        for i in np.flatnonzero(fast3 | fast4):
            y = mpmath.sqrt(mpmath.mpf(w[i])) if w[i] >= 0 else mpmath.sqrt(mpmath.mpc(w[i]))
            xs = [mpmath.mpf(xa[i]), mpmath.mpf(xb[i])]
            tol = 1e-14 * (1.0 + max(abs(xa[i]), abs(xb[i])))
            if fast3[i]:
                assert got3[i] == pytest.approx(_mp_dd([xs[0], y, -y], s[i]), rel=tol, abs=1e-300)
            if fast4[i] and xa[i] != xb[i]:
                assert got4[i] == pytest.approx(_mp_dd([*xs, y, -y], s[i]), rel=tol, abs=1e-300)
            checked += 1
    assert checked > 25


def test_arrays_give_the_scalar_calls_bit_for_bit():
    rng = np.random.default_rng(11)
    xa, xb, w, s = _nodes(rng, 64)
    a3, a4 = NUMERIC["expdd3"](xa, w, s), NUMERIC["expdd4"](xa, xb, w, s)
    for i in range(64):
        assert float(NUMERIC["expdd3"](xa[i], w[i], s[i])) == a3[i] or np.isnan(a3[i])
        assert float(NUMERIC["expdd4"](xa[i], xb[i], w[i], s[i])) == a4[i] or np.isnan(a4[i])


@pytest.mark.parametrize("x, s", [(-0.3, 0.3), (1.7, -2.0), (0.0, 0.0)])
def test_nodes_held_over_the_rows_give_the_scalar_calls_bit_for_bit(x, s):
    # x and s one number for every row (what a batch with the sample time fixed passes):
    # the arrays compute with them once; each element stays the scalar call's.
    rng = np.random.default_rng(5)
    w = np.concatenate([rng.normal(scale=3.0, size=40), [0.0, 1e-18, -1e-18]])
    xb = rng.normal(size=w.size)
    got = {"expdd3": NUMERIC["expdd3"](x, w, s), "expdd4": NUMERIC["expdd4"](x, xb, w, s),
           "coshsqrt": NUMERIC["coshsqrt"](w, s), "sinhcsqrt": NUMERIC["sinhcsqrt"](w, s)}
    for i in range(w.size):
        want = {"expdd3": NUMERIC["expdd3"](x, w[i], s), "expdd4": NUMERIC["expdd4"](x, xb[i], w[i], s),
                "coshsqrt": NUMERIC["coshsqrt"](w[i], s), "sinhcsqrt": NUMERIC["sinhcsqrt"](w[i], s)}
        for k, v in want.items():
            assert got[k].shape == w.shape and (float(v) == got[k][i] or np.isnan(got[k][i])), (k, i)


@pytest.mark.parametrize("x, w, s", [(2.0, 4.0, 0.0), (-3.0, 9.0, 1.0), (0.0, 0.0, 0.0),
                                     (800.0, 1.0, -790.0), (5.0, -1e6, 0.0), (1e-8, 1e-16, 0.0)])
def test_edge_nodes_fall_back_or_keep_their_digits(x, w, s):
    """Double nodes (``x^2 = w``: the direct formula divides by 0), an exponent beyond
    ``exp``'s range (the recursion's scaling), a fast complex pair, a tiny cluster."""
    got = float(NUMERIC["expdd3"](x, w, s))
    y = mpmath.sqrt(mpmath.mpf(w)) if w >= 0 else mpmath.sqrt(mpmath.mpc(w))
    with mpmath.workdps(60):
        exact = _mp_dd([mpmath.mpf(x), y, -y], s)
    assert got == pytest.approx(exact, rel=1e-14 * (1 + abs(x)))
