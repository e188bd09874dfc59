"""Robustness margins of a design's loops, and the stability of its deadbeat compensator.

Three loops, each a rational loop transfer ``L = B/A`` built from the evaluated closed
forms (docs/margins.md gives every definition):

* ``outer``: the sampled outer loop broken at the command ``c``, the deadbeat
  feedback ``N2/Dc`` against the ZOH plant ``Np/Dp``: ``L(q) = Np N2 / (Dp Dc)`` with
  ``q = z^-1 = e^{-j w T}``.  Pole placement has no outer feedback, so no outer margins.
* ``inner``: the continuous inner loop broken at the motor force ``u``:
  ``L(s) = (K s + Pv) / (s (J s + d))`` (velocity loop) or
  ``(K1 s^2 + (K2 + Pv) s + Pv Pp) / (s (J s^2 + d s + k))`` (position loop), whose
  characteristic polynomial ``A + B`` is ``J`` times the denominator of ``Tf``.
* ``inner_digital``: the generated digital inner loop (forward Euler at ``Ti``) against
  the plant sampled with a zero-order hold at ``Ti``, broken at ``u``.

The margins come from exact crossings: on the unit circle every ``|P(e^{j theta})|^2``
and ``Re``/``Im`` of ``P conj(Q)`` is a polynomial in ``x = cos(theta)`` (a Chebyshev
series), on the imaginary axis a polynomial in ``y = w^2``; the crossings and the
stationary points of ``|S|`` and ``|T|`` are the real roots of such polynomials in their
interval, each polished on the rational function itself.

Examples
--------
>>> from symdesign.config import config_from_dict
>>> from symdesign.designs.evaluate import design
>>> cfg = config_from_dict({"plant": {"J": 0.0023, "Fc": 0.28, "Fv": 0.0176},
...                         "design": {"loop": "velocity", "Pv": 50.975, "settling_rule": "thesis"}})
>>> m = design_margins(design(cfg))
>>> round(m["outer"].gain_margin, 4), round(m["outer"].modulus_margin, 4)   # GM at w = pi/T
(4.732, 0.7868)
>>> m["inner"].gain_margin is None        # the continuous velocity loop has no phase crossover
True
>>> controller_stable(design(cfg))
True
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass
from typing import Any

import numpy as np
from numpy.polynomial import Chebyshev, Polynomial

__all__ = ["LoopTransfer", "Margins", "MARGIN_KEYS", "LOOPS", "BANDWIDTH_DROP_DB", "loop_margins",
           "outer_loop", "inner_loop", "inner_loop_digital", "described_inner_loops",
           "state_feedback_law", "design_loops", "design_margins",
           "controller_poles", "controller_stable", "robustness", "batch_margins"]

#: The keys of one loop's margins, in the order they are printed.
MARGIN_KEYS = ("gain_margin", "gain_margin_frequency", "phase_margin", "phase_margin_frequency",
               "modulus_margin", "modulus_margin_frequency", "delay_margin", "peak_sensitivity",
               "peak_complementary_sensitivity", "bandwidth")
#: The loops of ``design --json``'s ``"margins"``.
LOOPS = ("outer", "inner", "inner_digital")
#: The closed-loop bandwidth is where ``|T|`` first falls this far below its value at ``w = 0``
#: (python-control's ``bandwidth`` uses the same ``10^(-3/20)``).
BANDWIDTH_DROP_DB = -3.0
#: A root counts as real when its imaginary part is below this (relative to 1 + |root|).
_REAL_ROOT = 1e-6
#: Grid points per loop that back up the stationary points of ``|S|``, ``|T|`` (a safety net).
_GRID = 512


@dataclass(frozen=True)
class LoopTransfer:
    """A SISO loop transfer ``L = num/den``.

    Continuous (``dt is None``): coefficients in descending powers of ``s``.  Sampled
    (``dt`` the sample time): coefficients in ascending powers of ``q = z^-1``, both of
    one length (so they are also descending powers of ``z``: ``control.tf(num, den, dt)``).
    """

    num: tuple[float, ...]
    den: tuple[float, ...]
    dt: float | None = None

    @property
    def nyquist(self) -> float | None:
        """The highest frequency of a sampled loop, ``pi / dt`` (``None`` when continuous)."""
        return None if self.dt is None else math.pi / self.dt

    def response(self, w) -> np.ndarray:
        """``L(j w)`` or ``L(e^{j w dt})`` at the frequencies ``w`` (rad/s)."""
        w = np.asarray(w, dtype=float)
        with np.errstate(divide="ignore", invalid="ignore"):     # a pole on the axis: inf
            if self.dt is None:
                s = 1j * w
                return np.polyval(self.num, s) / np.polyval(self.den, s)
            q = np.exp(-1j * w * self.dt)
            P = np.polynomial.polynomial.polyval
            return P(q, self.num) / P(q, self.den)

    def closed_loop_poles(self) -> np.ndarray:
        """The roots of ``den + num`` (in ``s``, or in ``z``)."""
        num, den = np.asarray(self.num, float), np.asarray(self.den, float)
        n = max(len(num), len(den))
        side = (lambda k: (n - k, 0)) if self.dt is None else (lambda k: (0, n - k))
        chi = np.trim_zeros(np.pad(num, side(len(num))) + np.pad(den, side(len(den))), "f")
        return np.roots(chi) if len(chi) > 1 else np.array([])

    def closed_loop_stable(self) -> bool:
        """All closed-loop poles in the open left half plane (inside the unit circle)."""
        p = self.closed_loop_poles()
        return bool(np.all(p.real < 0)) if self.dt is None else bool(np.all(np.abs(p) < 1))

    def tf(self):
        """The loop as a :class:`control.TransferFunction` (continuous, or with ``dt``)."""
        import control
        if self.dt is None:
            return control.tf(list(self.num), list(self.den))
        return control.tf(list(self.num), list(self.den), self.dt)


@dataclass(frozen=True)
class Margins:
    """One loop's margins (docs/margins.md); ``None`` where the quantity does not exist.

    Frequencies in rad/s, the phase margin in degrees, the delay margin in seconds; the
    gain margin, the modulus margin and the peaks as plain ratios (not dB).
    """

    gain_margin: float | None
    gain_margin_frequency: float | None
    phase_margin: float | None
    phase_margin_frequency: float | None
    modulus_margin: float | None
    modulus_margin_frequency: float | None
    delay_margin: float | None
    peak_sensitivity: float | None
    peak_complementary_sensitivity: float | None
    bandwidth: float | None

    def to_dict(self) -> dict[str, float | None]:
        """The ten keys of :data:`MARGIN_KEYS`."""
        return asdict(self)

    @classmethod
    def none(cls) -> Margins:
        """A loop that does not exist: every value ``None``."""
        return cls(**dict.fromkeys(MARGIN_KEYS))


# ------------------------------------------------------------------ the two domains
class _Circle:
    """The unit circle ``q = e^{-j theta}``, ``theta = w dt`` in ``[0, pi]``, as ``x = cos theta``."""

    def __init__(self, dt: float):
        self.dt = dt

    @staticmethod
    def _cross(p1, p2) -> np.ndarray:
        return np.correlate(np.asarray(p1, float), np.asarray(p2, float), "full")

    def mod2(self, p) -> Chebyshev:
        """``|p|^2`` as a Chebyshev series in ``x``."""
        return self.re(p, p)

    def re(self, p1, p2) -> Chebyshev:
        """``Re(p1 conj(p2))`` in ``x``: ``c_0 + sum (c_k + c_-k) T_k(x)``."""
        c, m = self._cross(p1, p2), len(p2) - 1
        pos, neg = c[m:], c[:m + 1][::-1]
        n = max(len(pos), len(neg))
        pos, neg = np.pad(pos, (0, n - len(pos))), np.pad(neg, (0, n - len(neg)))
        coef = pos + neg
        coef[0] = pos[0]
        return Chebyshev(coef)

    def im(self, p1, p2) -> Chebyshev:
        """``Im(p1 conj(p2)) / sin(theta)`` up to sign, in ``x``: ``sum (c_k - c_-k) U_{k-1}(x)``."""
        c, m = self._cross(p1, p2), len(p2) - 1
        pos, neg = c[m:], c[:m + 1][::-1]
        n = max(len(pos), len(neg))
        d = np.pad(pos, (0, n - len(pos))) - np.pad(neg, (0, n - len(neg)))
        out = Chebyshev([0.0])
        for k in range(1, n):
            if d[k]:
                out = out + d[k] * _chebyshev_u(k - 1)
        return out

    def frequencies(self, roots) -> np.ndarray:
        """Real roots ``x`` in ``[-1, 1]`` as frequencies ``arccos(x) / dt``."""
        x = _real_roots(roots)
        x = x[(x >= -1 - 1e-9) & (x <= 1 + 1e-9)]
        return np.arccos(np.clip(x, -1.0, 1.0)) / self.dt

    def ends(self) -> list[float]:
        """``w = 0`` and the Nyquist frequency (``theta = 0, pi``: always stationary, always real)."""
        return [0.0, math.pi / self.dt]

    def grid(self) -> np.ndarray:
        return np.linspace(0.0, math.pi / self.dt, _GRID)

    def upper(self) -> float:
        return math.pi / self.dt


class _Axis:
    """The imaginary axis ``s = j w``, ``w >= 0``, as ``y = (w / w0)^2`` (``w0`` a scale)."""

    def __init__(self, w0: float):
        self.w0 = w0

    def _parts(self, p) -> tuple[Polynomial, Polynomial]:
        """``p(j w) = E(y) + j (w / w0) O(y)`` for ``p`` descending in ``s``, scaled by ``w0``."""
        a = np.asarray(p, float)[::-1] * self.w0 ** np.arange(len(p))    # ascending in s/w0
        sign = (-1.0) ** np.arange((len(a) + 1) // 2)
        return Polynomial(a[0::2] * sign[:len(a[0::2])]), Polynomial(a[1::2] * sign[:len(a[1::2])])

    def mod2(self, p) -> Polynomial:
        even, odd = self._parts(p)
        return even * even + Polynomial([0.0, 1.0]) * odd * odd

    def re(self, p1, p2) -> Polynomial:
        E1, O1 = self._parts(p1)
        E2, O2 = self._parts(p2)
        return E1 * E2 + Polynomial([0.0, 1.0]) * O1 * O2

    def im(self, p1, p2) -> Polynomial:
        E1, O1 = self._parts(p1)
        E2, O2 = self._parts(p2)
        return O1 * E2 - E1 * O2

    def frequencies(self, roots) -> np.ndarray:
        y = _real_roots(roots)
        y = y[y >= -1e-12]
        return self.w0 * np.sqrt(np.clip(y, 0.0, None))

    def ends(self) -> list[float]:
        return [0.0]

    def grid(self) -> np.ndarray:
        return self.w0 * np.logspace(-4, 4, _GRID)

    def upper(self) -> float:
        return math.inf


def _chebyshev_u(n: int) -> Chebyshev:
    """The Chebyshev polynomial of the second kind ``U_n`` in the ``T`` basis."""
    coef = np.zeros(n + 1)
    coef[n % 2::2] = 2.0
    if n % 2 == 0:
        coef[0] = 1.0
    return Chebyshev(coef)


def _real_roots(roots) -> np.ndarray:
    r = np.asarray(roots, dtype=complex)
    return np.sort(r[np.abs(r.imag) <= _REAL_ROOT * (1.0 + np.abs(r.real))].real)


def _roots(poly) -> np.ndarray:
    """Roots of a Chebyshev series or polynomial; none when it is identically zero."""
    coef = np.asarray(poly.coef, float)
    scale = np.max(np.abs(coef)) if coef.size else 0.0
    if scale == 0.0 or not np.isfinite(scale):
        return np.array([])
    coef = coef / scale
    coef[np.abs(coef) < 1e-15] = 0.0
    coef = np.trim_zeros(coef, "b")
    if len(coef) < 2:
        return np.array([])
    return type(poly)(coef).roots()


def _polish(f, w: float, upper: float) -> float:
    """``w`` moved to the sign change of ``f`` nearby (``brentq``), or kept when there is none."""
    from scipy.optimize import brentq
    # Widening brackets: a root of the polynomial near a cluster (a sampled loop's poles
    # near z = 1 put its crossings near x = 1) can be off by a percent before polishing.
    for rel in (1e-9, 1e-7, 1e-5, 1e-3, 1e-2, 5e-2):
        lo, hi = max(0.0, w * (1 - rel)), min(upper, w * (1 + rel)) if w > 0 else rel
        try:
            flo, fhi = f(lo), f(hi)
        except (FloatingPointError, ZeroDivisionError):
            return w
        if np.isfinite(flo) and np.isfinite(fhi) and flo * fhi < 0:
            try:
                return float(brentq(f, lo, hi, xtol=1e-15 * max(1.0, w), rtol=4 * np.finfo(float).eps))
            except ValueError:                # a NaN inside the bracket (a pole): keep the root
                return w
    return w


def _maximum(domain, ratio_num, ratio_den, g, upper) -> tuple[float, float | None]:
    """``max_w |g(w)|`` of ``g = N/D`` and where: stationary points of ``|N|^2 / |D|^2``,
    the ends, a grid polished by a bounded search; ``(sup, None)`` at ``w -> infinity``."""
    from scipy.optimize import minimize_scalar
    P, Q = domain.mod2(ratio_num), domain.mod2(ratio_den)
    crit = P.deriv() * Q - P * Q.deriv()
    cands = list(domain.frequencies(_roots(crit))) + domain.ends()
    grid = domain.grid()
    with np.errstate(all="ignore"):
        vals = np.abs(g(grid))
    if np.any(np.isfinite(vals)):
        i = int(np.nanargmax(np.where(np.isfinite(vals), vals, -np.inf)))
        lo, hi = grid[max(i - 1, 0)], grid[min(i + 1, len(grid) - 1)]
        if hi > lo:
            res = minimize_scalar(lambda w: -abs(g(w)), bounds=(lo, hi), method="bounded",
                                  options={"xatol": 1e-12 * hi})
            cands.append(float(res.x))
        cands.append(float(grid[i]))
    cands = [w for w in cands if 0.0 <= w <= upper]
    with np.errstate(all="ignore"):
        mags = [abs(complex(g(w))) for w in cands]
    best, where = -math.inf, None
    for w, m in zip(cands, mags):
        if np.isfinite(m) and m > best:
            best, where = m, w
    if math.isinf(upper):
        # Continuous: the limit at w -> infinity (the ratio of the leading coefficients).
        lim = _limit_at_infinity(ratio_num, ratio_den)
        if lim > best * (1 + 1e-12):
            return lim, None
    return best, where


def _limit_at_infinity(num, den) -> float:
    num, den = np.trim_zeros(np.asarray(num, float), "f"), np.trim_zeros(np.asarray(den, float), "f")
    if len(num) < len(den):
        return 0.0
    if len(num) > len(den):
        return math.inf
    return abs(num[0] / den[0])


# ------------------------------------------------------------------ the margins
def loop_margins(loop: LoopTransfer) -> Margins:
    """Gain, phase, modulus and delay margins, peaks of ``|S|`` and ``|T|``, bandwidth of ``T``.

    Definitions (docs/margins.md), as python-control's ``stability_margins`` chooses them:

    * gain margin ``1/|L|`` at a phase crossover (``L`` real and ``<= 0``, ``L`` finite),
      the one whose logarithm is nearest 0 (the smallest change of gain, up or down,
      that reaches ``-1``), with its frequency;
    * phase margin ``arg L + 180`` (in ``[-180, 180)`` degrees) at a gain crossover
      ``|L| = 1``, the smallest in magnitude, with its frequency;
    * modulus margin ``min |1 + L| = 1 / max |S|``, with its frequency;
    * delay margin ``min`` over gain crossovers of ``(PM mod 360)`` in radians over the
      crossover frequency, seconds (``0`` when the closed loop is unstable; ``None``
      without a gain crossover: no delay reaches ``-1``);
    * ``peak_sensitivity = max |S|``, ``peak_complementary_sensitivity = max |T|`` with
      ``S = 1/(1 + L)``, ``T = L/(1 + L)``;
    * ``bandwidth``: the lowest frequency where ``|T|`` falls to ``-3 dB`` below ``|T(0)|``.

    Examples
    --------
    >>> L = LoopTransfer(num=(1.0,), den=(1.0, 2.0, 2.0, 0.0))           # 1 / (s (s^2 + 2 s + 2))
    >>> m = loop_margins(L)
    >>> round(m.gain_margin, 6), round(m.gain_margin_frequency, 6)        # 1/|L| at w = sqrt(2)
    (4.0, 1.414214)
    >>> round(m.phase_margin, 3), m.delay_margin > 0
    (60.493, True)
    """
    num, den = np.asarray(loop.num, float), np.asarray(loop.den, float)
    n = max(len(num), len(den))
    if loop.dt is None:
        num, den = np.pad(num, (n - len(num), 0)), np.pad(den, (n - len(den), 0))
        domain: Any = _Axis(_frequency_scale(num, den))
    else:
        num, den = np.pad(num, (0, n - len(num))), np.pad(den, (0, n - len(den)))
        domain = _Circle(loop.dt)
    upper = domain.upper()
    chi = num + den
    L = loop.response

    def S(w):
        return _evaluate(loop, den, w) / _evaluate(loop, chi, w)

    def Tc(w):
        return _evaluate(loop, num, w) / _evaluate(loop, chi, w)

    with np.errstate(all="ignore"):
        # Gain crossovers: |B|^2 - |A|^2 = 0.
        mag = domain.mod2(num) - domain.mod2(den)
        wc = [_polish(lambda w: abs(L(w)) - 1.0, w, upper) for w in domain.frequencies(_roots(mag))]
        wc = sorted({w for w in wc if 0.0 < w <= upper and abs(abs(L(w)) - 1.0) < 1e-6})
        # Phase crossovers: Im(B conj A) = 0 (and theta = 0, pi on the circle, w = 0 on the axis).
        w180 = list(domain.frequencies(_roots(domain.im(num, den)))) + domain.ends()
        w180 = [_polish(lambda w: float(np.imag(L(w))) / max(abs(L(w)), 1e-300), w, upper)
                if 0.0 < w < upper else w for w in w180]
        crossings = []
        pole = 1e-12 * float(np.sum(np.abs(den)))
        for w in sorted(set(w180)):
            if abs(complex(_evaluate(loop, den, w))) <= pole:
                continue                       # a pole of L on the axis (z = 1, s = 0): not finite
            Lw = complex(L(w))
            if 0.0 <= w <= upper and np.isfinite(Lw) and Lw.real <= 0 and abs(Lw.imag) <= 1e-7 * abs(Lw) \
                    and abs(Lw) > 0:
                crossings.append((w, 1.0 / abs(Lw)))

        gm = gmw = None
        if crossings:
            gmw, gm = min(crossings, key=lambda c: abs(math.log(c[1])))
        pm = pmw = dm = None
        if wc:
            pms = [float(np.remainder(np.angle(complex(L(w)), deg=True), 360.0) - 180.0) for w in wc]
            i = int(np.argmin(np.abs(pms)))
            pm, pmw = pms[i], wc[i]
            stable = loop.closed_loop_stable()
            dm = 0.0 if not stable else min(math.radians(p % 360.0) / w for p, w in zip(pms, wc))
        ms, msw = _maximum(domain, den, chi, S, upper)
        mt, _ = _maximum(domain, num, chi, Tc, upper)
        bw = _bandwidth(domain, num, chi, Tc, upper)
    return Margins(
        gain_margin=_num(gm), gain_margin_frequency=_num(gmw), phase_margin=_num(pm),
        phase_margin_frequency=_num(pmw),
        modulus_margin=_num(1.0 / ms) if ms and math.isfinite(ms) else (0.0 if math.isinf(ms) else None),
        modulus_margin_frequency=_num(msw), delay_margin=_num(dm),
        peak_sensitivity=_num(ms), peak_complementary_sensitivity=_num(mt), bandwidth=_num(bw))


def _evaluate(loop: LoopTransfer, p, w):
    """The polynomial ``p`` (of ``loop``'s convention) at the frequencies ``w``."""
    w = np.asarray(w, dtype=float)
    if loop.dt is None:
        return np.polyval(p, 1j * w)
    return np.polynomial.polynomial.polyval(np.exp(-1j * w * loop.dt), p)


def _num(x) -> float | None:
    return None if x is None or not math.isfinite(x) else float(x)


def _frequency_scale(num, den) -> float:
    """A characteristic frequency of a continuous loop: the geometric mean of its nonzero
    poles' and zeros' magnitudes (1 when it has none)."""
    mags = []
    for p in (num, den):
        p = np.trim_zeros(np.asarray(p, float), "f")
        if len(p) > 1:
            r = np.abs(np.roots(p))
            mags.extend(r[r > 1e-9 * r.max(initial=0.0)])
    return float(np.exp(np.mean(np.log(mags)))) if mags else 1.0


def _bandwidth(domain, num, chi, Tc, upper) -> float | None:
    """The lowest ``w > 0`` where ``|T|`` falls below ``|T(0)| 10^(-3/20)`` (``None``: never)."""
    T0 = abs(complex(Tc(0.0)))
    if not (T0 > 0 and math.isfinite(T0)):
        return None
    g = T0 * 10 ** (BANDWIDTH_DROP_DB / 20)
    poly = domain.mod2(num) - domain.mod2(chi) * g ** 2
    for w in domain.frequencies(_roots(poly)):
        w = _polish(lambda v: abs(Tc(v)) - g, w, upper)
        if 0.0 < w <= upper and abs(Tc(min(w * (1 + 1e-6), upper))) < g:
            return float(w)
    return None



# ------------------------------------------------------------------ the loops of a design
def outer_loop(Np, Dp, N2, Dc, T: float) -> LoopTransfer:
    """``L(q) = Np N2 / (Dp Dc)``: the deadbeat feedback against the ZOH plant, broken at ``c``.

    Examples
    --------
    >>> L = outer_loop([0.0, 0.3663, 0.10186], [1.0, -0.55015, 0.018316], [0.978857, -0.03445],
    ...                [1.0, 0.191597], 0.01)
    >>> [round(float(c), 4) + 0.0 for c in np.add(L.num, L.den)]   # Np N2 + Dp Dc = 1
    [1.0, 0.0, 0.0, 0.0]
    """
    B = np.convolve(np.asarray(Np, float), np.asarray(N2, float))
    A = np.convolve(np.asarray(Dp, float), np.asarray(Dc, float))
    n = max(len(A), len(B))
    return LoopTransfer(tuple(np.pad(B, (0, n - len(B)))), tuple(np.pad(A, (0, n - len(A)))), float(T))


def _controller(loop: str, K, Pv: float, Pp: float | None) -> np.ndarray:
    """``B(s)``: ``u = -(B(s) / s) y`` with ``y = v`` (velocity loop) or ``q`` (position loop)."""
    if loop == "velocity":
        return np.array([K[0], Pv], float)
    return np.array([K[0], K[1] + Pv, Pv * Pp], float)


def inner_loop(loop: str, J: float, K, Pv: float, Pp: float | None, Tf_den) -> LoopTransfer:
    """The continuous inner loop broken at ``u``: ``L(s) = B(s) / A(s)`` with ``A + B = J Tf_den``.

    ``B`` is the inner law (``K s + Pv``, or ``K1 s^2 + (K2 + Pv) s + Pv Pp``), ``A`` is
    ``s`` times the plant's denominator of the model that formed ``Tf``.

    Examples
    --------
    >>> L = inner_loop("velocity", 0.0023, [0.3424], 50.975, None, [1.0, 400.0, 22163.043])
    >>> [round(float(c), 6) for c in L.den]                # s (J s + Fm), Fm = 0.5776
    [0.0023, 0.5776, 0.0]
    """
    B = _controller(loop, K, Pv, Pp)
    chi = J * np.asarray(Tf_den, float)
    Bp = np.pad(B, (len(chi) - len(B), 0))
    A = chi - Bp
    # A coefficient that is only the rounding of the difference (the spring k = 0, the
    # integrator's constant term) is exactly zero.
    A[np.abs(A) <= 16 * np.finfo(float).eps * np.maximum(np.abs(chi), np.abs(Bp))] = 0.0
    A[-1] = 0.0                          # the integrator: exact (chi and B share the constant)
    return LoopTransfer(tuple(B), tuple(A), None)


def inner_loop_digital(loop: str, J: float, K, Pv: float, Pp: float | None, Tf_den,
                       Ti: float) -> LoopTransfer:
    """The digital inner loop broken at ``u``: ``w[k+1] = w[k] + Ti Pv (rv - v)`` and the
    plant (of the model that formed ``Tf``) sampled by a zero-order hold at ``Ti``.

    ``L(z) = [(K1 (z - 1) + Ti Pv) Pv(z) + (K2 (z - 1) + Ti Pv Pp) Pq(z)] / (z - 1)``, with
    ``Pv``, ``Pq`` the sampled plant from ``u`` to ``v`` and ``q`` (velocity loop: the
    first term only).

    Examples
    --------
    >>> L = inner_loop_digital("velocity", 0.0023, [0.3424], 50.975, None, [1.0, 400.0, 22163.043], 0.0005)
    >>> L.dt, len(L.num) == len(L.den)
    (0.0005, True)
    """
    from scipy.linalg import expm
    cont = inner_loop(loop, J, K, Pv, Pp, Tf_den)
    plant = np.asarray(cont.den, float)[:-1]          # J s + d, or J s^2 + d s + k
    plant = np.trim_zeros(plant, "f")
    n = len(plant) - 1
    a = plant[1:] / plant[0]
    Ac = np.zeros((n, n))                               # x = (q, v) or (v,)
    Ac[:-1, 1:] = np.eye(n - 1)
    Ac[-1, :] = -a[::-1]
    Bc = np.zeros(n)
    Bc[-1] = 1.0 / plant[0]
    M = np.zeros((n + 1, n + 1))
    M[:n, :n], M[:n, n] = Ac * Ti, Bc * Ti
    E = expm(M)
    Ad, Bd = E[:n, :n], E[:n, n]
    # det(z I - Ad), and each state's row of adj(zI - Ad) Bd (Leverrier), descending in z.
    dz, outputs = _resolvent(Ad, Bd)
    zm1 = np.array([1.0, -1.0])
    if loop == "velocity":
        numL = np.polymul(np.polyadd(K[0] * zm1, [Ti * Pv]), outputs[0])
    else:
        qz, vz = outputs
        numL = np.polyadd(np.polymul(np.polyadd(K[0] * zm1, [Ti * Pv]), vz),
                          np.polymul(np.polyadd(K[1] * zm1, [Ti * Pv * Pp]), qz))
    denL = np.polymul(zm1, dz)
    m = max(len(numL), len(denL))
    numL, denL = np.pad(numL, (m - len(numL), 0)), np.pad(denL, (m - len(denL), 0))
    return LoopTransfer(tuple(float(c) for c in numL), tuple(float(c) for c in denL), float(Ti))


def _resolvent(A, B) -> tuple[np.ndarray, list[np.ndarray]]:
    """``det(xI - A)`` and ``N_j = [adj(xI - A) B]_j`` (descending in ``x``, the latter
    ``n + 1`` long with a leading 0), by Leverrier's recursion."""
    A, B = np.asarray(A, float), np.asarray(B, float).reshape(-1)
    n = len(A)
    char = np.poly(A) if n else np.array([1.0])
    rows = []
    for row in np.eye(n):
        num = np.zeros(n + 1)
        Nk = np.eye(n)
        for k in range(1, n + 1):
            num[k] = row @ Nk @ B
            Nk = A @ Nk + char[k] * np.eye(n)
        rows.append(num)
    return char, rows


def state_feedback_law(states, K, Pv: float, Pp: float | None, N) -> np.ndarray:
    """The numerator of the continuous loop broken at ``u``: ``s K N + Pv (N_v + Pp N_q)``.

    ``N`` are the numerators of the plant from ``u`` to each state (descending in ``s``,
    one length, a leading 0: strictly proper), in the order of ``states``; the law is
    ``u = w - K x``, ``w' = Pv (rv - v)``, ``rv = Pp (rp - q)`` (velocity loop: ``Pp``
    is ``None``, no ``N_q`` term).

    Examples
    --------
    >>> # Rigid velocity loop: N_v = 1/J, so B(s) = (K s + Pv) / J.
    >>> N = [np.array([0.0, 1 / 0.0023])]
    >>> [round(float(c), 4) for c in state_feedback_law(("v",), [0.3424], 50.975, None, N)]
    [148.8696, 22163.0435]
    """
    n = len(N[0])
    law = np.convolve([1.0, 0.0], sum(k * np.asarray(Nj, float) for k, Nj in zip(K, N, strict=True)))[1:]
    law = np.pad(law, (n - len(law), 0)) if len(law) < n else law[-n:]
    law = law + Pv * np.asarray(N[states.index("v")], float)
    if Pp is not None:
        law = law + Pv * Pp * np.asarray(N[states.index("q")], float)
    return law


def _loop_model(design) -> tuple[np.ndarray, np.ndarray]:
    """``(A, B)`` of a described design's model that formed ``Tf`` (the design model, or
    the ``omit`` linearization for ``deadbeat_model = "viscous"``), over ``design.states``."""
    if design.config.design.deadbeat_model == "design":
        return np.asarray(design.A, float), np.asarray(design.B, float).reshape(-1)
    import sympy as sp

    from symdesign.symbolic.plant_loop import description_of, loop_model
    cfg = design.config
    lm = loop_model(description_of(cfg.structure()), cfg.design.loop, "omit")
    subs = {sym: design._numbers[sym.name] for sym in (lm.A.free_symbols | lm.B.free_symbols)}
    A = np.array(sp.Matrix(lm.A).subs(subs).evalf(), dtype=float)
    B = np.array(sp.Matrix(lm.B).subs(subs).evalf(), dtype=float).reshape(-1)
    return A, B


def described_inner_loops(design) -> tuple[LoopTransfer, LoopTransfer]:
    """The continuous and the digital inner loop of a described design, broken at ``u``.

    The plant ``x' = A x + B u`` (the model that formed ``Tf``), the law ``u = w - K x``
    with ``w' = Pv (rv - v)`` [``rv = Pp (rp - q)``]: ``L(s) = (s K N + Pv (N_v + Pp N_q))
    / (s det(sI - A))``, ``N_j = [adj(sI - A) B]_j``; its characteristic polynomial is
    ``Tf``'s denominator.  Digital: the plant sampled by a zero-order hold at ``Ti``,
    the integrator by forward Euler, ``L(z) = ((z - 1) K X + Ti Pv (X_v + Pp X_q)) /
    ((z - 1) det(zI - Ad))``.

    Examples
    --------
    >>> from symdesign.config import load_config
    >>> from symdesign.designs.evaluate import design
    >>> d = design(load_config("examples/rigid_current.toml"))
    >>> Lc, Ld = described_inner_loops(d)
    >>> bool(np.allclose(np.add(Lc.num, Lc.den) / Lc.den[0], np.array(d.Tf_den) / d.Tf_den[0]))
    True
    >>> Ld.dt == d.config.design.inner_period
    True
    """
    from scipy.linalg import expm
    states, K, Pv, Pp = tuple(design.states), design.K, design.Pv, design.Pp
    A, B = _loop_model(design)
    n = len(A)
    char, N = _resolvent(A, B)
    num = state_feedback_law(states, K, Pv, Pp, N)
    den = np.append(char, 0.0)
    num = np.pad(num, (len(den) - len(num), 0))
    cont = LoopTransfer(tuple(float(c) for c in num), tuple(float(c) for c in den), None)
    Ti = design.config.design.inner_period
    M = np.zeros((n + 1, n + 1))
    M[:n, :n], M[:n, n] = A * Ti, B * Ti
    E = expm(M)
    dz, X = _resolvent(E[:n, :n], E[:n, n])
    zm1 = np.array([1.0, -1.0])
    KX = sum(k * Xj for k, Xj in zip(K, X, strict=True))
    numz = np.polyadd(np.polymul(zm1, KX), Ti * Pv * (X[states.index("v")] + (
        0.0 if Pp is None else Pp * X[states.index("q")])))
    denz = np.polymul(zm1, dz)
    m = max(len(numz), len(denz))
    numz, denz = np.pad(numz, (m - len(numz), 0)), np.pad(denz, (m - len(denz), 0))
    dig = LoopTransfer(tuple(float(c) for c in numz), tuple(float(c) for c in denz), float(Ti))
    return cont, dig


def design_loops(design) -> dict[str, LoopTransfer | None]:
    """The three loop transfers of an evaluated design (``outer`` is ``None`` without deadbeat).

    A described plant's design (``design.states`` not empty) has the same three loops over
    its state vector (:func:`described_inner_loops`); the outer loop is the same form.
    """
    cfg = design.config
    d = cfg.design
    if design.states:
        inner, digital = described_inner_loops(design)
        return {"outer": (outer_loop(design.Np, design.Dp, design.N2, design.Dc, design.T)
                          if design.Dc is not None else None),
                "inner": inner, "inner_digital": digital}
    args = (d.loop, cfg.plant.J, design.K, design.Pv, design.Pp, design.Tf_den)
    return {"outer": (outer_loop(design.Np, design.Dp, design.N2, design.Dc, design.T)
                      if design.Dc is not None else None),
            "inner": inner_loop(*args),
            "inner_digital": inner_loop_digital(*args, d.inner_period)}


def design_margins(design) -> dict[str, Margins]:
    """:func:`loop_margins` of each loop of :func:`design_loops` (all ``None`` for a missing loop)."""
    return {k: Margins.none() if L is None else loop_margins(L) for k, L in design_loops(design).items()}


def controller_poles(design) -> list[list[float]]:
    """The poles of the compensator ``1/Dc(q)`` in ``z`` (``q = z^-1``) as ``[re, im]`` pairs,
    sorted; ``[]`` without a deadbeat controller (``c = r`` has no dynamics).

    Examples
    --------
    >>> from types import SimpleNamespace
    >>> controller_poles(SimpleNamespace(Dc=[1.0, 0.191597]))   # z + 0.191597
    [[-0.191597, 0.0]]
    """
    if design.Dc is None:
        return []
    dc = np.trim_zeros(np.asarray(design.Dc, float), "b")   # ascending in q = descending in z
    if len(dc) < 2:
        return []
    roots = sorted(np.roots(dc), key=lambda r: (r.real, r.imag))
    return [[float(r.real), float(r.imag)] for r in roots]


def controller_stable(design) -> bool:
    """Every pole of ``1/Dc`` strictly inside the unit circle in ``z``."""
    return all(math.hypot(re, im) < 1.0 for re, im in controller_poles(design))


def robustness(design) -> dict[str, Any]:
    """What ``symdesign design --json`` adds to :meth:`Design.to_dict`: ``margins`` (per loop,
    the keys of :data:`MARGIN_KEYS`), ``controller_poles`` and ``controller_stable``."""
    return {"margins": {k: m.to_dict() for k, m in design_margins(design).items()},
            "controller_poles": controller_poles(design),
            "controller_stable": controller_stable(design)}


def batch_margins(batch) -> dict[str, dict[str, np.ndarray]]:
    """The margins of every parameter set of a :class:`~symdesign.designs.batch.BatchDesign`:
    ``{loop: {key: array of shape (n,)}}`` with ``NaN`` where a value does not exist, and
    ``"controller_stable"`` as a boolean array.

    Separate from :func:`~symdesign.designs.batch.batch_design`, so a batch that does not
    ask for margins does not pay for them (a root finding per loop and parameter set).

    Examples
    --------
    >>> from symdesign.config import config_from_dict
    >>> from symdesign.designs.batch import batch_design
    >>> cfg = config_from_dict({"plant": {"J": 0.0023, "Fc": 0.28, "Fv": 0.0176},
    ...                         "design": {"loop": "velocity", "Pv": 50.975, "settling_rule": "thesis"}})
    >>> m = batch_margins(batch_design(cfg, {"J": [0.0023, 0.003]}))
    >>> m["outer"]["gain_margin"].shape, bool(m["controller_stable"].all())
    ((2,), True)
    """
    cfg = batch.config
    d = cfg.design
    J = np.broadcast_to(np.asarray(batch.numbers.get("J", cfg.plant.J), float), (batch.n,))
    Pp = batch.Pp
    T = np.broadcast_to(np.asarray(batch.numbers.get("T", d.sample_time), float), (batch.n,))
    # The inner period: the configured one, or the sample time over the default ratio.
    Ti = T / d.inner_ratio if d.inner_sample_time is None else np.full(batch.n, d.inner_period)
    out = {k: {key: np.full(batch.n, np.nan) for key in MARGIN_KEYS} for k in LOOPS}
    stable = np.ones(batch.n, dtype=bool)
    for i in range(batch.n):
        pp = None if Pp is None else float(Pp[i])
        args = (d.loop, float(J[i]), batch.K[i], float(batch.Pv[i]), pp, batch.Tf_den[i])
        loops = {"outer": (outer_loop(batch.Np[i], batch.Dp[i], batch.N2[i], batch.Dc[i], float(T[i]))
                           if batch.Dc is not None else None),
                 "inner": inner_loop(*args), "inner_digital": inner_loop_digital(*args, float(Ti[i]))}
        for k, L in loops.items():
            if L is None:
                continue
            for key, v in loop_margins(L).to_dict().items():
                out[k][key][i] = np.nan if v is None else v
        if batch.Dc is not None:
            dc = np.trim_zeros(np.asarray(batch.Dc[i], float), "b")
            stable[i] = len(dc) < 2 or bool(np.all(np.abs(np.roots(dc)) < 1.0))
    return {**out, "controller_stable": stable}
