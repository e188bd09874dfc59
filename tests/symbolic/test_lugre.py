"""The symbolic LuGre model: linearization against numerical Jacobians.

The LuGre design (the design model ``friction = "lugre"``: its gains, closed loop and
the nonlinear plant in presliding) is tested in tests/designs/test_lugre_design.py.
"""

import numpy as np
import pytest
import sympy as sp

from symdesign.sim.friction_laws import FrictionLaw, lugre_bristle_rate
from symdesign.symbolic.plants.lugre import (
    LUGRE_SYMBOLS,
    linearize_lugre,
    lugre_controllability,
    lugre_dynamics,
    lugre_observability,
    velocity_loop_polynomial,
)
from symdesign.symbolic.symbols import s


def random_plant(rng):
    Fc = rng.uniform(0.05, 1.0)
    return {"J": rng.uniform(1e-4, 1e-1), "Fc": Fc, "Fv": rng.uniform(0.0, 0.5),
            "Fs": Fc * rng.uniform(1.0, 2.0), "vs": rng.uniform(1e-3, 0.1),
            "sigma0": 10 ** rng.uniform(2, 6), "sigma1": rng.uniform(0.0, 50.0)}


def numeric_rhs(p):
    """The LuGre plant's x' = f(x, u), x = (q, v, z), written independently of SymPy."""
    def f(x, u):
        q, v, z = x
        zdot = lugre_bristle_rate(v, z, Fc=p["Fc"], Fs=p["Fs"], vs=p["vs"], sigma0=p["sigma0"])
        friction = p["sigma0"] * z + p["sigma1"] * zdot + p["Fv"] * v
        return np.array([v, (u - friction) / p["J"], zdot])
    return f


def finite_difference(f, x, u, *, h, one_sided=False):
    """df/dx and df/du by central (or forward) differences, step h_i relative to scale."""
    n = len(x)
    A = np.zeros((n, n))
    for i in range(n):
        e = np.zeros(n)
        e[i] = h[i]
        if one_sided:
            A[:, i] = (f(x + e, u) - f(x, u)) / h[i]
        else:
            A[:, i] = (f(x + e, u) - f(x - e, u)) / (2 * h[i])
    hu = h[-1]
    B = (f(x, u + hu) - f(x, u - hu)) / (2 * hu)
    return A, B


def numbers(expr, p):
    return np.array(expr.subs({LUGRE_SYMBOLS[k]: v for k, v in p.items()}).evalf(), dtype=float)


@pytest.mark.parametrize("one_sided", [False, True])
def test_linearization_at_rest_matches_a_numerical_jacobian(one_sided):
    rng = np.random.default_rng(7)
    lm = linearize_lugre("position")
    for _ in range(10):
        p = random_plant(rng)
        f = numeric_rhs(p)
        # Steps on the scale of each state: z ~ Fc/sigma0 (the presliding range).
        zscale = p["Fc"] / p["sigma0"]
        h = np.array([1e-6, 1e-6 * p["vs"], 1e-6 * zscale, 1e-6 * p["Fc"]])
        A_fd, B_fd = finite_difference(f, np.zeros(3), 0.0, h=h, one_sided=one_sided)
        A, B = numbers(lm.A, p), numbers(lm.B, p).ravel()
        scale = np.abs(A).max()
        # One-sided: the |v| z term's error is O(h) relative; central: O(h^2).
        tol = 1e-5 if one_sided else 1e-7
        np.testing.assert_allclose(A_fd, A, atol=tol * scale, rtol=tol)
        np.testing.assert_allclose(B_fd, B, rtol=1e-7)


