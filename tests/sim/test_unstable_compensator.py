"""What an unstable deadbeat compensator ``1/Dc`` does under limits (docs/margins.md).

The thesis's ITAE position loop (``examples/position_itae.toml``) has a compensator pole at
``z = 1.226``; the settling-time position loop (``examples/position_settling.toml``) has none
outside the unit circle.  Both close to poles at ``z = 0`` on the linear model, so both track
a unit step without limits.  With the motor force limited (``[limits] u_max``, the digital
inner loop) the output no longer follows the command, the compensator runs on its own, and
the unstable one diverges while the stable one settles.  Clipping the command as well
(``c_max``) keeps the unstable one bounded here, because the generated law stores the
clipped command in its history.
"""

from __future__ import annotations

import numpy as np
import pytest

from symdesign import design, load_config
from symdesign.designs.margins import controller_stable
from symdesign.sim.exact import Scenario, simulate
from symdesign.sim.loader import generated_controller

UNSTABLE, STABLE = "examples/position_itae.toml", "examples/position_settling.toml"


def _run(config, sets=()):
    cfg = load_config(config, list(sets))
    return simulate(cfg, generated_controller(cfg), Scenario(duration=1.0, inner="digital"))


def test_the_two_designs_differ_in_their_compensator_only():
    assert controller_stable(design(load_config(UNSTABLE))) is False
    assert controller_stable(design(load_config(STABLE))) is True
    for config in (UNSTABLE, STABLE):
        tr = _run(config)
        assert abs(tr.y[-1] - 1.0) < 1e-3 and np.max(np.abs(tr.ck)) < 1.5


@pytest.mark.parametrize("u_max", [20.0, 5.0])
def test_a_force_limit_makes_the_unstable_compensator_diverge(u_max):
    unstable = _run(UNSTABLE, [f"limits.u_max={u_max}"])
    stable = _run(STABLE, [f"limits.u_max={u_max}"])
    assert np.max(np.abs(unstable.u)) <= u_max * (1 + 1e-12)
    # The stable compensator recovers: the output settles at the reference.
    assert abs(stable.y[-1] - 1.0) < 1e-2 and np.max(np.abs(stable.ck)) < 2.0
    # The unstable one runs away: the command grows by orders of magnitude, the output leaves.
    assert np.max(np.abs(unstable.ck)) > 1e6
    assert abs(unstable.y[-1] - 1.0) > 10.0
    # ... at about the rate of its pole outside the unit circle (1.226 per outer sample).
    c = np.abs(unstable.ck)
    late = c[len(c) // 2:]
    rate = (late[-1] / late[0]) ** (1.0 / (len(late) - 1))
    assert 1.1 < rate < 1.35


def test_a_command_limit_keeps_the_clipped_history_bounded():
    tr = _run(UNSTABLE, ["limits.u_max=5.0", "limits.c_max=1.0"])
    assert np.max(np.abs(tr.ck)) <= 1.0 + 1e-12
    assert abs(tr.y[-1] - 1.0) < 1e-2
