"""The discrete half of the numeric twin: ZOH in ``q``, the reference, the Diophantine equations.

What every design of the twin shares once its continuous inner closed loop is formed
(the rigid axis's, :mod:`symdesign.twin.design`, and a described plant's,
:mod:`symdesign.twin.described`): its transfer function from :func:`control.ss2tf`, its
zero-order-hold model in ``q = z^-1`` from :func:`control.sample_system`, the
q-transform of the reference samples, and the two Diophantine equations solved through
Sylvester (convolution) matrices with numpy.

Conventions (docs/method.md §2-§6): continuous polynomials in ``s`` are lists in
*descending* powers of ``s``; discrete polynomials in ``q = z^-1`` in *ascending* powers.

Examples
--------
>>> [float(c) for c in _sylvester(np.array([0.0, 1.0]), np.array([1.0, -1.0]), 0, 0).ravel()]
[0.0, 1.0, 1.0, -1.0]
"""

from __future__ import annotations

import math
from typing import Any

import control
import numpy as np

from symdesign.config import Config, Reference
from symdesign.errors import ConfigError, DegreeError, NotCoprimeError, ParameterError

#: Relative distance below which two roots count as one common root.
_COMMON_ROOT_RTOL = 1e-8
#: Relative size below which a leading numerator coefficient is round-off.
_LEADING_RTOL = 1e-9


def _tf_arrays(sys: control.StateSpace) -> tuple[np.ndarray, np.ndarray]:
    """Numerator and denominator of a SISO state space, descending powers.

    Parameters
    ----------
    sys : control.StateSpace

    Returns
    -------
    num, den : numpy.ndarray
        As returned by :func:`control.ss2tf`, scaled so that ``den`` is monic.
    """
    tf = control.ss2tf(sys)
    num = np.atleast_1d(np.asarray(tf.num[0][0], dtype=float))
    den = np.atleast_1d(np.asarray(tf.den[0][0], dtype=float))
    return num / den[0], den / den[0]


def _strip_leading(num: np.ndarray, den: np.ndarray) -> np.ndarray:
    """Drop round-off leading coefficients of a continuous numerator.

    A coefficient ``c_k`` of ``s^k`` is compared on the frequency scale of the
    loop: with ``rho`` the largest pole magnitude, ``|c_k| rho^k`` is round-off
    when it is below ``1e-9`` times the largest ``|c_j| rho^j``.  This is
    invariant under time scaling, unlike an absolute threshold.

    Parameters
    ----------
    num : numpy.ndarray
        Numerator, descending powers of ``s``.
    den : numpy.ndarray
        Denominator, descending powers of ``s``.

    Returns
    -------
    numpy.ndarray
        The numerator without its negligible leading coefficients (at least one
        coefficient is kept).
    """
    rho = max(float(np.max(np.abs(np.roots(den)))) if len(den) > 1 else 1.0, 1e-300)
    deg = len(num) - 1
    weighted = np.array([abs(c) * rho ** (deg - i) for i, c in enumerate(num)])
    scale = float(np.max(weighted)) if weighted.size else 0.0
    i = 0
    while i < len(num) - 1 and weighted[i] <= _LEADING_RTOL * scale:
        i += 1
    return num[i:]


def _zoh_q(sys: control.StateSpace, T: float) -> tuple[np.ndarray, np.ndarray]:
    """Zero-order-hold discretization as polynomials in ``q = z^-1``.

    Parameters
    ----------
    sys : control.StateSpace
        Continuous, strictly proper SISO system of order ``n``.
    T : float
        Sample time.

    Returns
    -------
    Np, Dp : numpy.ndarray
        Ascending powers of ``q``, both of length ``n + 1``, ``Dp[0] = 1`` and
        ``Np[0] = 0`` exactly.
    """
    n = sys.nstates
    sysd = control.sample_system(sys, T, method="zoh")
    Ad, Bd, Cd = (np.asarray(M, dtype=float) for M in (sysd.A, sysd.B, sysd.C))
    if not (np.all(np.isfinite(Ad)) and np.all(np.isfinite(Bd))):
        raise ParameterError(f"the numeric twin's ZOH discretization at T = {T:g} s is not finite "
                             "(e^{AT} overflows); give parameters within a few orders of magnitude "
                             "of the loop's time constants")
    # Dp = det(I - q Ad): the characteristic polynomial of Ad, coefficients from its
    # eigenvalues.  Np from the Markov parameters h_k = C Ad^(k-1) Bd, n_k =
    # sum_j d_j h_(k-j): converting the sampled state space with ss2tf would form
    # Np as a difference of two characteristic polynomials, which cancels when T
    # is short against the poles.
    Dp = np.real(np.poly(np.linalg.eigvals(Ad)))
    h, x = [], Bd
    for _ in range(n):
        h.append(float((Cd @ x)[0, 0]))
        x = Ad @ x
    Np = np.zeros(n + 1)
    for k in range(1, n + 1):
        Np[k] = sum(Dp[j] * h[k - 1 - j] for j in range(k))
    Dp[0] = 1.0
    return Np, Dp


