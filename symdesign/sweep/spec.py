"""What a sweep computes: the perturbed ranges, the samples drawn up front, the table's columns.

Examples
--------
>>> from symdesign.config import config_from_dict
>>> cfg = config_from_dict({"plant": {"J": 0.0023, "Fc": 0.28, "Fv": 0.0176},
...                         "design": {"loop": "velocity", "Pv": 50.975}})
>>> v = parse_vary("Fc=0.1:0.4", cfg)
>>> (v.name, v.lo, v.hi), columns(SweepSpec(cfg, (v,), samples=1))[:3]
(('Fc', 0.1, 0.4), ('sample', 'Fc', 'settling_time'))
"""

from __future__ import annotations

import hashlib
import json
import math
import re
from dataclasses import asdict, dataclass, field, replace
from typing import Any

import numpy as np

from symdesign.config import Config
from symdesign.errors import ConfigError, ParameterError, SymdesignError
from symdesign.sim.exact import Scenario
from symdesign.sim.metrics import METRIC_KEYS
from symdesign.sim.sampling import check_work
from symdesign.sim.scenario import SimulationError

#: Version of the table and its sidecar metadata.
TABLE_FORMAT = 1

__all__ = ["TABLE_FORMAT", "VARY_NAMES", "MAX_SAMPLES", "DISTRIBUTIONS", "SweepError", "Vary", "parse_vary",
           "vary_from", "SweepSpec", "columns", "draw"]

#: The parameters a sweep perturbs: the true plant's.
VARY_NAMES = ("J", "Fc", "Fv")
#: The most samples one sweep may draw (its parameter array and table stay below ~100 MB).
MAX_SAMPLES = 1_000_000
_DESIGN_PARAMETERS = ("lam", "Pv", "Pp", "T", "Ts", "PO", "settling_time", "overshoot", "sample_time")


class SweepError(SymdesignError):
    """A sweep cannot run or resume (an incompatible table, no Dask, a lost cluster)."""


# ------------------------------------------------------------------------------- ranges

#: How a perturbed parameter is drawn from its range: uniformly, or (``--vary-from`` only)
#: normally with the range as its 95 % interval, truncated to the physical values.
DISTRIBUTIONS = ("uniform", "normal")
#: The standard normal's 97.5 % quantile: a 95 % interval is mean ± Z95 sd.
Z95 = 1.959963984540054


@dataclass(frozen=True)
class Vary:
    """One perturbed parameter: ``name`` in ``[lo, hi]`` (``text``: as given).

    ``distribution`` is ``"uniform"`` over the range, or ``"normal"``: mean at the
    range's centre, the range its 95 % interval (``sd = (hi - lo) / (2 Z95)``), truncated
    to ``J > 0``, ``Fc, Fv >= 0``.
    """

    name: str
    lo: float
    hi: float
    text: str = ""
    distribution: str = "uniform"

    def plain(self) -> dict[str, Any]:
        out = {"name": self.name, "lo": self.lo, "hi": self.hi}
        if self.distribution != "uniform":
            # Only when not uniform, so the tables and hashes of uniform sweeps are unchanged.
            out["distribution"] = self.distribution
        return out


# Matched with fullmatch ("$" alone would also match before a trailing newline).
_PERCENT = re.compile(r"(?:±|\+-|\+/-)\s*([0-9.eE+-]+)\s*%")


