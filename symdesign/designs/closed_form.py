"""An evaluated design from the closed forms, before any effort-limited search.

:func:`closed_form_design` evaluates the (cached) closed forms of a configuration into a
:class:`Design` at the configured Diophantine degrees; :func:`symdesign.designs.evaluate.design`
(the main entry point) adds the effort-limited deadbeat when a peak limit is set, and
:mod:`symdesign.designs.effort` starts its search from the design made here.  Both
import this module, so neither needs the other.

Examples
--------
>>> from symdesign.config import config_from_dict
>>> cfg = config_from_dict({"plant": {"J": 0.0023, "Fc": 0.28, "Fv": 0.0176},
...                         "design": {"loop": "velocity", "Pv": 50.975, "settling_rule": "thesis"}})
>>> d = closed_form_design(cfg)
>>> [round(c, 6) for c in d.N1], [round(c, 6) for c in d.Dc]
([2.136004], [1.0, 0.191597])
"""

from __future__ import annotations

import functools
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from symdesign.config import Config
from symdesign.designs import coprime, settling, tuning
from symdesign.designs.coprime import COND_LIMIT
from symdesign.errors import ConfigError, ParameterError, UnplaceableLoopError
from symdesign.symbolic.cache import Derivation, derive

__all__ = ["Design", "closed_form_design", "COND_LIMIT"]

def _floats(values) -> list[float]:
    return [float(np.asarray(v, dtype=float)) for v in values]


@dataclass(frozen=True)
class Design:
    """Every number of one design.  Polynomials in ``q`` are ascending (``q^0`` first);
    polynomials in ``s`` descending."""

    config: Config
    zeta: float | None
    wn: float
    K: list[float]
    Pv: float
    Pp: float | None
    target: list[float]
    Tf_num: list[float]
    Tf_den: list[float]
    Np: list[float]
    Dp: list[float]
    Nr: list[float]
    Dr: list[float]
    N1: list[float] | None
    Q1: list[float] | None
    N2: list[float] | None
    Dc: list[float] | None
    controllable: bool
    observable: bool
    A: list[list[float]] = field(default_factory=list)
    B: list[list[float]] = field(default_factory=list)
    C: list[list[float]] = field(default_factory=list)
    D: list[list[float]] = field(default_factory=list)
    states: tuple[str, ...] = ()
    _derivation: Derivation | None = field(default=None, repr=False, compare=False)
    _numbers: dict[str, float] = field(default_factory=dict, repr=False, compare=False)

    @functools.cached_property
    def achieved(self) -> dict[str, float]:
        """What the design achieves (measured, not assumed): the 2 % settling time and
        percent overshoot of ``Tf``'s step response, and of the pole placement alone.

        Computed on first access from the closed forms (exact step samples).
        """
        ts, po = tuning.tf_step_metrics(self._derivation, self._numbers)
        if self.states:
            # A described plant: the placed polynomial of any order, by its exact step response.
            placement_ts, placement_po = settling.placed_step_metrics(self.target)
        elif self.config.design.loop == "velocity":
            placement_ts, placement_po = float(np.log(1.0 / tuning.BAND) / self.wn), 0.0
        else:
            placement_ts, placement_po = tuning.second_order_step_metrics(self.target[1],
                                                                          self.target[2])
        return {"settling_time": float(ts), "overshoot": float(po),
                "placement_settling_time": placement_ts, "placement_overshoot": placement_po}
    tuning: dict[str, Any] | None = None
    sylvester_condition: dict[str, float] = field(default_factory=dict)
    #: The effort-limited deadbeat table (:mod:`symdesign.designs.effort`) when a peak limit is set.
    effort: dict[str, Any] | None = None

    @property
    def T(self) -> float:
        """The sample time."""
        return self.config.design.sample_time

    def to_dict(self) -> dict[str, Any]:
        """Plain, JSON-safe data: the keys of ``symdesign design --json``."""
        d, r = self.config.design, self.config.reference
        out = {
            "loop": d.loop, "friction": d.friction, "method": d.method,
            "settling_rule": d.settling_rule,
            "controller": d.controller, "deadbeat_model": d.deadbeat_model,
            "reference": r.kind, "T": self.T,
            "zeta": self.zeta, "wn": self.wn, "K": self.K, "Pv": self.Pv, "Pp": self.Pp,
            "target": {"den": self.target},
            "Tf": {"num": self.Tf_num, "den": self.Tf_den},
            "Np": self.Np, "Dp": self.Dp, "Nr": self.Nr, "Dr": self.Dr,
            "N1": self.N1, "Q1": self.Q1, "N2": self.N2, "Dc": self.Dc,
            "controllable": self.controllable, "observable": self.observable,
            "tuning": self.tuning, "achieved": self.achieved,
            "sylvester_condition": self.sylvester_condition,
            "effort": self.effort,
        }
        if self.states:
            # A described plant only: the feedback states of K (the rigid JSON is unchanged).
            out["states"] = list(self.states)
        return out

    # -- python-control objects
    def tf(self):
        """``Tf(s)`` as a continuous :class:`control.TransferFunction`."""
        import control
        return control.tf(self.Tf_num, self.Tf_den)

    def plant_q(self):
        """``P = Np/Dp`` as a discrete :class:`control.TransferFunction` in ``z`` with ``dt = T``.

        Ascending coefficients in ``q = z^-1`` are descending coefficients in ``z``.
        """
        import control
        return control.tf(self.Np, self.Dp, self.T)

    def statespace(self):
        """The linearized design model ``(A, B, C, D)`` as a :class:`control.StateSpace`."""
        import control
        return control.ss(self.A, self.B, self.C, self.D)

    def outer_loop(self):
        """The sampled closed loop ``y/r = Np N1`` (deadbeat) as a discrete transfer function."""
        import control
        if self.N1 is None:
            return self.plant_q()
        num = np.convolve(self.Np, self.N1)
        return control.tf(list(num), [1.0] + [0.0] * (len(num) - 1), self.T)

    def error_sequence(self) -> list[float] | None:
        """The deadbeat error ``r - y = Q1 Nr`` on the linear model (a finite sequence)."""
        if self.Q1 is None:
            return None
        return [float(c) for c in np.convolve(self.Q1, self.Nr)]


