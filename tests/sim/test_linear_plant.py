"""The numeric plant of a description: x' = A x + B u + E f + G d."""

import numpy as np
import pytest

from symdesign.config import config_from_dict
from symdesign.errors import ConfigError
from symdesign.sim.linear_plant import linear_plant

TWO_MASS = {"J": 0.5, "Fc": 0.3, "Fv": 0.1, "structure": "two_mass", "J_l": 1.5, "k": 40.0,
            "c": 0.2, "Fv_l": 0.05}


def plant_of(values, loop="position"):
    return config_from_dict({"plant": values, "design": {"loop": loop}}).plant


def test_two_mass_matrices_are_its_equations():
    lp = linear_plant(plant_of(TWO_MASS))
    J, Fv, Jl, k, c, Fvl = 0.5, 0.1, 1.5, 40.0, 0.2, 0.05
    A = np.array([[0, 1, 0, 0],
                  [-k / J, -(c + Fv) / J, k / J, c / J],
                  [0, 0, 0, 1],
                  [k / Jl, c / Jl, -k / Jl, -(c + Fvl) / Jl]])
    assert lp.states == ("q", "v", "q_l", "v_l") and lp.sites == ("v",) and lp.Fc == 0.3
    np.testing.assert_allclose(lp.A, A, rtol=1e-15)
    np.testing.assert_allclose(lp.B, [0, 1 / J, 0, 0], rtol=1e-15)
    np.testing.assert_allclose(lp.E[:, 0], [0, -1 / J, 0, 0], rtol=1e-15)
    np.testing.assert_allclose(lp.G, [0, 1 / J, 0, 0], rtol=1e-15)   # opposite to friction(v)
    # Made once per description and numbers.
    assert linear_plant(plant_of(TWO_MASS)) is lp
    assert linear_plant(plant_of({**TWO_MASS, "k": 41.0})) is not lp


def test_two_friction_sites_and_the_current_loop():
    two_sites = {"J": 1.0, "Fc": 0.2, "Fv": 0.0, "states": ["q", "v", "x", "w"], "input": "u",
                 "outputs": ["q"], "m": 2.0, "kk": 3.0,
                 "equations": ["diff(q, t) = v", "diff(x, t) = w",
                               "J*diff(q, t, 2) = u - kk*(q - x) - friction(v)",
                               "m*diff(x, t, 2) = kk*(q - x) - friction(w)"]}
    lp = linear_plant(plant_of(two_sites))
    assert lp.sites == ("v", "w")
    np.testing.assert_allclose(lp.E, [[0, 0], [-1, 0], [0, 0], [0, -0.5]])
    cur = {"J": 0.01, "Fc": 0.1, "Fv": 0.0, "structure": "rigid_current", "L": 0.001, "R": 1.0,
           "Kt": 0.05, "Ke": 0.05}
    lp = linear_plant(plant_of(cur))
    assert lp.states == ("q", "v", "i") and lp.input == "V"
    np.testing.assert_allclose(lp.B, [0, 0, 1000.0])
    np.testing.assert_allclose(lp.A[2], [0, -50.0, -1000.0])


@pytest.mark.parametrize(("equation", "words"), [
    ("J*diff(q, t, 2) = u - Fv*v - kk*sin(q) - friction(v)", "not linear in the states"),
    ("J*diff(q, t, 2) = u*v - Fv*v - kk*q - friction(v)", "not linear in the states"),
    ("J*diff(q, t, 2) = u - Fv*v - kk*q + friction(v)", "must be positive so that the friction opposes"),
])
def test_a_plant_the_exact_simulator_cannot_run_is_refused(equation, words):
    plant = plant_of({"J": 1.0, "Fc": 0.1, "Fv": 0.01, "kk": 4.0, "states": ["q", "v"], "input": "u",
                      "outputs": ["q"], "equations": ["diff(q, t) = v", equation]})
    with pytest.raises(ConfigError, match=words) as info:
        linear_plant(plant)
    assert "\n" not in str(info.value)
