"""The deadbeat Diophantine equations as a straight-line program, against exact solutions."""

from __future__ import annotations

import functools
import math
import random
from fractions import Fraction

import mpmath
import numpy as np
import pytest
import sympy as sp
from hypothesis import assume, given, settings
from hypothesis import strategies as st
from sympy.printing.pycode import PythonCodePrinter

from symdesign.errors import DegreeError
from symdesign.symbolic import deadbeat, diophantine
from symdesign.symbolic.deadbeat_program import deadbeat_program

EPS = float(np.finfo(float).eps)
EXAMPLES = max(5, int(settings.default.max_examples * 0.1))


def _sym(name: str) -> sp.Symbol:
    return sp.Symbol(name, real=True)


@functools.cache
def program(n: int, m: int, tracking=None, feedback=None):
    """The program compiled to one plain-arithmetic Python function of ``(Np, Dp, Dr)``
    (ascending lists) returning ``(N1, Q1, N2, Dc, resultants)``: it runs on floats,
    ``Fraction`` and ``mpmath.mpf`` alike (the program's only constants are integers)."""
    defs, N1, Q1, N2, Dc, res = deadbeat_program(n, m, tracking_degrees=tracking, feedback_degrees=feedback)
    printer = PythonCodePrinter()
    lines = ["def f(Np, Dp, Dr):"]
    lines += [f"    Np_{k} = Np[{k}]" for k in range(1, n + 1)]
    lines += [f"    Dp_{k} = Dp[{k}]" for k in range(1, n + 1)]
    lines += [f"    Dr_{k} = Dr[{k}]" for k in range(1, m + 1)]
    lines += [f"    {s.name} = {printer.doprint(e)}" for s, e in defs.items]
    out = ", ".join("[" + ", ".join(printer.doprint(c) for c in p) + "]" for p in (N1, Q1, N2, Dc))
    lines.append(f"    return {out}, ({printer.doprint(res['tracking'])}, {printer.doprint(res['feedback'])})")
    scope: dict = {}
    exec("\n".join(lines), scope)  # noqa: S102 - the test's own generated code
    for s, e in defs.items:
        assert all(isinstance(a, sp.Integer) for a in e.atoms(sp.Number)), (s, e)
    return scope["f"]


@functools.cache
def expanded(n: int, m: int):
    """deadbeat_polynomials (n <= 3) lambdified over (Np_1.., Dp_1.., Dr_1..)."""
    syms = ([_sym(f"Np_{k}") for k in range(1, n + 1)] + [_sym(f"Dp_{k}") for k in range(1, n + 1)]
            + [_sym(f"Dr_{k}") for k in range(1, m + 1)])
    polys = deadbeat.deadbeat_polynomials(n, m)
    return sp.lambdify(syms, [c for p in polys for c in p], "math")


def exact_solution(a, b, degrees=None):
    """The exact rational solution of the Sylvester system (sympy Rational solve)."""
    X, Y = diophantine.solve([sp.Rational(v) for v in a], [sp.Rational(v) for v in b], [1], degrees=degrees)
    return [Fraction(int(v.p), int(v.q)) for v in X + Y]


def poly_mul(a, b):
    out = [0] * (len(a) + len(b) - 1)
    for i, ai in enumerate(a):
        for j, bj in enumerate(b):
            out[i + j] += ai * bj
    return out


def residual(a, x, b, y):
    """Coefficients of ``a x + b y - 1``."""
    ax, by = poly_mul(a, x), poly_mul(b, y)
    r = [0] * max(len(ax), len(by))
    for i, v in enumerate(ax):
        r[i] += v
    for i, v in enumerate(by):
        r[i] += v
    r[0] -= 1
    return r


def coprime(a, b) -> bool:
    q = sp.Symbol("q")
    pa = sp.Poly([sp.Rational(v) for v in reversed(a)], q)
    pb = sp.Poly([sp.Rational(v) for v in reversed(b)], q)
    return sp.gcd(pa, pb).degree() == 0


def sylvester_det(a, b):
    M = diophantine.sylvester([sp.Rational(v) for v in a], [sp.Rational(v) for v in b],
                              len(b) - 2, len(a) - 2)
    return Fraction(str(M.det()))


fractions = st.builds(Fraction, st.integers(-30, 30), st.integers(1, 12))
nonzero = fractions.filter(bool)


