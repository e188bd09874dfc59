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