# --------------------------------------------------------------------------- reference
def _reference_q(ref: Reference, T: float) -> tuple[np.ndarray, np.ndarray]:
    """q-transform ``Nr/Dr`` of the reference samples ``r_k = r(kT)``.

    Parameters
    ----------
    ref : Reference
        ``step`` ``A``, ``ramp`` ``A t`` or ``sine`` ``A sin(omega t)``; with
        ``round_digits = d`` every coefficient is rounded to ``d`` significant
        digits (``float(f"{x:.{d}g}")``), as the thesis does.
    T : float
        Sample time.

    Returns
    -------
    Nr, Dr : numpy.ndarray
        Ascending powers of ``q``.
    """
    if ref.kind == "step":
        Nr, Dr = [ref.amplitude], [1.0, -1.0]
    elif ref.kind == "ramp":
        Nr, Dr = [0.0, ref.amplitude * T], [1.0, -2.0, 1.0]
    else:
        wT = ref.omega * T
        Nr, Dr = [0.0, ref.amplitude * math.sin(wT)], [1.0, -2.0 * math.cos(wT), 1.0]
    d = ref.round_digits
    if d is not None:
        Nr = [float(f"{x:.{d}g}") for x in Nr]
        Dr = [float(f"{x:.{d}g}") for x in Dr]
    return np.array(Nr, dtype=float), np.array(Dr, dtype=float)


# --------------------------------------------------------------------------- Diophantine
def _degree(p: np.ndarray) -> int:
    """Degree of a polynomial given in ascending powers (trailing zeros ignored).

    Parameters
    ----------
    p : numpy.ndarray
        Coefficients, ascending powers.

    Returns
    -------
    int
        Index of the last non-zero coefficient (0 for the zero polynomial).
    """
    nz = np.flatnonzero(np.asarray(p))
    return int(nz[-1]) if nz.size else 0


def _convolution_matrix(p: np.ndarray, ncols: int, nrows: int) -> np.ndarray:
    """Matrix ``M`` with ``M @ x`` = coefficients of ``p * x`` (ascending powers).

    Parameters
    ----------
    p : numpy.ndarray
        Polynomial, ascending powers.
    ncols : int
        Number of coefficients of the unknown ``x`` (its degree + 1).
    nrows : int
        Number of product coefficients kept (rows); must cover ``deg p + ncols - 1``.

    Returns
    -------
    numpy.ndarray
        ``nrows x ncols`` Toeplitz block.
    """
    M = np.zeros((nrows, ncols))
    for j in range(ncols):
        seg = p[: max(0, min(len(p), nrows - j))]
        M[j:j + len(seg), j] = seg
    return M


def _sylvester(a: np.ndarray, b: np.ndarray, deg_x: int, deg_y: int) -> np.ndarray:
    """Sylvester matrix of ``a x + b y``, unknowns ``x`` then ``y`` (ascending).

    Parameters
    ----------
    a, b : numpy.ndarray
        Known polynomials, ascending powers.
    deg_x, deg_y : int
        Degrees of the unknowns ``x`` and ``y``.

    Returns
    -------
    numpy.ndarray
        ``(max(deg a + deg_x, deg b + deg_y) + 1) x (deg_x + deg_y + 2)`` matrix.
    """
    a = np.asarray(a, dtype=float)[: _degree(a) + 1]
    b = np.asarray(b, dtype=float)[: _degree(b) + 1]
    nrows = max(len(a) - 1 + deg_x, len(b) - 1 + deg_y) + 1
    return np.hstack([_convolution_matrix(a, deg_x + 1, nrows),
                      _convolution_matrix(b, deg_y + 1, nrows)])


