"""The one description of the inner loop: the symbolic closed loop, the generated code
and the numeric rows all state the same law."""

import math

import numpy as np
import pytest
import sympy as sp

from symdesign.config import load_config
from symdesign.designs.evaluate import design
from symdesign.designs.inner_loop import InnerLoop, saturate
from symdesign.sim.loader import generated_controller
from symdesign.symbolic.loops import closed_loop_matrices
from symdesign.symbolic.statespace import linearize
from symdesign.symbolic.symbols import Fc, Fv, J, Pp, Pv, lam

EX = "examples"


@pytest.mark.parametrize("loop", ["velocity", "position"])
@pytest.mark.parametrize("friction", ["omit", "tanh"])
def test_rows_agree_with_the_symbolic_closed_loop(loop, friction):
    """InnerLoop.closed_loop on the design model is symbolic/loops.py's Acl, Bcl."""
    rng = np.random.default_rng(3)
    lm = linearize(loop, friction)
    K = sp.symbols(f"k0:{lm.order}")
    Acl, Bcl, _ = closed_loop_matrices(lm, list(K))
    for _ in range(5):
        vals = {J: rng.uniform(1e-3, 1.0), Fv: rng.uniform(0.0, 0.5), Fc: rng.uniform(0.0, 1.0),
                lam: rng.uniform(0.5, 5.0), Pv: rng.uniform(1.0, 100.0), Pp: rng.uniform(1.0, 2000.0)}
        k = [rng.uniform(-2.0, 2.0) for _ in K]
        vals.update(dict(zip(K, k)))
        A_sym = np.array(Acl.subs(vals).evalf(), dtype=float)
        B_sym = np.array(Bcl.subs(vals).evalf(), dtype=float).ravel()
        damping = vals[Fv] + (vals[Fc] * vals[lam] if friction == "tanh" else 0.0)
        # The symbolic state order is (v, w) / (q, v, w) with K in the model's state order.
        gains = tuple(k) if loop == "velocity" else (k[1], k[0])       # (K1 on v, K2 on q)
        il = InnerLoop(loop=loop, K=gains, Pv=vals[Pv], Pp=vals[Pp] if loop == "position" else None)
        A, B, _, _ = il.closed_loop(vals[J], damping)
        np.testing.assert_allclose(A, A_sym, rtol=1e-12, atol=1e-12)
        np.testing.assert_allclose(B, B_sym, rtol=1e-12, atol=1e-12)


@pytest.mark.parametrize("config, sets", [
    ("velocity_settling.toml", ["limits.u_max=0.5"]),
    ("position_settling.toml", ["limits.u_max=2.0"]),
    ("position_settling.toml", []),
])
def test_generated_inner_step_is_the_described_digital_law(config, sets):
    """The printed inner_step computes velocity_demand, force, saturate and the
    forward-Euler increment of InnerLoop, sample by sample."""
    cfg = load_config(f"{EX}/{config}", sets)
    d = design(cfg)
    law = InnerLoop.of(d)
    ctl = generated_controller(cfg, design=d)
    rng = np.random.default_rng(5)
    w = 0.0
    for _ in range(300):
        c, q, v = rng.normal(scale=2.0, size=3)
        rv = law.velocity_demand(c, q)
        u, integrate = saturate(law.force(w, q, v), rv - v, law.u_max)
        if integrate:
            w += law.integrator_increment(rv, v)
        got = ctl.inner_step(c, q, v)
        assert math.isclose(got, u, rel_tol=1e-13, abs_tol=1e-13)
        assert math.isclose(ctl._w, w, rel_tol=1e-13, abs_tol=1e-13)


def test_the_inner_loop_checks_its_gains():
    with pytest.raises(ValueError, match="2 state-feedback gains"):
        InnerLoop(loop="position", K=(1.0,), Pv=1.0, Pp=1.0)
    with pytest.raises(ValueError, match="not one of"):
        InnerLoop(loop="torque", K=(1.0,), Pv=1.0)
