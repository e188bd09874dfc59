"""Numeric twin: the same design, computed independently with python-control and numpy.

The symbolic path derives every quantity of a design in closed form and then
substitutes numbers.  This module computes the same quantities the ordinary
numeric way -- pole placement with :func:`control.acker`, an augmented state
space of the closed loop converted with :func:`control.ss2tf`, zero-order-hold
discretization with :func:`control.sample_system`, and Diophantine equations
solved through a Sylvester (convolution) matrix with numpy -- so that the two
results can be compared.  It shares nothing with the symbolic path except the
parsed configuration (:mod:`symdesign.config`) and the error types
(:mod:`symdesign.errors`); in particular it never imports SymPy.

Conventions (docs/method.md §2-§6):

* continuous polynomials in ``s`` are lists in *descending* powers of ``s``;
* discrete polynomials in ``q = z^-1`` are lists in *ascending* powers of ``q``
  (the ``q^0`` coefficient first).
"""

from __future__ import annotations

import math

import control
import numpy as np

from symdesign.config import LUGRE_VELOCITY_LOOP, Config, DesignOptions, Plant
from symdesign.errors import UnplaceableLoopError
from symdesign.twin.discrete import (  # noqa: F401 (_common_root, _sylvester: the tests' names here)
    _common_root,
    _floats,
    _reference_q,
    _solve_diophantine,
    _strip_leading,
    _sylvester,
    _tf_arrays,
    _zoh_q,
    explicit_gains,
    outer_design,
)

__all__ = ["numeric_design"]


# --------------------------------------------------------------------------- specs
#: The settling band of the ``exact`` settling rule (2 %).
_BAND = 0.02
# Samples per unit of normalized time of the grid that brackets the last band exit.
_GRID_PER_UNIT = 400


def _unit_step_error(zeta: float, t: float) -> float:
    """``y(t) - 1`` of ``1 / (s^2 + 2 zeta s + 1)`` from its state space and
    :func:`scipy.linalg.expm` (``y = C A^-1 (e^{At} - I) B``), not from a closed form."""
    from scipy.linalg import expm
    A = np.array([[0.0, 1.0], [-1.0, -2.0 * zeta]])
    B = np.array([0.0, 1.0])
    C = np.array([1.0, 0.0])
    return float(C @ np.linalg.solve(A, (expm(A * t) - np.eye(2)) @ B)) - 1.0


def _normalized_settling_time(zeta: float) -> float:
    """2 % settling time of ``1 / (s^2 + 2 zeta s + 1)``, the twin's own way.

    :func:`control.step_response` on a fine grid finds the last sample outside the
    band; :func:`scipy.optimize.brentq` on the matrix-exponential response polishes the
    crossing between it and the next sample.
    """
    from scipy.optimize import brentq
    sigma = zeta - math.sqrt(max(zeta * zeta - 1.0, 0.0))       # slowest decay rate
    horizon = (math.log(1.0 / _BAND) + 2.0) / sigma
    t = np.linspace(0.0, horizon, int(horizon * _GRID_PER_UNIT) + 1)
    _, y = control.step_response(control.tf([1.0], [1.0, 2.0 * zeta, 1.0]), T=t)
    outside = np.flatnonzero(np.abs(np.asarray(y) - 1.0) > _BAND)
    i = int(outside[-1])
    lo, hi = float(t[i]), float(t[i + 1])
    sign = 1.0 if _unit_step_error(zeta, lo) > 0 else -1.0
    return float(brentq(lambda x: sign * _unit_step_error(zeta, x) - _BAND, lo, hi,
                        xtol=1e-14, rtol=4 * np.finfo(float).eps))


def _spec(design: DesignOptions) -> tuple[float | None, float]:
    """Damping ratio and natural frequency from the specification.

    Parameters
    ----------
    design : DesignOptions
        Loop, method (``"settling"`` or ``"itae"``), settling rule, settling time
        ``Ts`` and percent overshoot.

    Returns
    -------
    zeta : float or None
        ``None`` for the (first-order) velocity loop.  Position loop:
        ``sqrt(ln(PO)^2 / (ln(PO)^2 + pi^2))`` for ``"settling"``, ``0.7`` for
        ``"itae"``.
    wn : float
        ``settling_rule = "thesis"``: velocity loop ``4/Ts`` (both methods); position
        loop ``-ln(PO sqrt(1 - zeta^2)) / (zeta Ts)`` for ``"settling"``, ``8/Ts`` for
        ``"itae"``.  ``settling_rule = "exact"``: velocity loop ``ln(50)/Ts``; position
        loop ``tau(zeta)/Ts``, ``tau`` the 2 % settling time of the prototype
        ``1/(s^2 + 2 zeta s + 1)``.
    """
    Ts = design.settling_time
    exact = design.settling_rule == "exact"
    if design.loop == "velocity":
        return None, (math.log(1.0 / _BAND) if exact else 4.0) / Ts
    if design.method == "itae":
        return 0.7, (_normalized_settling_time(0.7) if exact else 8.0) / Ts
    po = design.overshoot / 100.0
    lp2 = math.log(po) ** 2
    zeta = math.sqrt(lp2 / (lp2 + math.pi ** 2))
    if exact:
        return zeta, _normalized_settling_time(zeta) / Ts
    wn = -math.log(po * math.sqrt(1.0 - zeta ** 2)) / (zeta * Ts)
    return zeta, wn