@st.composite
def plants(draw, max_n=6):
    n = draw(st.integers(1, max_n))
    m = draw(st.integers(1, 2))
    Np = [Fraction(0)] + [draw(fractions) for _ in range(n - 1)] + [draw(nonzero)]
    Dp = [Fraction(1)] + [draw(fractions) for _ in range(n - 1)] + [draw(nonzero)]
    Dr = [Fraction(1)] + [draw(fractions) for _ in range(m - 1)] + [draw(nonzero)]
    assume(coprime(Np, Dp) and coprime(Np, Dr))
    return n, m, Np, Dp, Dr


@st.composite
def loops(draw):
    """A designed loop's pairs: ``Dp`` stable (its roots in ``q`` outside the unit disk,
    real or complex pairs), ``Dr`` a step, a ramp or a sine (roots on the unit circle),
    ``Np`` any."""
    n = draw(st.integers(1, 6))
    radius = st.builds(Fraction, st.integers(0, 95), st.just(100))        # 1/|root| < 1
    cosine = st.builds(Fraction, st.integers(-100, 100), st.just(100))
    Dp = [Fraction(1)]
    while len(Dp) - 1 < n:
        rho, c = draw(radius), draw(cosine)
        pair = len(Dp) + 1 <= n and draw(st.booleans())
        Dp = poly_mul(Dp, [1, -2 * rho * c, rho * rho] if pair else [1, -rho if draw(st.booleans()) else rho])
    Dr = draw(st.sampled_from([[Fraction(1), Fraction(-1)], [Fraction(1), Fraction(-2), Fraction(1)]])
              | cosine.map(lambda c: [Fraction(1), -2 * c, Fraction(1)]))
    Np = [Fraction(0)] + [draw(fractions) for _ in range(n - 1)] + [draw(nonzero)]
    assume(Dp[-1] != 0 and coprime(Np, Dp) and coprime(Np, Dr))
    return n, len(Dr) - 1, Np, Dp, Dr


def split(z, nx):
    return z[: nx + 1], z[nx + 1:]


def relerr(got, want) -> float:
    scale = max(abs(float(w)) for w in want)
    return max(abs(float(g) - float(w)) for g, w in zip(got, want, strict=True)) / scale


def cond(a, b, degrees=None):
    nx, ny = degrees if degrees is not None else diophantine.minimal_degrees(a, b)
    return float(np.linalg.cond(diophantine.sylvester_array([float(v) for v in a], [float(v) for v in b], nx, ny)))


# ------------------------------------------------------------------- exact identities

@settings(max_examples=EXAMPLES, deadline=None)
@given(plants())
def test_exact_values_are_the_sylvester_solution(plant):
    n, m, Np, Dp, Dr = plant
    N1, Q1, N2, Dc, (rt, rf) = program(n, m)(Np, Dp, Dr)
    assert N1 + Q1 == exact_solution(Np, Dr)
    assert N2 + Dc == exact_solution(Np, Dp)
    assert not any(residual(Np, N1, Dr, Q1)) and not any(residual(Np, N2, Dp, Dc))
    assert (rt, rf) == (sylvester_det(Np, Dr), sylvester_det(Np, Dp))


@settings(max_examples=EXAMPLES, deadline=None)
@given(loops())
def test_float_values_match_the_exact_solution(plant):
    n, m, Np, Dp, Dr = plant
    f = [list(map(float, p)) for p in (Np, Dp, Dr)]
    N1, Q1, N2, Dc, _ = program(n, m)(*f)
    for got, a, b in ((N1 + Q1, Np, Dr), (N2 + Dc, Np, Dp)):
        # 1e-13 for a well-conditioned pair; a badly conditioned one as it allows.
        assert relerr(got, exact_solution(a, b)) <= max(1e-13, 100 * EPS * cond(a, b))
        # The identity's residual polynomial is at the level of rounding (backward error).
        x, y = split(got, len(b) - 2)
        scale = max(map(abs, a + b)) * max(map(abs, got)) * len(got)
        assert max(map(abs, residual([float(v) for v in a], x, [float(v) for v in b], y))) <= 1e-13 * scale


