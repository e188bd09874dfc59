"""The Sylvester-matrix Diophantine solver, and the coprimality checks of a design."""

import numpy as np
import pytest
import sympy as sp

from symdesign.designs.evaluate import _check_coprime
from symdesign.errors import DegreeError, NotCoprimeError
from symdesign.symbolic import diophantine

q = sp.Symbol("q")


def P(c):
    return sum(ci * q**k for k, ci in enumerate(c))


@pytest.mark.parametrize("a, b", [
    ([0, 2, 1], [1, -1]),
    ([0, 3, -1, 2], [1, -2, 1]),
    ([0, 1, 5, 2], [1, 0.5, 0.25, 0.125]),
])
def test_minimal_solution_is_exact(a, b):
    a = [sp.nsimplify(x) for x in a]
    b = [sp.nsimplify(x) for x in b]
    X, Y = diophantine.solve(a, b, [1])
    assert sp.expand(P(a) * P(X) + P(b) * P(Y) - 1) == 0
    assert len(X) - 1 < diophantine.degree(b) and len(Y) - 1 < diophantine.degree(a)


def test_higher_degrees_give_a_minimum_norm_solution():
    a, b = [0, 2, 1], [sp.S(1), -1]
    X, Y = diophantine.solve(a, b, [1], degrees=(1, 2))
    assert sp.expand(P(a) * P(X) + P(b) * P(Y) - 1) == 0
    # minimum norm among all solutions X0 + b t, Y0 - a t
    M = np.array(diophantine.sylvester(a, b, 1, 2).tolist(), dtype=float)
    z = np.linalg.lstsq(M, np.eye(M.shape[0])[:, 0], rcond=None)[0]
    np.testing.assert_allclose([float(v) for v in X + Y], z, rtol=1e-12)


def test_symbolic_coefficients():
    n1, n2, r1 = sp.symbols("n1 n2 r1")
    X, Y = diophantine.solve([0, n1, n2], [1, r1], [1])
    assert sp.simplify(sp.expand((n1 * q + n2 * q**2) * P(X) + (1 + r1 * q) * P(Y)) - 1) == 0


@pytest.mark.parametrize("degrees", [(0, 0), (0, 1), (5, 0)])
def test_degrees_without_solution(degrees):
    with pytest.raises(DegreeError, match="no solution"):
        diophantine.solve([0, 2, 1], [1, -1, 3], [1], degrees=degrees)


def test_thesis_printed_position_degrees_admit_no_solution():
    # Section 3.10 prints N1 = aq + b, Q1 = cq + d for deg Np = 3, deg Dr = 1:
    # five equations in four unknowns.
    n = sp.symbols("n1:4")
    with pytest.raises(DegreeError, match="5 equations"):
        diophantine.solve([0, *n], [1, -1], [1], degrees=(1, 1))


def test_common_root_is_named():
    # Np = q (1 - q) shares q = 1 with the step's Dr = 1 - q.
    with pytest.raises(NotCoprimeError, match="root q=1"):
        _check_coprime([0.0, 1.0, -1.0], [1.0, -1.0], "Np N1 + Dr Q1 = 1", None)


def test_common_complex_root_is_named():
    w = 0.3
    dr = [1.0, -2 * np.cos(w), 1.0]                 # roots e^{+-iw}
    np_ = list(np.convolve([0.0, 1.0], np.convolve(dr, [1.0, 0.5])))
    with pytest.raises(NotCoprimeError, match=r"q=0\.955336[+-]0\.29552j"):
        _check_coprime(np_, dr, "Np N1 + Dr Q1 = 1", None)


def test_coprime_pair_returns_condition_number():
    cond = _check_coprime([0.0, 0.3663, 0.10186], [1.0, -1.0], "Np N1 + Dr Q1 = 1", None)
    assert 1 <= cond < 100


# ------------------------------------------------------------- floats: stable, or a typed error

def _exact_reference(a, b, c, nx, ny):
    """The exact solution (unique, or of minimum norm) of the floats as given, in Fractions."""
    from fractions import Fraction as F
    M = np.array(diophantine.sylvester_array(a, b, nx, ny), dtype=object)
    M = [[F(float(x)) for x in row] for row in M]
    rows, cols = len(M), len(M[0])
    rhs = [F(float(x)) for x in c] + [F(0)] * (rows - len(c))

    def gauss(A, y):                       # A square and nonsingular
        n = len(A)
        A = [row[:] + [y[i]] for i, row in enumerate(A)]
        for k in range(n):
            p = next(i for i in range(k, n) if A[i][k] != 0)
            A[k], A[p] = A[p], A[k]
            for i in range(n):
                if i != k and A[i][k] != 0:
                    f = A[i][k] / A[k][k]
                    A[i] = [x - f * yk for x, yk in zip(A[i], A[k])]
        return [A[i][n] / A[i][i] for i in range(n)]

    if rows == cols:
        z = gauss(M, rhs)
    else:                                  # z = M^T (M M^T)^{-1} c
        MMt = [[sum(M[i][k] * M[j][k] for k in range(cols)) for j in range(rows)] for i in range(rows)]
        w = gauss(MMt, rhs)
        z = [sum(M[i][k] * w[i] for i in range(rows)) for k in range(cols)]
    return np.array([float(x) for x in z])


