"""The evaluated ZOH closed forms against scipy and high-precision references.

* Outside cases: poles ``(-6, -6, -0.5)`` at ``T = 4.5`` and ``(-50, -50, -1)`` at
  ``T = 1`` (a double root of the quadratic factor, ``Delta = 0``) against
  :func:`scipy.signal.cont2discrete` and a 60-digit mpmath ZOH.
* ``expdd3`` / ``expdd4`` at and near ``w = 0`` (double roots), near ``x^2 = w`` and with
  a tiny imaginary part, against mpmath divided differences (hypothesis).
* Spreads of the poles' real parts times ``T`` from 1 to 1e12 (where the unscaled forms
  overflowed to NaN from about 750): normwise error at most ``1e-14 + 4e-15 spread T``
  against a residue reference at high precision (docs/numerics.md says why it grows).
* :func:`symdesign.c2d_zoh`: its errors and broadcasting.
"""

from __future__ import annotations

import math

import mpmath
import numpy as np
import pytest
import scipy.signal
from hypothesis import given, settings
from hypothesis import strategies as st
from zoh_reference import divided_difference_reference, expm_reference, normwise, poles_reference

import symdesign
from symdesign.errors import ParameterError
from symdesign.symbolic.numeric import NUMERIC

OUTSIDE_CASES = [((-6.0, -6.0, -0.5), 4.5), ((-50.0, -50.0, -1.0), 1.0)]


def _den(poles) -> np.ndarray:
    return np.real(np.poly(poles))


def _scipy_q(b0, den, T):
    numd, dend, _ = scipy.signal.cont2discrete(([b0], den), T, method="zoh")
    numd = np.ravel(numd)
    return np.concatenate([np.zeros(len(dend) - len(numd)), numd]) / dend[0], np.asarray(dend) / dend[0]


@pytest.mark.parametrize(("poles", "T"), OUTSIDE_CASES)
def test_double_root_of_the_quadratic_factor(poles, T):
    den = _den(poles)
    b0 = den[-1]
    Np, Dp = symdesign.c2d_zoh(b0, list(den[1:]), T)
    Np_m, Dp_m = expm_reference(b0, den[1:], T)
    assert normwise(Np, Np_m) <= 1e-14 and normwise(Dp, Dp_m) <= 1e-14
    Np_s, Dp_s = _scipy_q(b0, den, T)
    assert normwise(Np, Np_s) <= 1e-13 and normwise(Dp, Dp_s) <= 1e-13


def _dd(nodes) -> float:
    return float(mpmath.re(divided_difference_reference(nodes)))


def _pair(w):
    y = mpmath.sqrt(mpmath.mpf(w)) if w >= 0 else mpmath.sqrt(mpmath.mpc(w))
    return y, -y


def test_expdd4_at_w_zero_is_the_limit():
    # The third divided difference at xa, xb and a double node 0 (Delta = 0), and at
    # w = 1e-30, where sqrt(w) = 1e-15 cancelled (-8.2e18 instead of 1.58e18; at w = 0
    # substituting sqrt(w) = 1 was off by 3.9e-4).
    xa, xb = 50.0, 49.5                 # the (-50, -50, -1) loop at T = 1 has such nodes
    with mpmath.workdps(60):
        exact = _dd([mpmath.mpf(xa), mpmath.mpf(xb), mpmath.mpf(0), mpmath.mpf(0)])
    for w in (0.0, 1e-30, -1e-30):
        got = float(NUMERIC["expdd4"](xa, xb, w))
        assert got == pytest.approx(exact, rel=1e-14)
    assert exact == pytest.approx(1.58e18, rel=0.01)


W_NEAR_ZERO = st.one_of(st.just(0.0), st.floats(-1e-6, 1e-6), st.sampled_from([1e-30, -1e-30, 1e-300]))


@settings(max_examples=150, deadline=None)
@given(xa=st.floats(-60, 60), gap=st.one_of(st.just(0.0), st.floats(-1e-6, 1e-6), st.floats(-20, 20)),
       w=W_NEAR_ZERO, double=st.sampled_from(["none", "plus", "minus"]), dw=st.floats(-1e-9, 1e-9))
def test_divided_differences_near_double_roots(xa, gap, w, double, dw):
    """expdd3 and expdd4 near Delta = 0, near xa^2 = w (a pole of the cubic meeting the
    pair's), complex pairs with tiny imaginary part, against 50-digit mpmath."""
    xb = xa + gap
    if double != "none":
        w = xa * xa * (1.0 + dw)
        xa = xa if double == "plus" else -xa
    with mpmath.workdps(50):
        y, my = _pair(w)
        exact4 = _dd([mpmath.mpf(xa), mpmath.mpf(xb), y, my])
        exact3 = _dd([mpmath.mpf(xa), y, my])
    tol = 1e-14 * (1.0 + max(abs(xa), abs(xb)))
    assert float(NUMERIC["expdd4"](xa, xb, w)) == pytest.approx(exact4, rel=tol, abs=1e-300)
    assert float(NUMERIC["expdd3"](xa, w)) == pytest.approx(exact3, rel=tol, abs=1e-300)


