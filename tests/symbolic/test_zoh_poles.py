"""The ZOH over the poles (orders 1 to 6, numerators with zeros) against references.

* Random systems of orders 1–6 (:func:`zoh_reference.random_system`): simple real
  poles, complex pairs, double and triple poles, nearly double poles, a double
  complex pair, nearly equal pairs; ``T max |p|`` from 1e-4 to 20; numerators with
  zeros or a constant: normwise within ``2e-15 5^n`` (times the growth
  ``e^{n Re(p) T}`` of an unstable pole) of an 80-digit mpmath ``expm`` of the
  augmented matrix (docs/numerics.md says where the ``5^n`` comes from).
* Integrators (poles at 0) beside a resonant pair with antiresonance zeros.
* Spreads of the poles' real parts times ``T`` up to 1e12 at orders 4–6: every answer
  returned, close to a residue reference.
* Against :func:`scipy.signal.cont2discrete` and :func:`control.sample_system` where
  those are accurate; the order-2/3 closed forms of the designs and these agree.
* The symbolic side: radicals and ``CRootOf`` for numeric coefficients, evaluated with
  SymPy; the divided differences of ``exp`` at up to 7 nodes, confluent included.
* Errors and broadcasting of :func:`symdesign.c2d_zoh_tf`.
"""

from __future__ import annotations

import math

import control
import mpmath
import numpy as np
import pytest
import scipy.signal
import sympy as sp
from hypothesis import given, settings
from hypothesis import strategies as st
from zoh_reference import divided_difference_reference, expm_reference, normwise, poles_reference, random_system

import symdesign
from symdesign.errors import ParameterError
from symdesign.symbolic.numeric import divided_difference, polyroots
from symdesign.symbolic.zoh_poles import zoh_poles


def _growth(den, T) -> float:
    """``e^{n Re(p) T}`` of the largest unstable pole (1 when stable)."""
    top = max(float(np.max(np.roots([1.0, *den]).real)), 0.0)
    return math.exp(len(den) * top * T)


