"""An independent reference for the two-mass axis: solve_ivp with located friction events.

The equations are written here by hand (not read from a description):

    J v'   = u + d - k (q - q_l) - c (v - v_l) - Fv v - f,      q' = v
    J_l v_l' = k (q - q_l) + c (v - v_l) - Fv_l v_l,            q_l' = v_l

with ``f = Fc sgn(v)`` while the motor slips and, while it sticks (``v = 0`` held), the
force that makes ``v' = 0``, as long as ``|f| <= Fc``.  Each step (an inner sample of the
digital inner loop, an outer sample of the continuous one) is integrated by
``scipy.integrate.solve_ivp`` (DOP853, rtol 1e-11) mode by mode, the switches found by
its terminal events.
"""

from __future__ import annotations

import math

import numpy as np
from scipy.integrate import solve_ivp

STEP_D, SINE_A, SINE_F = -1.0, 0.5, 0.5


def _disturbance(kind: str, t: float) -> float:
    if kind == "step":
        return STEP_D
    if kind == "sine":
        return SINE_A * math.sin(2 * math.pi * SINE_F * t)
    return 0.0


def reference_run(p: dict, controller, *, loop: str, T: float, ratio: int, duration: float,
                  inner: str, disturbance: str, r_of, K=None, Pv=None, Pp=None, fb=None,
                  meas=("q", "v")):
    """``(samples, events)``: at each ``kT`` the tuple ``(y, u, q, v, q_l, v_l)``, and the
    motor's mode switches ``(t, old, new)``.

    ``fb`` names the states ``K`` is a row over (``("v",)``, ``("v", "q")`` or all four),
    ``meas`` those ``inner_step`` takes after ``c``.
    """
    J, Fc, Fv, J_l, k, c, Fv_l = (p[n] for n in ("J", "Fc", "Fv", "J_l", "k", "c", "Fv_l"))
    idx = {"q": 0, "v": 1, "q_l": 2, "v_l": 3}
    digital = inner == "digital"
    steps = ratio if digital else 1
    h = T / steps

    def force_u(y, cmd, uh):
        if digital:
            return uh
        return y[4] - sum(kk * y[idx[s]] for kk, s in zip(K, fb))

    def rest(t, y, cmd, uh):
        """Motor force without friction, and the load's rate."""
        q, v, ql, vl = y[:4]
        u = force_u(y, cmd, uh)
        d = _disturbance(disturbance, t)
        motor = u + d - k * (q - ql) - c * (v - vl) - Fv * v
        load = (k * (q - ql) + c * (v - vl) - Fv_l * vl) / J_l
        return motor, load

    def rhs(mode, cmd, uh):
        def f(t, y):
            motor, load = rest(t, y, cmd, uh)
            if mode == 0:
                vdot = 0.0
            else:
                vdot = (motor - mode * Fc) / J
            out = [y[1] if mode else 0.0, vdot, y[3], load]
            if not digital:
                rv = cmd if loop == "velocity" else Pp * (cmd - y[0])
                out.append(Pv * (rv - y[1]))
            return out
        return f

    def events_of(mode, cmd, uh, ta):
        if mode:
            # m v / (t - ta): the same sign as m v after ta, so the zero v = 0 at which a
            # mode may start (a breakaway, a reversal) is not found again.
            def zero(t, y):
                if t <= ta:
                    return mode * y[1] if y[1] != 0.0 else 1.0
                return mode * y[1] / (t - ta)
            zero.terminal, zero.direction = True, -1
            return [zero]

        def up(t, y):
            return rest(t, y, cmd, uh)[0] - Fc

        def down(t, y):
            return rest(t, y, cmd, uh)[0] + Fc
        up.terminal, up.direction = True, 1
        down.terminal, down.direction = True, -1
        return [up, down]

    def at_rest(t, y, cmd, uh):
        F = rest(t, y, cmd, uh)[0]
        if abs(F) <= Fc:
            return 0
        return 1 if F > 0 else -1

    y = np.zeros(5 if not digital else 4)
    mode = 0
    events, samples = [], []
    controller.reset()
    n_samples = int(math.floor(duration / T + 1e-9))
    uh = 0.0
    for kk in range(n_samples + 1):
        t = kk * T
        yk = y[0] if loop == "position" else y[1]
        cmd = float(controller.outer_step(r_of(t), float(yk)))
        for i in range(steps):
            t0 = t + i * h
            if digital:
                uh = float(controller.inner_step(cmd, *(float(y[idx[s]]) for s in meas)))
            if mode == 0:
                new = at_rest(t0, y, cmd, uh)
                if new != 0:
                    events.append((t0, 0, new))
                    mode = new
            if i == 0:
                samples.append((yk, force_u(y, cmd, uh), *y[:4]))
                if kk == n_samples:
                    break
            ta = t0
            while True:
                sol = solve_ivp(rhs(mode, cmd, uh), (ta, t0 + h), y, method="DOP853", rtol=1e-11,
                                atol=1e-14, events=events_of(mode, cmd, uh, ta))
                y = sol.y[:, -1].copy()
                if sol.status != 1:
                    break
                te = float(sol.t[-1])
                y[1] = 0.0
                if mode == 0:                    # breakaway in the direction of the force
                    new = 1 if rest(te, y, cmd, uh)[0] > 0 else -1
                else:
                    new = at_rest(te, y, cmd, uh)
                events.append((te, mode, new))
                mode, ta = new, te
                # Step past the zero so the event that ended the mode is not found again.
                if te >= t0 + h - 1e-15:
                    break
    return np.array(samples), events
