"""The effort table's true-plant column: each row's controller simulated on the true plant.

:mod:`symdesign.designs.effort` meets its limits on the linear model that forms ``Tf``
and simulates nothing; this module, a layer above, generates each row's controller and
runs it on the configuration's true plant (``symdesign effort --true-plant S``).

Examples
--------
>>> from symdesign.config import config_from_dict
>>> from symdesign.designs.effort import table_of
>>> cfg = config_from_dict({"plant": {"J": 0.0023, "Fc": 0.28, "Fv": 0.0176},
...                         "design": {"loop": "velocity", "Pv": 50.975, "max_extra_degree": 1}})
>>> cols = true_plant(cfg, table_of(cfg), duration=0.1)
>>> len(cols), sorted(cols[0])
(2, ['peak_command', 'peak_force', 'settling_time'])
"""

from __future__ import annotations

from dataclasses import replace
from typing import Any

from symdesign.config import Config
from symdesign.designs.effort import EffortTable, minimal_design
from symdesign.sim.exact import simulate
from symdesign.sim.loader import generated_controller
from symdesign.sim.metrics import metrics
from symdesign.sim.sampling import check_work
from symdesign.sim.scenario import Scenario

__all__ = ["true_plant"]


def true_plant(cfg: Config, tab: EffortTable, *, duration: float = 0.5) -> list[dict[str, Any]]:
    """Each row's generated controller simulated on the true plant of ``cfg`` (continuous
    inner loop, no disturbance): ``settling_time``, ``peak_command``, ``peak_force``.

    The limits are met on the linear model; on the true plant the feedback ``N2 y``
    sees the friction, so the peaks differ (this is how much).

    Examples
    --------
    >>> from symdesign.config import load_config
    >>> from symdesign.designs.effort import table_of
    >>> cfg = load_config("examples/velocity_settling.toml", ["design.max_extra_degree=0"])
    >>> [sorted(col) for col in true_plant(cfg, table_of(cfg), duration=0.1)]
    [['peak_command', 'peak_force', 'settling_time']]

    Raises
    ------
    SimulationError
        ``duration`` is shorter than one outer sample or longer than
        :func:`~symdesign.sim.sampling.check_work` allows (checked before any controller
        is generated), or a simulation fails.
    """
    check_work(cfg.design.sample_time, cfg.design.inner_ratio, duration)
    d = minimal_design(cfg)
    out = []
    for row in tab.rows:
        ctl = generated_controller(cfg, design=replace(d, N1=row.N1, Q1=row.Q1))
        m = metrics(simulate(cfg, ctl, Scenario(duration=duration)), reference_kind=cfg.reference.kind)
        out.append({k: m[k] for k in ("settling_time", "peak_command", "peak_force")})
    return out
