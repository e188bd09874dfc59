"""The thesis's four cases (docs/method.md §7).

=======  ==========================  ==========================
case     design model                controller
=======  ==========================  ==========================
1        Coulomb friction omitted    pole placement
2        ``tanh``                    pole placement
3        Coulomb friction omitted    pole placement + deadbeat
4        ``tanh``                    pole placement + deadbeat
=======  ==========================  ==========================

Examples
--------
>>> from symdesign.config import load_config
>>> base = load_config("examples/velocity_settling.toml")
>>> [(c, case_config(base, c).design.friction, case_config(base, c).design.controller) for c in CASES]
[(1, 'omit', 'pole_placement'), (2, 'tanh', 'pole_placement'), (3, 'omit', 'deadbeat'), (4, 'tanh', 'deadbeat')]
"""

from __future__ import annotations

from dataclasses import replace

from symdesign.config import Config

__all__ = ["CASES", "case_config"]

#: case number -> (design model, controller)
CASES = {1: ("omit", "pole_placement"), 2: ("tanh", "pole_placement"),
         3: ("omit", "deadbeat"), 4: ("tanh", "deadbeat")}


def case_config(cfg: Config, case: int) -> Config:
    """``cfg`` with the design model and controller of thesis case ``case`` (1–4)."""
    friction, controller = CASES[case]
    return replace(cfg, design=replace(cfg.design, friction=friction, controller=controller))
