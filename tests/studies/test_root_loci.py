"""The thesis's three root-locus figures: its gains lie on the locus where its text says,
and the figure is drawn with the spec region and deterministic bytes."""

import numpy as np
import pytest

from symdesign.config import load_config
from symdesign.designs import tuning
from symdesign.designs.locus import root_locus, spec_region
from symdesign.studies.chapter3 import base_config
from symdesign.studies.root_loci import THESIS_LOCI, is_thesis_config, plot_locus, thesis_marks
from symdesign.symbolic.cache import derive


def _locus(t):
    cfg = load_config(base_config(t.loop), list(t.overrides))
    marks = thesis_marks(cfg, t.gain)
    assert marks == {f"thesis, Figure {t.figure}": t.value}
    return cfg, root_locus(cfg, t.gain, marks=marks)


def _on_branches(rl, poles):
    for p in poles:
        assert float(np.min(np.abs(rl.branches - p))) <= 1e-9 * max(1.0, abs(p))


def test_velocity_gain_lies_on_the_real_axis_before_the_branches_meet():
    t = THESIS_LOCI[0]
    cfg, rl = _locus(t)
    (thesis,) = rl.marks
    _on_branches(rl, thesis.poles)
    # The integrator adds a pole at 0; the gain pulls it left and the placed pole -400 right,
    # both still real: below the breakaway gain the step does not overshoot.
    assert [p.real for p in rl.open_loop_poles] == pytest.approx([-400.0, 0.0])
    ((k_meet, s_meet),) = rl.breakaway
    assert t.value < k_meet and s_meet.real == pytest.approx(-200.0)
    assert all(p.imag == 0.0 and -400.0 < p.real < 0.0 for p in thesis.poles)
    _, over = tuning.tf_step_metrics(derive(cfg.structure()), cfg.numbers())
    assert float(over) == 0.0


@pytest.mark.parametrize("t", THESIS_LOCI[1:], ids=lambda t: t.key)
def test_position_gains_meet_the_overshoot_spec(t):
    cfg, rl = _locus(t)
    (thesis,) = rl.marks
    _on_branches(rl, thesis.poles)
    assert all(p.real < 0 for p in thesis.poles)               # stable
    _, over = tuning.tf_step_metrics(derive(cfg.structure()), cfg.numbers())
    assert float(over) <= 5.0                                  # the 5 % overshoot asked for
    # The gain is the design's: the configuration's is the thesis's.
    assert rl.chosen.gain == t.value


def test_only_the_thesis_configuration_gets_the_thesis_mark():
    cfg = load_config(base_config("position"))
    assert is_thesis_config(cfg)
    assert not is_thesis_config(load_config(base_config("position"), ["design.Pv=60"]))
    assert thesis_marks(load_config(base_config("position"), ["design.overshoot=10"]), "Pp") == {}


def test_figure_has_both_settling_rules_and_same_bytes(tmp_path):
    cfg, rl = _locus(THESIS_LOCI[0])
    a, b = plot_locus(rl, tmp_path / "a.png"), plot_locus(rl, tmp_path / "b.png")
    assert a.read_bytes() == b.read_bytes() and a.read_bytes()[:4] == b"\x89PNG"
    from symdesign.studies.root_loci import locus_figure
    labels = locus_figure(rl).axes[0].get_legend_handles_labels()[1]
    for rule in ("thesis", "exact"):
        sigma = spec_region(0.05, 0.01, rule)["sigma"]
        assert any(f"{rule} rule: Re s = {-sigma:.4g}" in lab for lab in labels)
    assert any(lab.startswith("thesis, Figure 3.1") for lab in labels)
    assert any(lab.startswith("automatic tuning") for lab in labels)
    only = locus_figure(rl, rules=("thesis",)).axes[0].get_legend_handles_labels()[1]
    assert not any("exact rule" in lab for lab in only)
