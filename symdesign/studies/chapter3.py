"""The scenario grid of the thesis's chapter 3 (docs/method.md §7), run on the true plant.

Both loops × references {unit step, ``3 sin(2t)``} × disturbances {none, unit step,
``0.5 sin(2 pi 0.5 t)``}: twelve scenarios, each simulated with the generated
controllers of the four cases (:data:`symdesign.studies.cases.CASES`), 48 runs in all.

Every run is described by the ``symdesign simulate`` command that repeats it
(:meth:`Run.command`): its configuration is loaded from the same file with the same
``--set`` overrides, through :func:`symdesign.config.load_config`, so its metrics are
exactly those that command prints with ``--json``.

Examples
--------
>>> grid = scenario_grid()
>>> len(grid), grid[0].key, grid[-1].key
(12, 'velocity-step-none', 'position-sine-sine')
>>> run = Run(grid[1], case=3, root=".")
>>> run.command()
'symdesign simulate examples/velocity_settling.toml --set design.friction=omit --set design.controller=deadbeat \
--disturbance step --duration 0.5 --json'
"""

from __future__ import annotations

import itertools
import shlex
from collections.abc import Callable, Iterable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from symdesign.config import Config, load_config
from symdesign.errors import ConfigError
from symdesign.sim.exact import DISTURBANCES
from symdesign.sim.trajectory import Trajectory
from symdesign.studies.cases import CASES

__all__ = ["LOOPS", "REFERENCES", "BASE_CONFIGS", "CONFIGS", "base_config", "ScenarioSpec", "Run", "RunResult",
           "scenario_grid", "run_grid", "CASE_OVERRIDES", "REFERENCE_OVERRIDES", "DURATIONS"]

LOOPS = ("velocity", "position")
REFERENCES = ("step", "sine")
#: The configuration each loop's designs start from, as a path under a root folder (the
#: repository's ``examples/`` holds these same files).
BASE_CONFIGS = {"velocity": "examples/velocity_settling.toml",
                "position": "examples/position_settling.toml"}
#: The configurations shipped with symdesign (package data): the default of every study.
CONFIGS = Path(__file__).parent / "configs"


def base_config(loop: str, root: str | Path | None = None) -> Path:
    """The file the designs of ``loop`` start from: ``root/examples/<name>`` when ``root``
    is given, else the copy shipped with symdesign (so a study runs from any folder).

    Examples
    --------
    >>> base_config("velocity").name, str(base_config("position", root="."))
    ('velocity_settling.toml', 'examples/position_settling.toml')
    """
    if root is None:
        return CONFIGS / Path(BASE_CONFIGS[loop]).name
    return Path(root) / BASE_CONFIGS[loop]


def _shown(path: Path) -> str:
    """``path`` as a command shows it: relative to the current folder when under it."""
    try:
        return path.resolve().relative_to(Path.cwd().resolve()).as_posix() if path.is_absolute() \
            else path.as_posix()
    except ValueError:
        return str(path)
#: ``--set`` overrides that make the base configuration the design of each case.
CASE_OVERRIDES = {case: (f"design.friction={friction}", f"design.controller={controller}")
                  for case, (friction, controller) in CASES.items()}
#: ``--set`` overrides of each reference: the unit step, and ``3 sin(2t)``.
REFERENCE_OVERRIDES = {"step": (),
                       "sine": ("reference.kind=sine", "reference.amplitude=3.0", "reference.omega=2.0")}
#: Simulated seconds per reference: every step run settles within 0.1 s; the sine shows 1.3 periods.
DURATIONS = {"step": 0.5, "sine": 4.0}