def _from_roots(roots, gain=1.0):
    return [float(x) for x in (gain * np.poly(roots))[::-1]]


# A published test case (the Diophantine tests of Bewley's Numerical Renaissance codes):
# b with roots +-2, +-4, a with roots +-1, +-3, +-5; a right side of degree 6 (the 10x10
# minimal system) and of degree 11 (the 12x12 system of deg X = deg Y = 5, condition 1.1e6).
RENAISSANCE_B = _from_roots([-2, 2, -4, 4])
RENAISSANCE_A = _from_roots([-1, 1, -3, 3, -5, 5])


@pytest.mark.parametrize("f, degrees, shape", [
    (_from_roots([-1, -1, -3, -3, -5, -5]), None, (10, 10)),
    (_from_roots([-1, -1, -3, -3, -5, -5, -20, -20, -20, -20, -20]), (5, 5), (12, 12)),
])
def test_published_larger_system_is_solved_to_rounding(f, degrees, shape):
    a, b = RENAISSANCE_A, RENAISSANCE_B
    nx, ny = degrees or diophantine.minimal_degrees(a, b)
    M = diophantine.sylvester_array(a, b, nx, ny)
    assert M.shape == shape
    X, Y = diophantine.solve(a, b, f, degrees=degrees)
    assert all(isinstance(v, float) for v in X + Y)
    ref = _exact_reference(a, b, f, nx, ny)
    err = np.linalg.norm(np.array(X + Y) - ref) / np.linalg.norm(ref)
    assert err < 1e-12, err
    residual = np.polynomial.polynomial.polysub(
        np.polynomial.polynomial.polyadd(np.convolve(a, X), np.convolve(b, Y)), f)
    assert np.max(np.abs(residual)) < 1e-9 * np.max(np.abs(f))
    # The exact path gives the same numbers from the integers.
    Xe, Ye = diophantine.solve([int(v) for v in a], [int(v) for v in b], [int(v) for v in f],
                               degrees=degrees)
    np.testing.assert_allclose([float(v) for v in Xe + Ye], ref, rtol=1e-14)


# A published RST example whose Sylvester matrix is singular: a = (z-1)(z-0.513),
# b = 0.648(z+0.801)(z-1) share the root 1.
RST_A = [0.513, -1.513, 1.0]
RST_B = [-0.519048, -0.128952, 0.648]


def test_published_common_root_is_named_with_floats():
    with pytest.raises(NotCoprimeError, match=r"share the root q=1\b"):
        diophantine.solve(RST_A, RST_B, [1.0])


def test_published_common_root_is_named_with_rationals():
    from fractions import Fraction as F
    a, b = [F(str(v)) for v in RST_A], [F(str(v)) for v in RST_B]
    with pytest.raises(NotCoprimeError, match=r"share the root q=1\b.*divisor is q - 1"):
        diophantine.solve(a, b, [1])
    with pytest.raises(NotCoprimeError, match=r"share the root q=1\b"):
        diophantine.solve([sp.Rational(v) for v in a], [sp.Rational(v) for v in b], [1])


def test_common_factor_of_symbolic_polynomials_is_named():
    n1 = sp.Symbol("n1")
    with pytest.raises(NotCoprimeError, match=r"share the factor q - 1"):
        diophantine.solve([0, n1, -n1], [1, -1], [1])


def test_degree_error_does_not_recommend_the_degrees_used():
    with pytest.raises(DegreeError) as exc:
        diophantine.solve([0.0, 2.0, 1.0], [1.0, -1.0, 3.0], [1.0], degrees=(0, 0))
    assert "use the minimal degrees (1, 1)" in str(exc.value)
    with pytest.raises(DegreeError, match="right-hand side of degree 11 exceeds"):
        diophantine.solve(RENAISSANCE_A, RENAISSANCE_B, [1.0] * 12)


def test_ill_conditioned_float_system_raises_naming_the_condition_number():
    # Roots 1e-5 apart: solvable, but not to 1e-12.
    a, b = _from_roots([0.5, -0.3]), _from_roots([0.5 + 1e-5, 0.7])
    X, Y = diophantine.solve(a, b, [1.0])                      # within the default rtol
    ref = _exact_reference(a, b, [1.0], 1, 1)
    assert np.linalg.norm(np.array(X + Y) - ref) / np.linalg.norm(ref) < diophantine.RTOL
    with pytest.raises(NotCoprimeError, match=r"condition number [0-9.e+]+, so the solution's relative "
                                              r"error could reach .* > rtol = 1e-12.*1e-05 apart"):
        diophantine.solve(a, b, [1.0], rtol=1e-12)