def _check_coprime(a: list[float], b: list[float], equation: str,
                   degrees: tuple[int, int] | None) -> float:
    """The exact per-design check (:func:`symdesign.designs.coprime.exact_check`): the
    Sylvester matrix's condition number, or :class:`NotCoprimeError`."""
    return coprime.exact_check(a, b, equation, degrees)


def _check_pair(a: list[float], b: list[float], det: Any, equation: str,
                degrees: tuple[int, int] | None) -> float:
    """The closed-form check of one design (:func:`symdesign.designs.coprime.check_rows`)."""
    fig = coprime.check_rows(np.array([a]), np.array([b]), np.array([float(np.asarray(det, dtype=float))]),
                             equation, degrees, None)
    return float(fig[0])


def _extremes(numbers: dict[str, Any]) -> str:
    """The two parameters farthest from 1 in magnitude, for an overflow message."""
    finite = {k: float(v) for k, v in numbers.items() if isinstance(v, (int, float)) and v}
    far = sorted(finite, key=lambda k: -abs(np.log10(abs(finite[k]))))[:2]
    return ", ".join(f"{k} = {finite[k]:g}" for k in far)


def _check_placeable(cfg: Config, der: Derivation, out: dict[str, Any]) -> None:
    """A described plant's loop model must be controllable at these numbers (else its
    gains divide by zero): :class:`UnplaceableLoopError` naming the condition."""
    det = float(np.asarray(out["ctrb_det"], dtype=float))
    K = np.asarray(_floats(out["K"]))
    if det != 0.0 and np.isfinite(det) and np.all(np.isfinite(K)):
        return
    cond = der.facts["controllability"]["condition"]
    values = ", ".join(f"{k} = {v:g}" for k, v in cfg.plant.parameters.items())
    raise UnplaceableLoopError(
        f"plant.structure = {cfg.plant.structure!r}: the {cfg.design.loop} loop's model (states "
        f"{', '.join(der.states)}) is not controllable at {values} (controllable iff {cond}), so its "
        "poles cannot be placed; change the parameters")