@pytest.mark.parametrize("n", [1, 2, 3, 4, 5, 6])
@pytest.mark.parametrize("m", [1, 2])
def test_every_order_exactly_and_in_floats(n, m):
    # Every (n, deg Dr) the described plants need, on seeded loops: Dp stable (roots of
    # modulus 1.1 .. 4 in q), Dr a step or a ramp, Np random.
    rng = random.Random(1000 * n + m)
    checked = 0
    for _ in range(2):
        Dp = [Fraction(1)]
        for _ in range(n):
            Dp = poly_mul(Dp, [1, -Fraction(rng.choice([-1, 1]) * rng.randint(25, 90), 100)])
        Np = [Fraction(0)] + [Fraction(rng.randint(-40, 40), rng.randint(1, 9)) for _ in range(n - 1)]
        Np.append(Fraction(rng.choice([-1, 1]) * rng.randint(1, 40), rng.randint(1, 9)))
        Dr = [Fraction(1), Fraction(-1)] if m == 1 else [Fraction(1), Fraction(-2), Fraction(1)]
        if not (coprime(Np, Dp) and coprime(Np, Dr)):
            continue
        N1, Q1, N2, Dc, (rt, rf) = program(n, m)(Np, Dp, Dr)
        assert N1 + Q1 == exact_solution(Np, Dr) and N2 + Dc == exact_solution(Np, Dp)
        assert (rt, rf) == (sylvester_det(Np, Dr), sylvester_det(Np, Dp))
        got = program(n, m)(*[list(map(float, p)) for p in (Np, Dp, Dr)])
        assert relerr(got[0] + got[1], N1 + Q1) <= max(1e-13, 100 * EPS * cond(Np, Dr))
        assert relerr(got[2] + got[3], N2 + Dc) <= max(1e-13, 100 * EPS * cond(Np, Dp))
        checked += 1
    assert checked


@pytest.mark.parametrize("n", [1, 2, 3])
@pytest.mark.parametrize("m", [1, 2])
def test_equals_the_expanded_closed_form(n, m):
    rng = random.Random(100 * n + m)
    f, g = program(n, m), expanded(n, m)
    for _ in range(20):
        Np = [0.0] + [rng.uniform(-2, 2) for _ in range(n)]
        Dp = [1.0] + [rng.uniform(-1, 1) for _ in range(n)]
        Dr = [1.0] + [rng.uniform(-2, 2) for _ in range(m)]
        got = [c for p in f(Np, Dp, Dr)[:4] for c in p]
        want = g(*Np[1:], *Dp[1:], *Dr[1:])
        np.testing.assert_allclose(got, want, rtol=1e-12, atol=1e-12 * max(map(abs, want)))


@pytest.mark.parametrize("n, m", [(1, 1), (2, 2), (3, 1)])
def test_resultants_are_the_symbolic_sylvester_determinants(n, m):
    defs, *_, res = deadbeat_program(n, m)
    want = deadbeat.resultants(n, m)
    for key in ("tracking", "feedback"):
        assert sp.expand(defs.expand(res[key]) - want[key]) == 0


def test_only_divisions_are_by_the_resultants():
    # The one divisor of each equation is its resultant (and, above the minimal degrees,
    # the positive Gram determinant): no pivot that can vanish for a coprime pair.
    defs, N1, Q1, N2, Dc, res = deadbeat_program(6, 2, tracking_degrees=(3, 6))
    divisors = {p.base for _, e in defs.items for p in e.atoms(sp.Pow) if p.exp < 0}
    assert divisors == {_sym("dbt_R"), _sym("dbf_R"), _sym("dbt_detW")}
    assert {res["tracking"], res["feedback"]} == {_sym("dbt_R"), _sym("dbf_R")}
    for c in N1 + Q1 + N2 + Dc:
        assert not any(p.exp < 0 for p in sp.sympify(c).atoms(sp.Pow))


# ------------------------------------------------------------- near a common root