def _reference_digits(spread_T: float) -> int:
    return 60 + 3 * int(math.log10(spread_T + 1.0))


@settings(max_examples=60, deadline=None)
@given(order=st.sampled_from([2, 3]), shape=st.sampled_from(["real", "slow-pair", "fast-pair"]),
       slow=st.floats(0.01, 10.0), log_spread=st.floats(0.0, 12.0), log_ratio=st.floats(-1.0, 1.0),
       angle=st.floats(0.01, 2.0))
def test_spread_poles_up_to_the_float_limit(order, shape, slow, log_spread, log_ratio, angle):
    """Spreads of the poles' real parts times T from 1 to 1e12: every answer returned,
    normwise within 1e-14 + 4e-15 spread T of a residue reference."""
    T = 10.0**log_ratio / slow
    spread_T = 10.0**log_spread
    fast = -slow - spread_T / T
    if order == 2:
        poles = [-slow, fast] if shape == "real" else [complex(fast, angle * fast), complex(fast, -angle * fast)]
        if shape == "slow-pair":
            poles = [complex(-slow, angle * slow), complex(-slow, -angle * slow)]
            spread_T = 0.0
    elif shape == "real":
        poles = [-slow, fast, 1.5 * fast]
    elif shape == "slow-pair":
        poles = [complex(-slow, angle * slow), complex(-slow, -angle * slow), fast]
    else:
        poles = [complex(fast, angle * fast), complex(fast, -angle * fast), -slow]
    den = _den(poles)
    b0 = den[-1]
    Np, Dp = symdesign.c2d_zoh(b0, list(den[1:]), T)
    assert all(math.isfinite(c) for c in Np + Dp)
    Np_r, Dp_r = poles_reference(b0, den[1:], T, dps=_reference_digits(spread_T))
    tol = 1e-14 + 4e-15 * spread_T
    assert normwise(Np, Np_r) <= tol and normwise(Dp, Dp_r) <= tol


def test_overflow_where_no_float_represents_the_answer():
    # An unstable pole with Re(p) T = 800: e^{pT} is not a float.
    with pytest.raises(ParameterError, match=r"Re\(p\) T = 800"):
        symdesign.c2d_zoh(1.0, [-400.0, 1.0], 2.0)


@pytest.mark.parametrize("bad", [([], 0.1), ([1.0] * 7, 0.1), ([1.0, 2.0], 0.0),
                                 ([1.0, float("nan")], 0.1), ("ab", 0.1)])
def test_c2d_zoh_rejects_bad_input(bad):
    den, T = bad
    with pytest.raises(ParameterError, match="c2d_zoh"):
        symdesign.c2d_zoh(1.0, den, T)


def test_c2d_zoh_broadcasts_like_single_calls():
    rng = np.random.default_rng(3)
    poles = -rng.uniform(0.1, 100.0, size=(50, 3))
    dens = np.array([_den(p) for p in poles])
    T = rng.uniform(1e-4, 2.0, size=50)
    Np, Dp = symdesign.c2d_zoh(dens[:, 3], [dens[:, 1], dens[:, 2], dens[:, 3]], T)
    assert all(np.shape(c) == (50,) for c in Np + Dp)
    for i in (0, 17, 49):
        one_N, one_D = symdesign.c2d_zoh(dens[i, 3], list(dens[i, 1:]), T[i])
        assert [float(c[i]) for c in Np] == one_N and [float(c[i]) for c in Dp] == one_D


@pytest.mark.parametrize("order", [2, 3])
def test_c2d_zoh_short_sample_times_against_60_digits(order):
    """At T/tau <= 1e-3 the closed forms keep their digits (1e-13 normwise)."""
    rng = np.random.default_rng(order)
    for _ in range(20):
        poles = -rng.uniform(0.5, 50.0, size=order)
        den = _den(poles)
        T = 10.0 ** rng.uniform(-6, -3) / poles.min() * -1.0
        Np, Dp = symdesign.c2d_zoh(den[-1], list(den[1:]), T)
        Np_r, Dp_r = expm_reference(den[-1], den[1:], T)
        assert normwise(Np, Np_r) <= 1e-13 and normwise(Dp, Dp_r) <= 1e-13