def parse_vary(text: str, cfg: Config) -> Vary:
    """Parse ``NAME=±P%`` (also ``NAME=+-P%``) or ``NAME=LO:HI`` against ``cfg``'s nominal values
    (those of the true plant, ``cfg.simulated_plant``: ``[plant]`` overridden by ``[true_plant]``).

    ``±P%`` is the range ``nominal (1 ± P/100)``.  The range must keep the parameter
    physical: ``J > 0``, ``Fc >= 0``, ``Fv >= 0``.

    Raises
    ------
    ConfigError
        Not of that form, or not one of :data:`VARY_NAMES`.
    ParameterError
        A negative or non-finite width, ``LO > HI``, or a non-physical range.
    """
    if "=" not in text:
        raise ConfigError(f"--vary {text!r} is not of the form NAME=±P% or NAME=LO:HI "
                          "(for example J=±20% or Fc=0.1:0.4)")
    name, rng = (s.strip() for s in text.split("=", 1))
    if name not in VARY_NAMES:
        if name in _DESIGN_PARAMETERS:
            raise ConfigError(f"--vary {text!r}: {name} is a design parameter, and the controller is "
                              "designed once on the nominal configuration; vary the true plant's "
                              + ", ".join(VARY_NAMES))
        raise ConfigError(f"--vary {text!r}: unknown parameter {name!r}; valid names are "
                          + ", ".join(VARY_NAMES))
    # The perturbations apply on top of the true plant ([plant] overridden by [true_plant]).
    nominal = float(getattr(cfg.simulated_plant, name))
    m = _PERCENT.fullmatch(rng)
    try:
        if m:
            pct = float(m.group(1))
            if not (math.isfinite(pct) and pct >= 0):
                raise ParameterError(f"--vary {text!r}: the width {m.group(1)}% must be a finite number >= 0")
            lo, hi = nominal * (1 - pct / 100), nominal * (1 + pct / 100)
        elif ":" in rng:
            a, b = rng.split(":", 1)
            lo, hi = float(a), float(b)
        else:
            raise ValueError
    except ValueError:
        raise ConfigError(f"--vary {text!r} is not of the form NAME=±P% or NAME=LO:HI "
                          "(for example J=±20% or Fc=0.1:0.4)") from None
    if not (math.isfinite(lo) and math.isfinite(hi)):
        raise ParameterError(f"--vary {text!r}: the range [{lo!r}, {hi!r}] must be finite")
    if lo > hi:
        raise ParameterError(f"--vary {text!r}: LO = {lo!r} exceeds HI = {hi!r}; give LO <= HI")
    if name == "J" and lo <= 0:
        raise ParameterError(f"--vary {text!r} makes J non-physical (down to {lo:.6g}); the inertia "
                             "must stay > 0, so keep the width below 100 %")
    if name != "J" and lo < 0:
        raise ParameterError(f"--vary {text!r} makes {name} negative (down to {lo:.6g}); friction "
                             "must stay >= 0, so keep the width at most 100 %")
    return Vary(name=name, lo=lo, hi=hi, text=text)


def vary_from(path: str, cfg: Config) -> tuple[Vary, ...]:
    """The ranges of an identification's JSON (``symdesign identify --json``): each of
    :data:`VARY_NAMES` in its ``ci95`` interval, drawn uniformly like ``--vary LO:HI``
    unless the JSON says more: an optional ``"distribution"``, one of
    :data:`DISTRIBUTIONS` for every parameter or an object naming one per parameter
    (``{"Fc": "normal"}``; the others stay uniform).

    Raises
    ------
    ConfigError
        The file cannot be read, is not JSON, or has no ``ci95`` of ``J``, ``Fc``, ``Fv``.
    ParameterError
        An interval is not two finite numbers ``lo <= hi``, or leaves the physical range.
    """
    from pathlib import Path
    p = Path(path)
    try:
        if not p.is_file() or p.stat().st_size > 1 << 20:
            raise ConfigError(f"--vary-from {path!r} is not a regular file of at most 1 MiB; give the "
                              "JSON that 'symdesign identify --json' prints")
        data = json.loads(p.read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError, ValueError) as exc:
        raise ConfigError(f"--vary-from {path!r} is not readable JSON ({exc}); give the JSON that "
                          "'symdesign identify --json' prints") from None
    ci = data.get("ci95") if isinstance(data, dict) else None
    if not isinstance(ci, dict) or not any(n in ci for n in VARY_NAMES):
        raise ConfigError(f"--vary-from {path!r} has no \"ci95\" with intervals of "
                          + ", ".join(VARY_NAMES) + " (as 'symdesign identify --json' prints)")
    dist = data.get("distribution", "uniform")
    if isinstance(dist, str):
        dist = dict.fromkeys(VARY_NAMES, dist)
    if not isinstance(dist, dict):
        raise ConfigError(f"--vary-from {path!r}: \"distribution\" = {dist!r} must be one of "
                          + ", ".join(DISTRIBUTIONS) + " or an object naming one per parameter")
    for name, kind in dist.items():
        if name not in VARY_NAMES or kind not in DISTRIBUTIONS:
            raise ConfigError(f"--vary-from {path!r}: distribution {name!r}: {kind!r} is not valid; give "
                              + ", ".join(VARY_NAMES) + " each one of " + ", ".join(DISTRIBUTIONS))
    out = []
    for name in VARY_NAMES:
        if name not in ci:
            continue
        iv = ci[name]
        if (not isinstance(iv, list) or len(iv) != 2
                or not all(isinstance(x, (int, float)) and not isinstance(x, bool) for x in iv)):
            raise ParameterError(f"--vary-from {path!r}: ci95.{name} = {iv!r} must be [lo, hi]")
        vary = parse_vary(f"{name}={float(iv[0])!r}:{float(iv[1])!r}", cfg)
        out.append(replace(vary, distribution=dist.get(name, "uniform")))
    return tuple(out)