def closed_form_design(cfg: Config, *, derivation: Derivation | None = None) -> Design:
    """Evaluate the design of ``cfg`` from its (cached) closed forms, at the configured
    degrees (``[design] peak_command`` and ``peak_force`` are not looked at here).

    Examples
    --------
    >>> from symdesign.config import load_config
    >>> d = closed_form_design(load_config("examples/velocity_settling.toml", ["design.peak_command=1.5"]))
    >>> d.effort is None, round(d.N1[0], 6)                    # the minimal solution, no search
    (True, 2.136004)

    Missing ``Pv``/``Pp`` are chosen by :data:`symdesign.designs.tuning.CRITERION`.

    Raises
    ------
    NotCoprimeError
        ``Np`` shares a root with ``Dr`` or ``Dp``.
    ParameterError
        No gain meets the tuning criterion, or the numbers give a non-finite design.
    """
    if not isinstance(cfg, Config):
        raise ConfigError(f"design() takes a Config (from symdesign.load_config or config_from_dict), "
                          f"not {type(cfg).__name__} {str(cfg)[:60]!r}")
    der = derivation or derive(cfg.structure())
    numbers = settling.design_numbers(cfg, der) if not cfg.plant.is_rigid else settling.design_numbers(cfg)
    dsg = cfg.design
    tune = None
    missing = "Pv" not in numbers or (dsg.loop == "position" and "Pp" not in numbers)
    if missing:
        try:
            tune = tuning.choose_gains(der, numbers, loop=dsg.loop)
        except ValueError as exc:
            raise ParameterError(f"cannot choose gains automatically: {exc}; set design.Pv "
                                 "(and design.Pp) explicitly") from None
        numbers.update({k: tune[k] for k in tune["tuned"]})
    try:
        out = der.evaluate(numbers, round_digits=cfg.reference.round_digits)
    except (OverflowError, ZeroDivisionError) as exc:
        # The printed closed forms use Python floats where a value is a scalar: an extreme
        # parameter (J = 1e-300 in the position loop, sample_time = 1e300) overflows there.
        raise ParameterError(f"the parameters give a non-finite design ({exc.__class__.__name__} "
                             f"evaluating the closed forms at {_extremes(numbers)}); give values "
                             "within a few orders of magnitude of the loop's time constants") from None
    if der.states:
        _check_placeable(cfg, der, out)
    Np, Dp, Nr, Dr = (_floats(out[k]) for k in ("Np", "Dp", "Nr", "Dr"))
    Tf_num, Tf_den = _floats(out["Tf_num"]), _floats(out["Tf_den"])
    values = Np + Dp + Tf_num + Tf_den + _floats(out["K"])
    if not all(np.isfinite(values)):
        raise ParameterError("the parameters give a non-finite design (overflow in e^{AT}); "
                             "check that the sample time is not far beyond the loop's time constants")
    N1 = Q1 = N2 = Dc = None
    cond: dict[str, float] = {}
    if dsg.controller == "deadbeat":
        try:
            res = der.evaluate_resultants(Np, Dp, Dr)
            outer = der.evaluate_outer(Np, Dp, Dr)
        except (OverflowError, ZeroDivisionError) as exc:
            # Finite but huge Np, Dp (a very fast loop against a long sample time) overflow
            # the Python-float powers of the resultants and the deadbeat closed forms.
            raise ParameterError(f"the parameters give a non-finite deadbeat design ({exc.__class__.__name__} "
                                 f"evaluating its closed forms at {_extremes(numbers)}); give values "
                                 "within a few orders of magnitude of the loop's time constants") from None
        cond["tracking"] = _check_pair(Np, Dr, res["tracking"], "Np N1 + Dr Q1 = 1", dsg.tracking_degrees)
        cond["feedback"] = _check_pair(Np, Dp, res["feedback"], "Np N2 + Dp Dc = 1", dsg.feedback_degrees)
        N1, Q1, N2, Dc = (_floats(outer[k]) for k in ("N1", "Q1", "N2", "Dc"))
    zeta = None if out["zeta"] is None else float(out["zeta"])
    wn = float(out["wn"])
    result = Design(
        config=cfg, zeta=zeta, wn=wn, K=_floats(out["K"]), Pv=float(numbers["Pv"]),
        Pp=float(numbers["Pp"]) if dsg.loop == "position" else None,
        target=_floats(out["target"]), Tf_num=Tf_num, Tf_den=Tf_den,
        Np=Np, Dp=Dp, Nr=Nr, Dr=Dr, N1=N1, Q1=Q1, N2=N2, Dc=Dc,
        controllable=bool(np.isfinite(out["ctrb_det"]) and float(out["ctrb_det"]) != 0.0),
        observable=bool(np.isfinite(out["obsv_det"]) and float(out["obsv_det"]) != 0.0),
        tuning=tune, sylvester_condition=cond, states=der.states, _derivation=der, _numbers=numbers,
        **{m: [_floats(row) for row in out[m]] for m in ("A", "B", "C", "D")},
    )
    return result
