"""High-precision ZOH references shared by the ZOH tests (mpmath; no symdesign code).

``expm_reference`` samples the companion realization by ``mpmath.expm`` of the
augmented matrix (any poles, moderate ``|p| T``); ``poles_reference`` computes the
poles of the *float* coefficients at high precision (``mpmath.polyroots``) and forms
``Dp = prod(1 - q e^{p T})`` and ``Np`` from the exact step response by residues
(distinct poles, any spread).  Both return ``Np, Dp`` ascending in ``q``; with ``num``
(descending coefficients of a numerator ``N(s)``, ``deg N < n``) they discretize
``N(s) / den(s)`` instead of ``b0 / den(s)``.  ``divided_difference_reference`` is the
divided difference of ``exp`` at any nodes, confluent or complex (Opitz's formula).
"""

from __future__ import annotations

import mpmath
import numpy as np


def _output_row(b0, num, n):
    """The output row of the controllable form: ``b0`` on the first state, or ``N``'s."""
    if num is None:
        return [mpmath.mpf(float(b0))] + [mpmath.mpf(0)] * (n - 1)
    b = [mpmath.mpf(float(x)) for x in reversed(list(num))]       # ascending powers
    return b + [mpmath.mpf(0)] * (n - len(b))


def expm_reference(b0, den, T, dps: int = 60, num=None) -> tuple[list[float], list[float]]:
    """``b0 / (s^n + den[0] s^(n-1) + ...)`` (or ``N(s) / ...``) sampled by ``dps``-digit expm."""
    with mpmath.workdps(dps):
        a = [mpmath.mpf(float(x)) for x in den]
        n = len(a)
        C = _output_row(b0, num, n)
        M = mpmath.zeros(n + 1, n + 1)
        for i in range(n - 1):
            M[i, i + 1] = 1
        for j in range(n):
            M[n - 1, j] = -a[n - 1 - j]
        M[n - 1, n] = 1
        E = mpmath.expm(M * mpmath.mpf(float(T)))
        Ad, Bd = E[:n, :n], E[:n, n]
        c, Mk = [mpmath.mpf(1)], mpmath.zeros(n, n)
        for k in range(1, n + 1):                 # Faddeev-LeVerrier: det(I - q Ad)
            Mk = Ad * Mk + c[-1] * mpmath.eye(n)
            c.append(-sum((Ad * Mk)[i, i] for i in range(n)) / k)
        h, P = [], mpmath.eye(n)
        for _ in range(n):
            h.append(mpmath.fsum(C[i] * (P * Bd)[i, 0] for i in range(n)))
            P = P * Ad
        Np = [mpmath.mpf(0)] + [sum(c[j] * h[k - 1 - j] for j in range(k)) for k in range(1, n + 1)]
        return [float(x) for x in Np], [float(x) for x in c]


def poles_reference(b0, den, T, dps: int = 60, num=None) -> tuple[list[float], list[float]]:
    """The same from the poles of the float coefficients (distinct poles), residues."""
    with mpmath.workdps(dps):
        coeffs = [mpmath.mpf(1)] + [mpmath.mpf(float(x)) for x in den]
        p = mpmath.polyroots(coeffs, maxsteps=400, extraprec=4 * dps)
        n = len(p)
        T = mpmath.mpf(float(T))
        b = [mpmath.mpf(float(x)) for x in ([b0] if num is None else num)]

        def N(z):
            return mpmath.polyval(b, z)

        dc = N(0) / mpmath.fprod([-x for x in p])

        def y(t):
            return dc + mpmath.fsum(
                N(p[i]) * mpmath.exp(p[i] * t) / (p[i] * mpmath.fprod([p[i] - p[j] for j in range(n) if j != i]))
                for i in range(n))

        Dp = [mpmath.mpf(1)]
        for x in p:
            e = mpmath.exp(x * T)
            Dp = [u - e * v for u, v in zip(Dp + [0], [0] + Dp)]
        c = [u - v for u, v in zip(Dp + [0], [0] + Dp)]          # (1 - q) Dp(q)
        ys = [y(k * T) for k in range(n + 1)]
        Np = [mpmath.fsum(c[j] * ys[k - j] for j in range(k + 1)) for k in range(n + 1)]
        return [float(mpmath.re(x)) for x in Np], [float(mpmath.re(x)) for x in Dp]


def divided_difference_reference(nodes, scale=0):
    """``exp(scale) exp[nodes]`` by Opitz's formula: the top right entry of ``expm`` of the
    bidiagonal matrix with the nodes on its diagonal (mpmath numbers; complex kept).

    Call it inside ``mpmath.workdps``; the caller takes the real part or not.
    """
    n = len(nodes)
    M = mpmath.zeros(n, n)
    for i in range(n):
        M[i, i] = nodes[i]
        if i + 1 < n:
            M[i, i + 1] = 1
    return mpmath.expm(M)[0, n - 1] * mpmath.exp(scale)


def normwise(a, b) -> float:
    """``max |a - b| / max |b|`` (the coefficient vector's relative error)."""
    a, b = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
    return float(np.max(np.abs(a - b)) / np.max(np.abs(b)))


BLOCKS = {"real": 1, "pair": 2, "double": 2, "triple": 3, "near": 2, "pair2": 4, "nearpair": 4}


def random_poles(rng, order: int) -> tuple[list[complex], list[str]]:
    """Poles of ``order`` in random blocks: simple real, complex pairs, double and triple
    real poles, nearly double real poles (relative gap 1e-10 to 1e-4), a double complex
    pair and two nearly equal pairs; moduli 0.1 to 30, one in ten unstable."""
    poles: list[complex] = []
    kinds: list[str] = []
    while len(poles) < order:
        room = order - len(poles)
        kind = str(rng.choice([k for k, size in BLOCKS.items() if size <= room]))
        r = 10.0 ** rng.uniform(-1.0, 1.5) * (-1.0 if rng.random() > 0.1 else 1.0)
        angle = rng.uniform(0.05, 1.5)
        pair = [complex(r, abs(r) * angle), complex(r, -abs(r) * angle)]
        gap = 10.0 ** rng.uniform(-10.0, -4.0)
        poles += {"real": [complex(r)], "pair": pair, "double": [complex(r)] * 2,
                  "triple": [complex(r)] * 3, "near": [complex(r), complex(r * (1 + gap))],
                  "pair2": pair * 2, "nearpair": pair + [x * (1 + gap) for x in pair]}[kind]
        kinds.append(kind)
    return poles, kinds


def random_system(rng, order: int, numerator: bool):
    """``(num, den, T)``: ``den`` below the leading 1 from :func:`random_poles`, ``num``
    descending (``[|D(0)|]`` without ``numerator``, else random of degree below
    ``order``), ``T`` with ``T max |p|`` from 1e-4 to 20."""
    poles, _ = random_poles(rng, order)
    den = np.real(np.poly(poles))
    if numerator:
        deg = int(rng.integers(0, order))
        num = list(rng.normal(size=deg + 1))
    else:
        num = [abs(float(den[-1]))]
    T = 10.0 ** rng.uniform(-4.0, 1.3) / max(abs(p) for p in poles)
    return [float(x) for x in num], [float(x) for x in den[1:]], float(T)
