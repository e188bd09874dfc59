"""The reversal study's recommended design meets its target on the measured metric."""

import pytest

from symdesign.sim.metrics import reversal_error
from symdesign.studies.reversals import DESIGNS, RECOMMENDED, design_config, simulate_design


def test_the_recommended_design_is_a_design_of_the_study_with_the_trajectory_feedforward():
    cfg = design_config("velocity", RECOMMENDED)
    assert RECOMMENDED in DESIGNS
    assert (cfg.compensation.feedforward, cfg.compensation.estimator) == ("trajectory", "adaptive")


@pytest.mark.parametrize(("loop", "factor", "target"), [
    ("velocity", 1.0, 0.005), ("velocity", 0.8, 0.02), ("velocity", 1.2, 0.02),
    ("position", 0.8, 0.02), ("position", 1.2, 0.02),
])
def test_reversal_error_target_with_the_true_fc_off(loop, factor, target):
    err = reversal_error(simulate_design(loop, RECOMMENDED, factor))
    assert err <= target, f"{loop} loop, true Fc x {factor}: reversal_error {err:.4g} > {target}"


def test_without_an_estimator_a_wrong_fc_misses_the_target():
    # The adaptive estimate is what makes the target: the fixed feedforward misses it.
    assert reversal_error(simulate_design("velocity", "case 3 + trajectory", 0.8)) > 0.02