# --------------------------------------------------------------------------------- spec

@dataclass(frozen=True)
class SweepSpec:
    """What a sweep computes: nominal configuration, ranges, samples, seed, scenario, specs.

    ``settling_spec`` (seconds) and ``overshoot_spec`` (percent) default to the
    configuration's ``design.settling_time`` and ``design.overshoot``.  A sample meets
    the specs when its simulation finished, its settling time is at most
    ``settling_spec`` and its overshoot is at most ``overshoot_spec`` (the overshoot
    condition is skipped where the metric does not apply: ramp and sine references).
    """

    config: Config
    vary: tuple[Vary, ...]
    samples: int
    seed: int = 0
    scenario: Scenario = field(default_factory=Scenario)
    settling_spec: float | None = None
    overshoot_spec: float | None = None

    def __post_init__(self):
        if isinstance(self.samples, bool) or not isinstance(self.samples, int) or self.samples < 1:
            raise ParameterError(f"--samples {self.samples!r} must be a whole number >= 1")
        if self.samples > MAX_SAMPLES:
            raise ParameterError(f"--samples {self.samples!r} is more than the {MAX_SAMPLES} samples a "
                                 "sweep may have; split it into several sweeps with different --seed")
        if isinstance(self.seed, bool) or not isinstance(self.seed, int) or not 0 <= self.seed < 2**63:
            raise ParameterError(f"--seed {self.seed!r} must be a whole number from 0 to 2**63 - 1")
        if not self.vary:
            raise ConfigError("a sweep needs at least one --vary NAME=±P% (NAME one of "
                              + ", ".join(VARY_NAMES) + ")")
        names = [v.name for v in self.vary]
        for n in names:
            if names.count(n) > 1:
                raise ConfigError(f"--vary names {n} more than once; give each parameter one range")
        for key, val in (("--settling-spec", self.settling_spec), ("--overshoot-spec", self.overshoot_spec)):
            if val is not None and not (math.isfinite(val) and val > 0):
                raise ParameterError(f"{key} {val!r} must be a positive number")
        # Every sample simulates the same duration at the nominal rates: refuse an empty or
        # unbounded one here, before a pool starts.
        d = self.config.design
        try:
            check_work(d.sample_time, d.inner_ratio, self.scenario.duration, what="--duration")
        except SimulationError as exc:
            raise ParameterError(str(exc)) from None

    @property
    def specs(self) -> dict[str, float]:
        d = self.config.design
        return {"settling_time": d.settling_time if self.settling_spec is None else self.settling_spec,
                "overshoot": d.overshoot if self.overshoot_spec is None else self.overshoot_spec}

    def metadata(self) -> dict[str, Any]:
        """Plain data of everything the table's rows depend on (the sidecar's content)."""
        cfg = self.config.to_dict()
        return {
            "format": TABLE_FORMAT, "columns": list(columns(self)),
            "config": cfg, "config_hash": hashlib.sha256(json.dumps(cfg, sort_keys=True).encode())
            .hexdigest()[:16],
            "vary": [v.plain() for v in self.vary], "samples": self.samples, "seed": self.seed,
            "scenario": asdict(self.scenario), "specs": self.specs,
        }


def columns(spec: SweepSpec) -> tuple[str, ...]:
    """The table's header: ``sample``, the varied names, the metric keys, ``meets_specs``, ``error``."""
    return ("sample", *(v.name for v in spec.vary), *METRIC_KEYS, "meets_specs", "error")


def draw(spec: SweepSpec) -> np.ndarray:
    """The ``(samples, len(vary))`` parameter values, each column by its
    :attr:`Vary.distribution` (uniform in the range, or the truncated normal), from
    one uniform draw so that a column's values do not depend on the others' kinds."""
    u = np.random.default_rng(spec.seed).random((spec.samples, len(spec.vary)))
    lo = np.array([v.lo for v in spec.vary])
    hi = np.array([v.hi for v in spec.vary])
    out = lo + (hi - lo) * u
    for j, v in enumerate(spec.vary):
        if v.distribution == "normal" and v.hi > v.lo:
            from scipy.special import ndtr, ndtri
            mean, sd = 0.5 * (v.lo + v.hi), (v.hi - v.lo) / (2 * Z95)
            # Inverse-CDF sampling of the normal truncated to the physical values
            # (J > 0, friction >= 0): u is mapped into [Phi(a), 1).
            floor = ndtr((0.0 - mean) / sd)
            x = mean + sd * ndtri(floor + (1.0 - floor) * u[:, j])
            out[:, j] = np.maximum(x, np.nextafter(0.0, 1.0)) if v.name == "J" else np.maximum(x, 0.0)
    return out