@settings(max_examples=max(8, settings.default.max_examples // 8))
@given(seed=st.integers(0, 2**32 - 1), order=st.integers(1, 6), numerator=st.booleans())
def test_random_systems_against_80_digit_expm(seed, order, numerator):
    num, den, T = random_system(np.random.default_rng(seed), order, numerator)
    Np, Dp = symdesign.c2d_zoh_tf(num, den, T)
    Np_r, Dp_r = expm_reference(0.0, den, T, dps=80, num=num)
    tol = 2e-15 * 5.0**order * _growth(den, T)
    assert normwise(Np, Np_r) <= tol and normwise(Dp, Dp_r) <= tol


@pytest.mark.parametrize("order", [4, 5, 6])
def test_c2d_zoh_repeated_poles_of_every_multiplicity(order):
    """``b0 / (s + 2)^n``, ``(s + 2)^{n-2} (s^2 + 2 s + 5)^1`` and a pole of multiplicity
    ``n - 1`` beside a nearly equal one (relative gap 1e-8), short and long ``T``."""
    cases = [[-2.0] * order, [-2.0] * (order - 2) + [-1 + 2j, -1 - 2j],
             [-3.0] * (order - 1) + [-3.0 * (1 + 1e-8)]]
    for poles in cases:
        den = np.real(np.poly(poles))
        for T in (1e-5, 3.0):
            Np, Dp = symdesign.c2d_zoh(den[-1], list(den[1:]), T)
            Np_r, Dp_r = expm_reference(den[-1], den[1:], T, dps=60)
            assert normwise(Np, Np_r) <= 1e-15 * 4.0**order
            assert normwise(Dp, Dp_r) <= 1e-15 * 4.0**order


@pytest.mark.parametrize(("num", "poles", "T"), [
    ([1.0], [0.0, 0.0, -1.0], 0.1),                                   # 1 / (s^2 (s + 1))
    ([1.0], [0.0] * 6, 0.2),                                          # 1 / s^6
    ([1.0, 0.0, 25.0], [0.0, 0.0, complex(-0.1, 5.0), complex(-0.1, -5.0)], 0.05),  # two-mass-like
    ([3.0, 1.0, 2.0], [0.0, 0.0, complex(-1, 2), complex(-1, -2), -30.0], 1e-3),
])
def test_integrators_and_a_resonant_pair_with_zeros(num, poles, T):
    """Poles at 0 (a rigid axis' double integrator) beside a lightly damped pair with its
    antiresonance zeros (a two-mass axis): within ``2e-15 5^n`` of 80-digit expm."""
    den = list(np.real(np.poly(poles))[1:])
    Np, Dp = symdesign.c2d_zoh_tf(num, den, T)
    Np_r, Dp_r = expm_reference(0.0, den, T, dps=80, num=num)
    tol = 2e-15 * 5.0 ** len(poles)
    assert normwise(Np, Np_r) <= tol and normwise(Dp, Dp_r) <= tol


@settings(max_examples=max(4, settings.default.max_examples // 15))
@given(order=st.integers(4, 6), slow=st.floats(0.01, 10.0), log_spread=st.floats(0.0, 12.0),
       log_ratio=st.floats(-1.0, 1.0), numerator=st.booleans())
def test_spread_poles_up_to_the_float_limit(order, slow, log_spread, log_ratio, numerator):
    """Real parts spread by up to 1e12 / T: every answer returned, within
    ``1e-15 4^n + 4e-15 spread T`` of a residue reference."""
    T = 10.0**log_ratio / slow
    spread_T = 10.0**log_spread
    fast = -slow - spread_T / T
    poles = [-slow, complex(-2 * slow, slow), complex(-2 * slow, -slow), fast, 1.5 * fast, 2.5 * fast][:order]
    den = np.real(np.poly(poles))
    num = [1.0, 0.5 * slow, slow * slow] if numerator else [den[-1]]
    Np, Dp = symdesign.c2d_zoh_tf(num, list(den[1:]), T)
    assert all(math.isfinite(c) for c in Np + Dp)
    digits = 60 + 3 * int(math.log10(spread_T + 1.0))
    Np_r, Dp_r = poles_reference(0.0, den[1:], T, dps=digits, num=num)
    tol = 1e-15 * 4.0**order + 4e-15 * spread_T
    assert normwise(Np, Np_r) <= tol and normwise(Dp, Dp_r) <= tol


def _scipy_q(num, den, T):
    numd, dend, _ = scipy.signal.cont2discrete((num, [1.0, *den]), T, method="zoh")
    numd = np.ravel(numd)
    return np.concatenate([np.zeros(len(dend) - len(numd)), numd]) / dend[0], np.asarray(dend) / dend[0]


def test_against_scipy_and_python_control_where_they_are_accurate():
    # Distinct, moderately spread poles at T |p| about 1, where the peers keep 10 digits
    # (c2d_zoh_tf: 13, against the 80-digit reference).
    pair = [complex(-1.5, 2.0), complex(-1.5, -2.0)]
    for num, poles in (([1.0], [-1.0, -2.0, *pair]), ([0.5, -1.0, 2.0], [-1.0, -2.0, *pair, -4.0]),
                       ([1.0, 2.0, 3.0, 4.0, 5.0, 6.0], [-1.0, -2.0, *pair, -4.0, -6.0])):
        for nm in (num, [1.0]):
            n = len(poles)
            d = list(np.real(np.poly(poles))[1:])
            Np, Dp = symdesign.c2d_zoh_tf(nm, d, 0.3)
            Np_r, Dp_r = expm_reference(0.0, d, 0.3, dps=80, num=nm)
            assert normwise(Np, Np_r) <= 1e-13 and normwise(Dp, Dp_r) <= 1e-13
            Np_s, Dp_s = _scipy_q(nm, d, 0.3)
            assert normwise(Np, Np_s) <= 1e-10 and normwise(Dp, Dp_s) <= 1e-10
            sysd = control.sample_system(control.tf(nm, [1.0, *d]), 0.3, method="zoh")
            num_c, den_c = np.ravel(sysd.num[0][0]), np.ravel(sysd.den[0][0])
            Np_c = np.concatenate([np.zeros(n + 1 - len(num_c)), num_c]) / den_c[0]
            assert normwise(Np, Np_c) <= 1e-10 and normwise(Dp, den_c / den_c[0]) <= 1e-10


def test_the_order_2_and_3_forms_and_the_forms_over_the_poles_agree():
    rng = np.random.default_rng(5)
    for order in (2, 3):
        for _ in range(10):
            num, den, T = random_system(rng, order, numerator=False)
            a = symdesign.c2d_zoh(num[0], den, T)
            b = symdesign.c2d_zoh_tf(num, den, T)
            tol = 1e-13 * _growth(den, T)
            assert normwise(a[0], b[0]) <= tol and normwise(a[1], b[1]) <= tol


def test_divided_differences_at_seven_nodes_confluent_and_complex():
    """``exp[x_0..x_6]`` at a triple node, a near pair, a conjugate pair; 50 digits."""
    nodes = [0.0, -3.0, -3.0, -3.0, -5.0, -5.0 + 1e-9, 2.0]
    for shift in (0.0, 1j, -40.0):
        xs = [x + shift if i == 6 else x for i, x in enumerate(nodes)]
        with mpmath.workdps(50):
            exact = complex(divided_difference_reference([mpmath.mpc(x) for x in xs]))
        got = complex(divided_difference(xs))
        assert abs(got - exact) <= 1e-14 * abs(exact)


def test_polyroots_keeps_a_cluster_and_polishes_a_far_root():
    # A triple root: the computed cluster is a cluster of roots of a nearby polynomial.
    r = polyroots(list(np.poly([-1.0, -1.0, -1.0, -0.5, -2.0, -2.0])[1:]))
    assert np.max(np.abs(np.real(np.poly(r)) - np.poly([-1.0, -1.0, -1.0, -0.5, -2.0, -2.0]))) <= 1e-13
    # A slow root 1e10 below the others keeps its relative digits.
    r = polyroots(list(np.poly([-1e-5, -1e5, -2e5, -3e5])[1:]))
    assert abs(r[0] + 1e-5) <= 1e-15 * 1e-5 * 8
    assert list(np.abs(r)) == sorted(np.abs(r))


def test_symbolic_forms_with_radicals_and_crootof():
    """Numeric coefficients: factors of degree <= 2 in radicals, an irreducible cubic
    as ``CRootOf``; evaluated by SymPy at 30 digits, against the 80-digit reference."""
    s = sp.Symbol("s")
    T = sp.Rational(3, 10)
    for D, rootof in [((s + 1) ** 2 * (s**2 + s + 1), False), ((s + 2) * (s**3 + 9 * s**2 + 24 * s + 19), True)]:
        den = sp.Poly(D, s).all_coeffs()[1:]
        num = [1, 3]
        defs, Np, Dp = zoh_poles(num, den, T)
        kinds = {type(e).__name__ for _, e in defs.items[:4]}
        assert ("ComplexRootOf" in kinds) == rootof
        vals: dict = {}
        for sym, expr in defs.items:                  # in order, each from the earlier
            vals[sym] = sp.N(expr.subs(vals), 30)
        got_N = [complex(sp.N(sp.sympify(c).subs(vals), 30)).real for c in Np]
        got_D = [complex(sp.N(sp.sympify(c).subs(vals), 30)).real for c in Dp]
        ref_N, ref_D = expm_reference(0.0, [float(a) for a in den], float(T), dps=80, num=num)
        assert normwise(got_N, ref_N) <= 1e-15 and normwise(got_D, ref_D) <= 1e-15


def test_symbolic_forms_name_the_poles():
    a = sp.symbols("a4 a3 a2 a1 a0", real=True)
    b1, b0, T = sp.symbols("b1 b0 T", real=True)
    defs, Np, Dp = zoh_poles([b1, b0], list(a), T)
    names = defs.names()
    assert names[:5] == [f"p_{k}" for k in range(1, 6)]
    assert defs.items[0][1].func.__name__ == "polyroot" and "Nd_1" in names and "y_5" in names
    assert len(Np) == 6 and len(Dp) == 6 and Np[0] == 0 and Dp[0] == 1
    with pytest.raises(ValueError, match="orders 1 to 6"):
        zoh_poles([1], list(sp.symbols("c0:7")), T)


def test_c2d_zoh_tf_broadcasts_like_single_calls():
    rng = np.random.default_rng(8)
    poles = -rng.uniform(0.1, 50.0, size=(40, 5))
    dens = np.array([np.poly(p) for p in poles])
    T = rng.uniform(1e-4, 1.0, size=40)
    num = [np.ones(40), rng.normal(size=40), 2.0]
    Np, Dp = symdesign.c2d_zoh_tf(num, [dens[:, k] for k in range(1, 6)], T)
    assert all(np.shape(c) == (40,) for c in Np + Dp)
    for i in (0, 13, 39):
        # A single call takes the numbers' path of the divided differences: the same
        # recursion, its rounding not bit for bit numpy's.
        one_N, one_D = symdesign.c2d_zoh_tf([1.0, float(num[1][i]), 2.0], list(dens[i, 1:]), T[i])
        assert normwise([float(c[i]) for c in Np], one_N) <= 1e-13
        assert normwise([float(c[i]) for c in Dp], one_D) <= 1e-13


@pytest.mark.parametrize(("num", "den", "T", "match"), [
    ([1.0, 0.0, 0.0], [3.0, 2.0], 0.1, "num has degree 2"),
    ([], [3.0, 2.0], 0.1, "not a list"),
    ("ab", [3.0, 2.0], 0.1, "not a list"),
    ([1.0, float("inf")], [3.0, 2.0], 0.1, r"num\[1\] = inf is not finite"),
    ([1.0], [1.0] * 7, 0.1, "den has 7 coefficients"),
    ([1.0], [], 0.1, "den has 0 coefficients"),
    ([1.0], [1.0, 2.0], -1.0, "T = -1.0 must be > 0"),
])
def test_c2d_zoh_tf_rejects_bad_input(num, den, T, match):
    with pytest.raises(ParameterError, match=f"c2d_zoh_tf: .*{match}"):
        symdesign.c2d_zoh_tf(num, den, T)


def test_overflow_is_named_at_order_5():
    den = list(np.real(np.poly([200.0, -1.0, -2.0, -3.0, -4.0]))[1:])
    with pytest.raises(ParameterError, match=r"c2d_zoh: the ZOH .* not representable.*Re\(p\) T = 800"):
        symdesign.c2d_zoh(1.0, den, 4.0)