@dataclass(frozen=True)
class ScenarioSpec:
    """One scenario of the grid: a loop, a reference and a disturbance."""

    loop: str
    reference: str
    disturbance: str
    duration: float

    def __post_init__(self):
        if self.loop not in LOOPS:
            raise ConfigError(f"loop {self.loop!r} is not one of {', '.join(LOOPS)}")
        if self.reference not in REFERENCES:
            raise ConfigError(f"reference {self.reference!r} is not one of {', '.join(REFERENCES)}")
        if self.disturbance not in DISTURBANCES:
            raise ConfigError(f"disturbance {self.disturbance!r} is not one of {', '.join(DISTURBANCES)}")

    @property
    def key(self) -> str:
        """A short identifier, ``loop-reference-disturbance``."""
        return f"{self.loop}-{self.reference}-{self.disturbance}"

    @property
    def title(self) -> str:
        ref = {"step": "unit step", "sine": "3 sin(2t)"}[self.reference]
        dist = {"none": "no disturbance", "step": "step disturbance d = -1",
                "sine": "disturbance 0.5 sin(pi t)"}[self.disturbance]
        return f"{self.loop} loop, {ref} reference, {dist}"


@dataclass(frozen=True)
class Run:
    """One case of one scenario, as the ``symdesign simulate`` invocation that repeats it."""

    scenario: ScenarioSpec
    case: int
    #: The folder holding ``examples/`` the configuration is read from; ``None``: the
    #: configurations shipped with symdesign.
    root: str | None = None

    @property
    def config_path(self) -> str:
        """The configuration file, as the command shows it."""
        return _shown(base_config(self.scenario.loop, self.root))

    @property
    def overrides(self) -> tuple[str, ...]:
        """The ``--set`` values of the case and the reference."""
        return CASE_OVERRIDES[self.case] + REFERENCE_OVERRIDES[self.scenario.reference]

    def config(self) -> Config:
        """The run's configuration, loaded as ``symdesign simulate`` would load it."""
        return load_config(base_config(self.scenario.loop, self.root), list(self.overrides))

    def command(self) -> str:
        """The ``symdesign simulate ... --json`` command whose output equals this run's metrics."""
        parts = ["symdesign", "simulate", self.config_path]
        for o in self.overrides:
            parts += ["--set", o]
        parts += ["--disturbance", self.scenario.disturbance, "--duration", repr(self.scenario.duration),
                  "--json"]
        return shlex.join(parts)

    def argv(self) -> list[str]:
        """:meth:`command` as an argument list for :func:`symdesign.cli.main`."""
        return shlex.split(self.command())[1:]


@dataclass
class RunResult:
    """A simulated run: its trajectory and the metrics ``symdesign simulate --json`` prints."""

    run: Run
    config: Config = field(repr=False)
    trajectory: Trajectory = field(repr=False)
    metrics: dict[str, Any]
    #: ``symdesign design --json`` of the run's configuration.
    design: dict[str, Any] = field(repr=False)


def scenario_grid(loops: Iterable[str] = LOOPS, references: Iterable[str] = REFERENCES,
                  disturbances: Iterable[str] = DISTURBANCES) -> list[ScenarioSpec]:
    """The scenarios of chapter 3, loop-major, in the order of the thesis's figures."""
    return [ScenarioSpec(loop, ref, dist, DURATIONS[ref])
            for loop, ref, dist in itertools.product(tuple(loops), tuple(references), tuple(disturbances))]


def run_grid(scenarios: Iterable[ScenarioSpec] | None = None, *, root: str | Path | None = None,
             progress: Callable[[Run], None] | None = None) -> dict[str, dict[int, RunResult]]:
    """Simulate every case of every scenario; ``{scenario key: {case: RunResult}}``.

    ``progress`` is called after each run (the report's progress bar).  The metrics are
    computed exactly as ``symdesign simulate --json`` computes them.
    """
    from symdesign.designs.evaluate import design as evaluate
    from symdesign.sim.exact import Scenario, simulate
    from symdesign.sim.loader import generated_controller
    from symdesign.sim.metrics import metrics

    out: dict[str, dict[int, RunResult]] = {}
    for spec in (scenario_grid() if scenarios is None else list(scenarios)):
        row = out.setdefault(spec.key, {})
        for case in CASES:
            run = Run(spec, case, None if root is None else str(root))
            cfg = run.config()
            d = evaluate(cfg)
            tr = simulate(cfg, generated_controller(cfg, design=d),
                          Scenario(disturbance=spec.disturbance, duration=spec.duration))
            row[case] = RunResult(run, cfg, tr, metrics(tr, reference_kind=cfg.reference.kind), d.to_dict())
            if progress is not None:
                progress(run)
    return out