@pytest.mark.parametrize("n, m, delta", [(3, 1, 1e-6), (5, 2, 1e-6), (6, 1, 1e-7), (6, 2, 1e-6)])
def test_near_common_roots_as_accurate_as_the_conditioning_allows(n, m, delta):
    rng = random.Random(n * 10 + m)
    mpmath.mp.dps = 50
    try:
        # Dp has the root 1.5, Np the root 1.5 (1 + delta): nearly a common root.
        rp = [1.5] + [rng.choice([-1, 1]) * rng.uniform(1.2, 3) for _ in range(n - 1)]
        rn = [1.5 * (1 + delta)] + [rng.uniform(-3, 3) for _ in range(n - 2)]
        Dp = [1.0]
        for r in rp:
            Dp = poly_mul(Dp, [1.0, -1.0 / r])
        Np = [0.0, 0.7]
        for r in rn:
            Np = poly_mul(Np, [1.0, -1.0 / r])
        Dr = [1.0, -1.0] if m == 1 else [1.0, -2 * math.cos(0.02), 1.0]
        mp = [[mpmath.mpf(v) for v in p] for p in (Np, Dp, Dr)]
        ref = program(n, m)(*mp)
        # The reference is the Sylvester system at 50 digits on the same (float) data.
        for (a, b), got_x, got_y in (((mp[0], mp[2]), ref[0], ref[1]), ((mp[0], mp[1]), ref[2], ref[3])):
            M = mpmath.matrix(diophantine.sylvester_array([float(v) for v in a], [float(v) for v in b],
                                                          len(b) - 2, len(a) - 2).tolist())
            rhs = mpmath.matrix([1] + [0] * (M.rows - 1))
            z = mpmath.lu_solve(M, rhs)
            assert max(abs(g - w) for g, w in zip(got_x + got_y, z, strict=True)) <= mpmath.mpf(10) ** -35 * max(
                abs(w) for w in z)
        got = program(n, m)(Np, Dp, Dr)
        c = cond(Np, Dp)
        assert c > 1e4                  # the feedback pair is badly conditioned indeed
        err = relerr(got[2] + got[3], ref[2] + ref[3])
        assert err <= 100 * EPS * c, (err, c)
        assert relerr(got[0] + got[1], ref[0] + ref[1]) <= max(1e-13, 100 * EPS * cond(Np, Dr))
    finally:
        mpmath.mp.dps = 15


def test_an_unstable_b_still_converges():
    # Dp with a root at q = -0.045 (a pole at z = -22): its series 1/Dp grows like 22^k,
    # so each refinement step gains about three digits instead of the full precision.
    Np = [Fraction(v) for v in (0, 0, 1, 0, 1, 1)]
    Dp = [Fraction(v) for v in (1, 22, 0, 0, 0, 1)]
    Dr = [Fraction(1), Fraction(1)]
    got = program(5, 1)(*[list(map(float, p)) for p in (Np, Dp, Dr)])
    assert relerr(got[2] + got[3], exact_solution(Np, Dp)) < 1e-7


# ------------------------------------------------------------------- degrees

@settings(max_examples=EXAMPLES, deadline=None)
@given(plants(max_n=4), st.integers(0, 2), st.integers(0, 2))
def test_higher_degrees_give_the_minimum_norm_solution(plant, ex, ey):
    n, m, Np, Dp, Dr = plant
    mx, my = diophantine.minimal_degrees(Np, Dr)
    tracking = (mx + ex, my + ey)
    feedback = (n - 1 + ey, n - 1 + ex)
    N1, Q1, N2, Dc, _ = program(n, m, tracking, feedback)(Np, Dp, Dr)
    assert N1 + Q1 == exact_solution(Np, Dr, tracking)
    assert N2 + Dc == exact_solution(Np, Dp, feedback)
    assert (len(N1), len(Q1), len(N2), len(Dc)) == (tracking[0] + 1, tracking[1] + 1, feedback[0] + 1,
                                                   feedback[1] + 1)


@pytest.mark.parametrize("degrees", [(0, 0), (0, 1), (5, 0), (-1, 2), (0, 5)])
def test_degrees_without_solution_raise_as_the_solver(degrees):
    Np = deadbeat.coefficient_symbols("Np", 2)
    Dr = deadbeat.coefficient_symbols("Dr", 2, monic=True)
    with pytest.raises(DegreeError) as want:
        diophantine.solve(Np, Dr, [1], degrees=degrees)
    with pytest.raises(DegreeError) as got:
        deadbeat_program(2, 2, tracking_degrees=degrees)
    assert str(got.value) == str(want.value)
    with pytest.raises(DegreeError, match="no solution|non-negative"):
        deadbeat_program(2, 1, feedback_degrees=degrees)


@pytest.mark.parametrize("n, m", [(0, 1), (2, 0), (1.5, 1), (True, 1)])
def test_bad_orders_are_named(n, m):
    with pytest.raises(DegreeError, match=r"must be an integer of at least 1"):
        deadbeat_program(n, m)


def test_deterministic():
    a, b = deadbeat_program(5, 2), deadbeat_program(5, 2)
    assert a[0].items == b[0].items and a[1:] == b[1:]