def _roots_q(p: np.ndarray) -> np.ndarray:
    """Roots in ``q`` of a polynomial given in ascending powers of ``q``.

    Parameters
    ----------
    p : numpy.ndarray

    Returns
    -------
    numpy.ndarray
        Complex roots (``numpy.roots`` of the reversed coefficients).
    """
    p = np.asarray(p, dtype=float)[: _degree(p) + 1]
    return np.roots(p[::-1]) if len(p) > 1 else np.array([], dtype=complex)


def _common_root(a: np.ndarray, b: np.ndarray, rtol: float = _COMMON_ROOT_RTOL) -> complex | None:
    """A root shared by two polynomials, or ``None`` if they are coprime.

    Parameters
    ----------
    a, b : numpy.ndarray
        Polynomials, ascending powers of ``q``.
    rtol : float
        Two roots are one when ``|ra - rb| <= rtol * max(1, |ra|, |rb|)``.

    Returns
    -------
    complex or None
        The closest pair's root (the root of ``a``), when within tolerance.
    """
    ra, rb = _roots_q(a), _roots_q(b)
    best: tuple[float, complex] | None = None
    for x in ra:
        for y in rb:
            rel = abs(x - y) / max(1.0, abs(x), abs(y))
            if rel <= rtol and (best is None or rel < best[0]):
                best = (rel, complex(x))
    return None if best is None else best[1]


def _format_root(r: complex) -> str:
    """Text of a root, real when its imaginary part is negligible.

    Parameters
    ----------
    r : complex

    Returns
    -------
    str
        For example ``"1"`` or ``"0.5+0.2j"``.
    """
    if abs(r.imag) <= 1e-9 * max(1.0, abs(r)):
        return f"{r.real:.6g}"
    return f"{r.real:.6g}{r.imag:+.6g}j"


def _solve_diophantine(a: np.ndarray, b: np.ndarray, degrees: tuple[int, int] | None,
                       names: tuple[str, str, str, str]) -> tuple[np.ndarray, np.ndarray]:
    """Solve ``a x + b y = 1`` for polynomials ``x``, ``y`` (ascending powers of ``q``).

    Parameters
    ----------
    a, b : numpy.ndarray
        Known polynomials, ascending powers.
    degrees : tuple of int or None
        ``(deg x, deg y)``; ``None`` for the minimal degrees
        ``(deg b - 1, deg a - 1)``.
    names : tuple of str
        Names of ``a, b, x, y`` for error messages, e.g. ``("Np", "Dr", "N1", "Q1")``.

    Returns
    -------
    x, y : numpy.ndarray
        Coefficients, ascending powers, of lengths ``deg x + 1`` and ``deg y + 1``.
        The unique solution for a square system, the minimum-norm one when there
        are more unknowns than equations.

    Raises
    ------
    NotCoprimeError
        ``a`` and ``b`` share a root, so no solution exists.
    DegreeError
        The degrees give a system of rank below its number of equations.
    """
    na, nb, nx, ny = names
    a = np.asarray(a, dtype=float)
    b = np.asarray(b, dtype=float)
    da, db = _degree(a), _degree(b)
    min_x, min_y = max(db - 1, 0), max(da - 1, 0)
    dx, dy = (min_x, min_y) if degrees is None else degrees
    root = _common_root(a, b)
    if root is not None:
        raise NotCoprimeError(
            f"{na} and {nb} share the root q={_format_root(root)}; "
            f"{na} {nx} + {nb} {ny} = 1 has no solution for any degrees. "
            f"Change the design (gains, sample time or reference) so that {na} and {nb} "
            "have no common root.")
    S = _sylvester(a, b, dx, dy)
    neq, nunk = S.shape
    rhs = np.zeros(neq)
    rhs[0] = 1.0
    rank = int(np.linalg.matrix_rank(S))
    if rank < neq:
        raise DegreeError(
            f"deg {nx} = {dx}, deg {ny} = {dy} give {neq} equations in {nunk} unknowns "
            f"(rank {rank}) for {na} {nx} + {nb} {ny} = 1, which have no solution; "
            f"the minimal degrees are deg {nx} = {min_x}, deg {ny} = {min_y} "
            f"(deg {nx} < deg {nb} = {db}, deg {ny} < deg {na} = {da}), "
            "or raise both degrees together.")
    if neq == nunk:
        sol = np.linalg.solve(S, rhs)
    else:
        sol = np.linalg.lstsq(S, rhs, rcond=None)[0]
    return sol[: dx + 1], sol[dx + 1:]