def test_float_solve_does_not_import_sympy():
    import subprocess
    import sys
    code = ("import sys; from symdesign.symbolic import diophantine as d; "
            "d.solve([0.0, 2.0, 1.0], [1.0, -1.0], [1.0]); print('sympy' in sys.modules)")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "False"


# ------------------------------------------------------------- properties (hypothesis)

from hypothesis import assume, given  # noqa: E402
from hypothesis import strategies as st  # noqa: E402

_root = st.floats(-3.0, 3.0, allow_nan=False).map(lambda x: round(x, 3))


@st.composite
def _raised_system(draw):
    """A coprime pair (roots at least 0.05 apart), degrees raised by 0..3 (square or not)."""
    ra = draw(st.lists(_root, min_size=1, max_size=4))
    rb = draw(st.lists(_root.filter(lambda y: all(abs(y - x) >= 0.05 for x in ra)), min_size=1, max_size=4))
    gain = draw(st.floats(0.1, 10.0))
    a, b = _from_roots(ra), _from_roots(rb, gain)
    mx, my = diophantine.minimal_degrees(a, b)
    kx, ky = draw(st.integers(0, 3)), draw(st.integers(0, 3))
    nx, ny = mx + kx, my + ky
    rows = max(len(a) - 1 + nx, len(b) - 1 + ny) + 1
    if nx + ny + 2 < rows:                 # fewer unknowns than equations: no solution
        ny = rows - nx - 2
    c = draw(st.lists(st.floats(-5.0, 5.0), min_size=1, max_size=rows))
    return a, b, c, (nx, ny)


def _check_trusted_or_refused(a, b, c, degrees):
    """Either the exact solution to RTOL, or NotCoprimeError naming the condition number."""
    nx, ny = degrees
    try:
        X, Y = diophantine.solve(a, b, c, degrees=degrees)
    except NotCoprimeError as exc:
        assert any(w in str(exc) for w in ("condition number", "share the root", "not coprime")), exc
        return None
    ref = _exact_reference(a, b, c, nx, ny)
    err = np.linalg.norm(np.array(X + Y) - ref) / max(np.linalg.norm(ref), 1e-300)
    assert err <= diophantine.RTOL, err
    return err


@given(_raised_system())
def test_raised_degrees_are_exact_or_refused(system):
    _check_trusted_or_refused(*system)


def _separated(roots, others=()):
    """Whether the roots are at least 0.05 from each other and from ``others``."""
    pts = list(others)
    for x in roots:
        if any(abs(x - y) < 0.05 for y in pts):
            return False
        pts.append(x)
    return True


@given(st.lists(_root, min_size=1, max_size=3).filter(_separated), st.lists(_root, min_size=0, max_size=2),
       st.floats(-12.0, -1.0), st.integers(0, 2))
def test_near_common_roots_are_exact_or_refused(ra, rb, log_gap, raise_by):
    """b has a root within 10**log_gap of one of a's: the solve is trusted or refused, and
    refused with the root named when the roots are within ROOT_TOL."""
    assume(_separated(rb, ra))
    gap = 10.0 ** log_gap
    a, b = _from_roots(ra), _from_roots(rb + [ra[0] + gap])
    mx, my = diophantine.minimal_degrees(a, b)
    degrees = (mx + raise_by, my)
    if gap < diophantine.ROOT_TOL / 10:
        with pytest.raises(NotCoprimeError, match="share the root q="):
            diophantine.solve(a, b, [1.0], degrees=degrees)
    else:
        _check_trusted_or_refused(a, b, [1.0], degrees)


def test_random_raised_degree_systems_of_the_published_sizes():
    """240 random coprime pairs, raised-degree systems of 6x7 to 8x10: every answer is
    right to RTOL (none is refused: these are well separated)."""
    rng = np.random.default_rng(12)
    worst, shapes = 0.0, set()
    for _ in range(240):
        da, db = rng.integers(2, 5, size=2)
        while True:
            ra, rb = rng.uniform(-2, 2, da), rng.uniform(-2, 2, db)
            if np.min(np.abs(ra[:, None] - rb[None, :])) > 0.1:
                break
        a, b = _from_roots(ra), _from_roots(rb)
        k = int(rng.integers(1, 3))
        nx, ny = db - 1 + k, da - 1 + k
        shapes.add(diophantine.sylvester_array(a, b, nx, ny).shape)
        c = list(rng.normal(size=da + db + k))
        err = _check_trusted_or_refused(a, b, c, (nx, ny))
        assert err is not None
        worst = max(worst, err)
    assert {(6, 7), (8, 10)} <= shapes
    assert worst < 1e-10, worst
