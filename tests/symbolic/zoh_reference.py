"""High-precision ZOH references shared by the ZOH tests (mpmath; no symdesign code).

``expm_reference`` samples the companion realization by ``mpmath.expm`` of the
augmented matrix (any poles, moderate ``|p| T``); ``poles_reference`` computes the
poles of the *float* coefficients at high precision (``mpmath.polyroots``) and forms
``Dp = prod(1 - q e^{p T})`` and ``Np`` from the exact step response by residues
(distinct poles, any spread).  Both return ``Np, Dp`` ascending in ``q``.
"""

from __future__ import annotations

import mpmath
import numpy as np


def expm_reference(b0, den, T, dps: int = 60) -> tuple[list[float], list[float]]:
    """``b0 / (s^n + den[0] s^(n-1) + ...)`` sampled by ``dps``-digit expm."""
    with mpmath.workdps(dps):
        a = [mpmath.mpf(float(x)) for x in den]
        n = len(a)
        M = mpmath.zeros(n + 1, n + 1)
        for i in range(n - 1):
            M[i, i + 1] = 1
        for j in range(n):
            M[n - 1, j] = -a[n - 1 - j]
        M[n - 1, n] = mpmath.mpf(float(b0))
        E = mpmath.expm(M * mpmath.mpf(float(T)))
        Ad, Bd = E[:n, :n], E[:n, n]
        c, Mk = [mpmath.mpf(1)], mpmath.zeros(n, n)
        for k in range(1, n + 1):                 # Faddeev-LeVerrier: det(I - q Ad)
            Mk = Ad * Mk + c[-1] * mpmath.eye(n)
            c.append(-sum((Ad * Mk)[i, i] for i in range(n)) / k)
        h, P = [], mpmath.eye(n)
        for _ in range(n):
            h.append((P * Bd)[0, 0])
            P = P * Ad
        Np = [mpmath.mpf(0)] + [sum(c[j] * h[k - 1 - j] for j in range(k)) for k in range(1, n + 1)]
        return [float(x) for x in Np], [float(x) for x in c]


def poles_reference(b0, den, T, dps: int = 60) -> tuple[list[float], list[float]]:
    """The same from the poles of the float coefficients (distinct poles), residues."""
    with mpmath.workdps(dps):
        coeffs = [mpmath.mpf(1)] + [mpmath.mpf(float(x)) for x in den]
        p = mpmath.polyroots(coeffs, maxsteps=400, extraprec=4 * dps)
        n = len(p)
        T = mpmath.mpf(float(T))
        b0 = mpmath.mpf(float(b0))
        dc = b0 / mpmath.fprod([-x for x in p])

        def y(t):
            return dc + b0 * mpmath.fsum(
                mpmath.exp(p[i] * t) / (p[i] * mpmath.fprod([p[i] - p[j] for j in range(n) if j != i]))
                for i in range(n))

        Dp = [mpmath.mpf(1)]
        for x in p:
            e = mpmath.exp(x * T)
            Dp = [u - e * v for u, v in zip(Dp + [0], [0] + Dp)]
        c = [u - v for u, v in zip(Dp + [0], [0] + Dp)]          # (1 - q) Dp(q)
        ys = [y(k * T) for k in range(n + 1)]
        Np = [mpmath.fsum(c[j] * ys[k - j] for j in range(k + 1)) for k in range(n + 1)]
        return [float(mpmath.re(x)) for x in Np], [float(mpmath.re(x)) for x in Dp]


def normwise(a, b) -> float:
    """``max |a - b| / max |b|`` (the coefficient vector's relative error)."""
    a, b = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
    return float(np.max(np.abs(a - b)) / np.max(np.abs(b)))