# --------------------------------------------------------------------------- public
def _floats(x: Any) -> list[float]:
    """Plain list of Python floats.

    Parameters
    ----------
    x : array_like

    Returns
    -------
    list of float
    """
    return [float(v) for v in np.asarray(x, dtype=float).ravel()]


def outer_design(cl: control.StateSpace, cfg: Config) -> dict[str, Any]:
    """Everything of a design that follows from its inner closed loop ``cl`` (from ``r`` to
    the output ``y``): ``Tf``, its ZOH ``Np, Dp``, the reference's ``Nr, Dr`` and, for the
    deadbeat controller, ``N1, Q1, N2, Dc`` (``None`` otherwise), as plain lists.

    Examples
    --------
    >>> from symdesign.config import config_from_dict
    >>> cfg = config_from_dict({"plant": {"J": 1.0, "Fc": 0.0, "Fv": 0.0},
    ...                         "design": {"loop": "velocity", "Pv": 1.0, "sample_time": 0.1}})
    >>> out = outer_design(control.ss([[-1.0]], [[1.0]], [[1.0]], [[0.0]]), cfg)
    >>> [round(c, 6) for c in out["Np"]], [round(c, 6) for c in out["Dp"]]
    ([0.0, 0.095163], [1.0, -0.904837])
    """
    d = cfg.design
    T = float(d.sample_time)
    num, den = _tf_arrays(cl)
    num = _strip_leading(num, den)
    Np, Dp = _zoh_q(cl, T)
    Nr, Dr = _reference_q(cfg.reference, T)
    out: dict[str, Any] = {"Tf": {"num": _floats(num), "den": _floats(den)},
                           "Np": _floats(Np), "Dp": _floats(Dp), "Nr": _floats(Nr), "Dr": _floats(Dr),
                           "N1": None, "Q1": None, "N2": None, "Dc": None}
    if d.controller == "deadbeat":
        N1, Q1 = _solve_diophantine(Np, Dr, d.tracking_degrees, ("Np", "Dr", "N1", "Q1"))
        N2, Dc = _solve_diophantine(Np, Dp, d.feedback_degrees, ("Np", "Dp", "N2", "Dc"))
        out.update({"N1": _floats(N1), "Q1": _floats(Q1), "N2": _floats(N2), "Dc": _floats(Dc)})
    return out


def explicit_gains(cfg: Config) -> tuple[float, float | None]:
    """``(Pv, Pp)`` of the configuration (``Pp`` ``None`` for the velocity loop): the twin
    designs at given gains, never choosing them.

    Raises
    ------
    ConfigError
        ``Pv`` (or, in the position loop, ``Pp``) is not set.

    Examples
    --------
    >>> from symdesign.config import config_from_dict
    >>> explicit_gains(config_from_dict({"plant": {"J": 1.0, "Fc": 0.0, "Fv": 0.0},
    ...                                  "design": {"loop": "velocity", "Pv": 2.0}}))
    (2.0, None)
    """
    d = cfg.design
    if d.Pv is None or (d.loop == "position" and d.Pp is None):
        missing = "Pv" if d.Pv is None else "Pp"
        raise ConfigError(
            f"the numeric twin needs explicit gains: design.{missing} is not set; "
            "resolve the automatic gains first and pass them with cfg.with_gains(Pv=..., Pp=...)")
    return float(d.Pv), (float(d.Pp) if d.loop == "position" else None)