def _target_den(loop: str, zeta: float | None, wn: float) -> np.ndarray:
    """Target characteristic polynomial, descending powers of ``s``.

    Parameters
    ----------
    loop : {"velocity", "position"}
    zeta : float or None
        Damping ratio (unused for the velocity loop).
    wn : float
        Natural frequency (rad/s).

    Returns
    -------
    numpy.ndarray
        ``[1, wn]`` (velocity) or ``[1, 2 zeta wn, wn^2]`` (position).
    """
    if loop == "velocity":
        return np.array([1.0, wn])
    assert zeta is not None
    return np.array([1.0, 2.0 * zeta * wn, wn ** 2])


# --------------------------------------------------------------------------- models
def _design_damping(plant: Plant, design: DesignOptions) -> float:
    """Linear damping ``Fm`` of the design model at ``v = 0``.

    Parameters
    ----------
    plant : Plant
    design : DesignOptions

    Returns
    -------
    float
        ``Fv`` for friction ``"omit"``, ``Fc lam + Fv`` for ``"tanh"``.
    """
    if design.friction == "tanh":
        return plant.Fc * design.lam + plant.Fv
    return plant.Fv


def _plant_matrices(loop: str, J: float, F: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """State-space matrices of the linear plant ``J q'' + F q' = u``.

    Parameters
    ----------
    loop : {"velocity", "position"}
        Velocity loop: state ``v``.  Position loop: states ``(q, v)``.
    J : float
        Inertia.
    F : float
        Linear damping.

    Returns
    -------
    A, B, C : numpy.ndarray
        ``A = [[-F/J]], B = [[1/J]], C = [[1]]`` or
        ``A = [[0, 1], [0, -F/J]], B = [[0], [1/J]], C = [[1, 0]]``.
    """
    if loop == "velocity":
        return np.array([[-F / J]]), np.array([[1.0 / J]]), np.array([[1.0]])
    A = np.array([[0.0, 1.0], [0.0, -F / J]])
    B = np.array([[0.0], [1.0 / J]])
    C = np.array([[1.0, 0.0]])
    return A, B, C


def _lugre_field(plant: Plant):
    """LuGre's ``x' = f(x, u)``, ``x = (q, v, z)``, in plain floats.

    ``z' = v - sigma0 |v| z / g(v)`` with ``g(v) = Fc + (Fs - Fc) exp(-(v/vs)^2)``;
    ``g = Fc`` when the true plant gives no ``Fs``, ``vs`` (they do not enter the
    linearization at rest).
    """
    J, Fc, Fv = plant.J, plant.Fc, plant.Fv
    s0, s1 = float(plant.sigma0), float(plant.sigma1)

    def g(v: float) -> float:
        if plant.Fs is None or plant.vs is None:
            return Fc
        return Fc + (plant.Fs - Fc) * math.exp(-((v / plant.vs) ** 2))

    def f(x: np.ndarray, u: float) -> np.ndarray:
        q, v, z = x
        zdot = v - s0 * abs(v) * z / g(v)
        return np.array([v, (u - s0 * z - s1 * zdot - Fv * v) / J, zdot])
    return f


def _lugre_matrices(loop: str, plant: Plant) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The LuGre design model: a numeric Jacobian at rest, restricted to ``z = q``.

    Central differences of :func:`_lugre_field` at ``x = 0, u = 0``, one coordinate at a
    time.  Along each such line ``|v| z`` is zero, so the field is linear there and the
    differences are exact up to rounding (the kink of ``|v|`` is never crossed with a
    non-zero ``z``).  Rows ``q`` and ``z`` of ``(A, B)`` agree (``q - z`` is a
    constant of the linear motion); on the invariant subspace ``z = q`` the model in
    ``(q, v)`` is ``x3 = M x2`` with ``M = [[1, 0], [0, 1], [1, 0]]``:
    ``A2 = M^+ A3 M``, ``B2 = M^+ B3``.

    Raises
    ------
    UnplaceableLoopError
        For the velocity loop (its integrator cancels the plant's zero at ``s = 0``).
    """
    if loop == "velocity":
        raise UnplaceableLoopError(LUGRE_VELOCITY_LOOP)
    f = _lugre_field(plant)
    x0 = np.zeros(3)
    h = 1e-3
    A3 = np.zeros((3, 3))
    for i in range(3):
        e = np.zeros(3)
        e[i] = h
        A3[:, i] = (f(x0 + e, 0.0) - f(x0 - e, 0.0)) / (2 * h)
    B3 = ((f(x0, h) - f(x0, -h)) / (2 * h)).reshape(3, 1)
    M = np.array([[1.0, 0.0], [0.0, 1.0], [1.0, 0.0]])
    if not (np.allclose(A3[0], A3[2], rtol=1e-12, atol=0) and B3[0, 0] == B3[2, 0]):
        raise ArithmeticError("q - z is not a constant of the LuGre linearization")  # pragma: no cover
    Mp = np.linalg.pinv(M)
    return Mp @ A3 @ M, Mp @ B3, np.array([[1.0, 0.0]])


def _state_gains(A: np.ndarray, B: np.ndarray, target: np.ndarray) -> np.ndarray:
    """State-feedback gain row ``K`` with ``eig(A - B K)`` = roots of ``target``.

    Uses Ackermann's formula (:func:`control.acker`), which, unlike
    :func:`control.place`, accepts repeated poles.

    Parameters
    ----------
    A, B : numpy.ndarray
        Single-input state-space matrices.
    target : numpy.ndarray
        Desired characteristic polynomial, descending powers of ``s``.

    Returns
    -------
    numpy.ndarray
        1-D gain vector, one entry per state (state order of ``A``).
    """
    poles = np.roots(target)
    return np.asarray(control.acker(A, B, poles), dtype=float).ravel()


def _closed_loop(loop: str, A: np.ndarray, B: np.ndarray, K: np.ndarray,
                 Pv: float, Pp: float | None) -> control.StateSpace:
    """Augmented state space of the inner loop, from its command to its output.

    Velocity loop (states ``v, w``): ``u = w - K v``, ``w' = Pv (rv - v)``,
    input ``rv``, output ``v``.  Position loop (states ``q, v, w``):
    ``u = w - K2 q - K1 v``, ``w' = Pv (rv - v)``, ``rv = Pp (rp - q)``, input
    ``rp``, output ``q``.

    Parameters
    ----------
    loop : {"velocity", "position"}
    A, B : numpy.ndarray
        Plant matrices that form the loop (design model, or viscous-only part).
    K : numpy.ndarray
        State-feedback gains (computed on the design model).
    Pv : float
        Integral gain of the velocity loop.
    Pp : float or None
        Proportional gain of the position loop (position loop only).

    Returns
    -------
    control.StateSpace
        Continuous closed loop with one input and one output.
    """
    n = A.shape[0]
    cv = np.zeros((1, n))
    cv[0, n - 1] = 1.0                      # velocity is the last plant state
    Acl = np.zeros((n + 1, n + 1))
    Acl[:n, :n] = A - B @ K.reshape(1, n)
    Acl[:n, n:] = B
    Bcl = np.zeros((n + 1, 1))
    Ccl = np.zeros((1, n + 1))
    if loop == "velocity":
        Acl[n, :n] = -Pv * cv
        Bcl[n, 0] = Pv
        Ccl[0, :n] = cv
    else:
        assert Pp is not None
        cq = np.zeros((1, n))
        cq[0, 0] = 1.0
        Acl[n, :n] = -Pv * cv - Pv * Pp * cq
        Bcl[n, 0] = Pv * Pp
        Ccl[0, :n] = cq
    return control.ss(Acl, Bcl, Ccl, np.zeros((1, 1)))


def numeric_design(cfg: Config) -> dict:
    """Compute a design numerically, independently of the symbolic derivation.

    Gains come from :func:`control.acker` on the linearized design model (for
    ``friction = "lugre"`` a finite-difference Jacobian of LuGre at rest restricted to
    ``z = q``, :func:`_lugre_matrices`), the
    inner closed loop from an augmented state space converted with
    :func:`control.ss2tf`, its zero-order-hold model from
    :func:`control.sample_system`, and the deadbeat polynomials from Sylvester
    matrices solved with numpy.

    Parameters
    ----------
    cfg : Config
        A validated configuration with explicit gains: ``cfg.design.Pv`` always,
        ``cfg.design.Pp`` for the position loop (resolve automatic gains first and
        pass them with :meth:`Config.with_gains`).

    Returns
    -------
    dict
        Plain data (floats, lists, bools, ``None``) with the keys

        ``zeta``, ``wn``
            Damping ratio (``None`` for the velocity loop) and natural frequency.
        ``K``
            State-feedback gains: ``[K]`` (velocity) or ``[K1, K2]`` (position;
            ``K1`` on ``v``, ``K2`` on ``q``).
        ``Pv``, ``Pp``
            The loop gains (``Pp`` is ``None`` for the velocity loop).
        ``target``
            ``{"den": [...]}``, target characteristic polynomial, descending ``s``.
        ``Tf``
            ``{"num": [...], "den": [...]}``, inner closed loop from its command to
            its output, descending ``s``, ``den`` monic.  Formed on the design
            model, or with ``deadbeat_model = "viscous"`` on the viscous-only
            plant with the design-model gains.
        ``Np``, ``Dp``
            ZOH model of ``Tf`` in ``q = z^-1``, ascending powers, ``Dp[0] = 1``.
        ``Nr``, ``Dr``
            q-transform of the reference samples, ascending powers.
        ``N1``, ``Q1``, ``N2``, ``Dc``
            Deadbeat solutions of ``Np N1 + Dr Q1 = 1`` and
            ``Np N2 + Dp Dc = 1`` (ascending powers); ``None`` for
            ``controller = "pole_placement"``.
        ``controllable``, ``observable``
            Rank tests on the linearized design model.
        ``T``
            The sample time.

        A described plant (``plant.structure`` not ``rigid``) is designed by
        :func:`symdesign.twin.described.described_design`: the same keys, ``K`` over
        the feedback states, and ``states``, those states in ``K``'s order.

    Raises
    ------
    ConfigError
        ``Pv`` (or ``Pp`` for the position loop) is not set, or a described plant's
        loop cannot be designed (:func:`symdesign.twin.described.described_design`).
    NotCoprimeError
        ``Np`` shares a root with ``Dr`` or ``Dp``.
    DegreeError
        Requested Diophantine degrees admit no solution.

    Examples
    --------
    The thesis's velocity loop (``tanh`` model, ``Pv = 50.975``, unit step):

    >>> from symdesign.config import config_from_dict
    >>> cfg = config_from_dict({"plant": {"J": 0.0023, "Fc": 0.28, "Fv": 0.0176},
    ...                         "design": {"loop": "velocity", "Pv": 50.975, "settling_rule": "thesis"}})
    >>> out = numeric_design(cfg)
    >>> out["wn"], round(out["K"][0], 4)
    (400.0, 0.3424)
    >>> [round(c, 1) for c in out["Tf"]["den"]], round(out["Tf"]["num"][0], 1)
    ([1.0, 400.0, 22163.0], 22163.0)
    >>> [round(c, 5) for c in out["Np"]], [round(c, 6) for c in out["Dp"]]
    ([0.0, 0.3663, 0.10186], [1.0, -0.550152, 0.018316])
    >>> [round(c, 6) for c in out["N1"]], [round(c, 6) for c in out["Q1"]]
    ([2.136004], [1.0, 0.217583])
    >>> [round(c, 6) for c in out["N2"]], [round(c, 6) for c in out["Dc"]]
    ([0.978857, -0.03445], [1.0, 0.191597])
    """
    d, p = cfg.design, cfg.plant
    if not p.is_rigid:
        from symdesign.twin.described import described_design
        return described_design(cfg)
    Pv, Pp = explicit_gains(cfg)
    T = float(d.sample_time)

    zeta, wn = _spec(d)
    target = _target_den(d.loop, zeta, wn)

    if d.friction == "lugre":
        A, B, C = _lugre_matrices(d.loop, p)
    else:
        A, B, C = _plant_matrices(d.loop, p.J, _design_damping(p, d))
    K = _state_gains(A, B, target)
    controllable = bool(np.linalg.matrix_rank(control.ctrb(A, B)) == A.shape[0])
    observable = bool(np.linalg.matrix_rank(control.obsv(A, C)) == A.shape[0])

    if d.deadbeat_model == "design":
        A_loop, B_loop = A, B
    else:
        A_loop, B_loop, _ = _plant_matrices(d.loop, p.J, p.Fv)
    cl = _closed_loop(d.loop, A_loop, B_loop, K, Pv, Pp)

    # Gains in the documented order: velocity [K]; position [K1 (on v), K2 (on q)].
    gains = [float(K[0])] if d.loop == "velocity" else [float(K[1]), float(K[0])]

    return {
        "zeta": None if zeta is None else float(zeta),
        "wn": float(wn),
        "K": gains,
        "Pv": Pv,
        "Pp": Pp,
        "target": {"den": _floats(target)},
        **outer_design(cl, cfg),
        "controllable": controllable,
        "observable": observable,
        "T": T,
    }
