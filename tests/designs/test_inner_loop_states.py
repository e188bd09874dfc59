"""The inner loop over named states (a described plant's): ``u* = w - sum_i K_i x_i``."""

from __future__ import annotations

import pytest
import sympy as sp

from symdesign.designs.inner_loop import InnerLoop


def test_state_force_is_the_rigid_force_for_the_rigid_axis():
    """Over the rigid axis's own states, state_force is force, as SymPy expressions
    (so the printed code of the rigid axis is the same whichever is printed)."""
    w, q, v, K1, K2 = sp.symbols("w q v K1 K2")
    for loop, K in (("velocity", (K1,)), ("position", (K1, K2))):
        law = InnerLoop(loop=loop, K=K, Pv=1.0, Pp=2.0 if loop == "position" else None)
        assert law.state_force(w, {"q": q, "v": v}) == law.force(w, q, v)


def test_state_force_pairs_each_gain_with_its_state():
    law = InnerLoop(loop="position", K=(1.0, 10.0, 100.0, 1000.0), Pv=1.0, Pp=2.0,
                    states=("q", "v", "q_l", "v_l"))
    x = {"q": 1.0, "v": 2.0, "q_l": 3.0, "v_l": 4.0}
    assert law.state_force(0.5, x) == 0.5 - (1.0 + 20.0 + 300.0 + 4000.0)
    with pytest.raises(ValueError, match="needs every one of them"):
        law.force(0.5, 1.0, 2.0)


@pytest.mark.parametrize("loop, K, states", [
    ("position", (1.0, 2.0), ("v", "i")),            # no q for the position loop
    ("velocity", (1.0,), ("q", "i")),                # no v
    ("velocity", (1.0,), ("v", "i")),                # one gain for two states
])
def test_a_loop_without_its_states_or_gains_is_refused(loop, K, states):
    with pytest.raises(ValueError, match="one gain per state"):
        InnerLoop(loop=loop, K=K, Pv=1.0, states=states)
