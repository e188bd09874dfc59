"""The symbolic LuGre model: linearization against numerical Jacobians, and its design."""

import control
import numpy as np
import pytest
import sympy as sp
from scipy.integrate import solve_ivp

from symdesign.config import config_from_dict
from symdesign.errors import ParameterError
from symdesign.sim.friction_laws import lugre_bristle_rate
from symdesign.symbolic.plants.lugre import (
    LUGRE_SYMBOLS,
    design_position_loop,
    linearize_lugre,
    lugre_controllability,
    lugre_dynamics,
    lugre_observability,
    position_loop_gains,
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


def lugre_cfg(method="settling", **plant):
    p = {"J": 0.0023, "Fc": 0.28, "Fv": 0.0176, "model": "lugre", "Fs": 0.35, "vs": 0.01,
         "sigma0": 1e5, "sigma1": 30.0} | plant
    return config_from_dict({"plant": p, "design": {"loop": "position", "method": method}})


@pytest.mark.parametrize("method", ["settling", "itae"])
@pytest.mark.parametrize("sigma0", [1e3, 1e5])
def test_position_loop_design_matches_acker_and_the_target(method, sigma0):
    d = design_position_loop(lugre_cfg(method, sigma0=sigma0))
    np.testing.assert_allclose(np.poly(d.closed_loop()), d.target, rtol=1e-9)
    poles = np.roots(d.target)
    # acker's rank test needs a balanced model: time in units of 1/w, v in w, xi in 1/w.
    w = abs(poles).max()
    T = np.diag([1.0, w, 1.0 / w])
    Ti = np.linalg.inv(T)
    k_scaled = np.asarray(control.acker(Ti @ d.A @ T / w, Ti @ d.B / w, poles / w)).ravel()
    k = k_scaled @ Ti
    np.testing.assert_allclose([d.K2, d.K1, -d.Ki], k, rtol=1e-8)


def test_position_loop_gains_are_closed_forms():
    c0, c1, c2 = sp.symbols("c0 c1 c2")
    g = position_loop_gains(s**3 + c2 * s**2 + c1 * s + c0)
    J, Fv, sigma0, sigma1 = (LUGRE_SYMBOLS[k] for k in ("J", "Fv", "sigma0", "sigma1"))
    assert sp.simplify(g["K1"] - (J * c2 - Fv - sigma1)) == 0
    assert sp.simplify(g["K2"] - (J * c1 - sigma0)) == 0
    assert sp.simplify(g["Ki"] - J * c0) == 0


def test_design_needs_a_lugre_plant():
    cfg = config_from_dict({"plant": {"J": 0.0023, "Fc": 0.28, "Fv": 0.0176},
                            "design": {"loop": "position"}})
    with pytest.raises(ParameterError, match="plant.model = 'coulomb'"):
        design_position_loop(cfg)


def test_design_on_the_nonlinear_plant_in_presliding_follows_the_linear_loop():
    """A small step keeps the bristles in presliding: the nonlinear LuGre loop follows the
    linear design, with an error that shrinks in proportion to the step."""
    cfg = lugre_cfg()
    p = cfg.plant
    d = design_position_loop(cfg)
    pars = {"J": p.J, "Fc": p.Fc, "Fv": p.Fv, "Fs": p.Fs, "vs": p.vs, "sigma0": p.sigma0,
            "sigma1": p.sigma1}
    f = numeric_rhs(pars)
    t = np.linspace(0, 0.03, 301)
    lin = control.ss(d.closed_loop(), np.array([[0.0], [0.0], [1.0]]), np.eye(3), 0)
    base = control.forced_response(lin, t, np.ones_like(t)).states[0]

    def error(r):
        def rhs(_, x):
            q, v, z, xi = x
            u = -d.K2 * q - d.K1 * v + d.Ki * xi          # q measured; q = z to first order
            return [*f(np.array([q, v, z]), u), r - q]
        sol = solve_ivp(rhs, (0, t[-1]), np.zeros(4), t_eval=t, method="Radau",
                        rtol=1e-10, atol=1e-16)
        return float(np.max(np.abs(sol.y[0] / r - base)))

    # Measured: 1.16 at r = 1e-7 (the loop cancels most of the bristle stiffness, K2 ~
    # -0.97 sigma0, so it is very sensitive to the nonlinearity), 3.0e-2 at 1e-8, 2.8e-3
    # at 1e-9, 2.8e-4 at 1e-10.
    small, smaller = error(1e-9), error(1e-10)
    assert small < 1e-2 and 5 < small / smaller < 20, (small, smaller)