def test_jacobian_away_from_the_kink_matches_finite_differences():
    rng = np.random.default_rng(11)
    dyn = lugre_dynamics()
    A_sym, B_sym = dyn.jacobian()
    for _ in range(10):
        p = random_plant(rng)
        f = numeric_rhs(p)
        x = np.array([rng.normal(), rng.choice([-1, 1]) * p["vs"] * rng.uniform(0.2, 3.0),
                      rng.uniform(-1, 1) * p["Fc"] / p["sigma0"]])
        u = rng.normal()
        at = {dyn.x[0]: x[0], dyn.x[1]: x[1], dyn.x[2]: x[2], dyn.u: u}
        A = numbers(A_sym.subs(at), p)
        B = numbers(B_sym.subs(at), p).ravel()
        h = np.array([1e-6, 1e-6 * p["vs"], 1e-6 * p["Fc"] / p["sigma0"], 1e-6])
        A_fd, B_fd = finite_difference(f, x, u, h=h)
        np.testing.assert_allclose(A_fd, A, rtol=1e-6, atol=1e-8 * np.abs(A).max())
        np.testing.assert_allclose(B_fd, B, rtol=1e-7)


def test_linearization_is_the_presliding_spring_damper():
    lm = linearize_lugre("velocity")
    J, Fv, sigma0, sigma1 = (LUGRE_SYMBOLS[k] for k in ("J", "Fv", "sigma0", "sigma1"))
    assert lm.A == sp.Matrix([[0, 1, 0], [0, -(Fv + sigma1) / J, -sigma0 / J], [0, 1, 0]])
    assert lm.B == sp.Matrix([0, 1 / J, 0]) and lm.C == sp.Matrix([[0, 1, 0]])
    assert not lm.A.free_symbols & {LUGRE_SYMBOLS["Fc"], LUGRE_SYMBOLS["Fs"], LUGRE_SYMBOLS["vs"]}


def test_controllability_and_observability():
    # (q, v, z): q - z is constant to first order.
    assert lugre_controllability("position", minimal=False).rank == 2
    assert lugre_controllability("position").condition == sp.true
    assert lugre_observability("position").condition == sp.true
    obs_v = lugre_observability("velocity")
    assert obs_v.determinant != 0 and obs_v.determinant.free_symbols == {LUGRE_SYMBOLS["sigma0"],
                                                                         LUGRE_SYMBOLS["J"]}


def test_velocity_loop_with_integral_keeps_a_pole_at_zero():
    poly = sp.Poly(velocity_loop_polynomial(), s)
    assert poly.degree() == 3 and poly.coeff_monomial(1) == 0     # s divides it, for any gain



def test_the_simulators_lugre_law_is_the_symbolic_one():
    """sim.friction_laws.FrictionLaw (what the ODE simulator integrates) states the same
    bristle rate and friction force as symbolic/plants/friction.py, and its partial
    derivatives are the symbolic ones off the kink."""
    rng = np.random.default_rng(13)
    dyn = lugre_dynamics()
    q, v, z = dyn.x
    rate_sym = dyn.f[2]
    for _ in range(10):
        p = random_plant(rng)
        law = FrictionLaw(name="lugre", **{k: p[k] for k in ("Fc", "Fv", "Fs", "vs", "sigma0", "sigma1")})
        vv = rng.choice([-1, 1]) * p["vs"] * rng.uniform(0.2, 3.0)
        zz = rng.uniform(-1, 1) * p["Fc"] / p["sigma0"]
        at = {v: vv, z: zz} | {LUGRE_SYMBOLS[k]: x for k, x in p.items()}
        assert law.state_rate(vv, zz) == pytest.approx(float(rate_sym.subs(at)), rel=1e-12, abs=1e-15)
        assert law.force(vv, zz) == pytest.approx(float(dyn.friction.subs(at)), rel=1e-12, abs=1e-15)
        want = [float(sp.diff(e, x).subs(at)) for e in (rate_sym, dyn.friction) for x in (v, z)]
        dr_dv, dr_dx, dF_dv, dF_dx = law.partials(vv, zz)
        np.testing.assert_allclose([dr_dv, dr_dx, dF_dv, dF_dx], want, rtol=1e-10)
