"""Margins of described plants (docs/margins.md "Described plants") against python-control.

Each loop is built here independently, as an interconnection of python-control systems: the
plant ``x' = A x + B u`` of the model that formed ``Tf`` (for ``deadbeat_model = "viscous"``
the design of the same configuration under ``friction = "omit"``, whose ``A`` is that model),
all its states measured, in series with the row controller ``K + Pv/s (e_v + Pp e_q)`` (the
digital loop: the plant sampled with python-control's ZOH, the integrator
``Ti Pv / (z - 1)``); the outer loop is ``Np N2 / (Dp Dc)`` as two discrete transfer functions.
Its frequency response and python-control's ``stability_margins`` of it are compared with
symdesign's loop and margins.
"""

from __future__ import annotations

import math
import warnings

import numpy as np
import pytest

from symdesign import config_from_dict, design, load_config
from symdesign.designs.margins import design_loops, design_margins

CASES = {
    "two_mass_position": ("examples/two_mass_position.toml", []),
    "rigid_current_position": ("examples/rigid_current.toml", []),
    "rigid_current_velocity": ("examples/rigid_current.toml", ["design.loop=velocity"]),
}


def _plant(cfg_path, overrides, d):
    """``(A, B)`` of the model that formed ``Tf``, independently of symdesign.designs.margins."""
    if d.config.design.deadbeat_model == "design":
        return np.array(d.A), np.array(d.B)
    omit = design(load_config(cfg_path, [*overrides, "design.friction=omit", "design.deadbeat_model=design",
                                         f"design.Pv={d.Pv!r}"]
                              + ([] if d.Pp is None else [f"design.Pp={d.Pp!r}"])))
    return np.array(omit.A), np.array(omit.B)


def _reference_loops(A, B, d):
    import control
    n = len(A)
    states = list(d.states)
    iv, iq = states.index("v"), (states.index("q") if d.Pp is not None else None)
    plant = control.ss(A, B, np.eye(n), np.zeros((n, 1)))
    Ti = d.config.design.inner_period

    gain = np.zeros((1, n))                           # the integrator's input: Pv (v + Pp q)
    gain[0, iv] = d.Pv
    if iq is not None:
        gain[0, iq] = d.Pv * d.Pp
    K = np.atleast_2d(d.K)
    # The law u = w + K x (the loop's sign) with w' = Pv (v + Pp q), or w[k+1] = w[k] + Ti Pv (...).
    law = control.ss([[0.0]], gain, [[1.0]], K)
    law_digital = control.ss([[1.0]], Ti * gain, [[1.0]], K, Ti)
    cont = control.ss2tf(law * plant)
    dig = control.ss2tf(law_digital * control.c2d(plant, Ti, "zoh"))
    T = d.T

    def zq(p, m):                                     # ascending in q, padded: descending in z
        return list(np.pad(np.asarray(p, float), (0, m - len(p))))
    m = max(len(d.Np), len(d.Dp), len(d.N2), len(d.Dc))
    outer = control.tf(zq(d.Np, m), zq(d.Dp, m), T) * control.tf(zq(d.N2, m), zq(d.Dc, m), T)
    return {"outer": outer, "inner": cont, "inner_digital": dig}


def _response(sys, w: float) -> complex:
    return complex(sys(np.exp(1j * w * sys.dt) if sys.dt else 1j * w))


def _margins(sys):
    """python-control's margins, chosen as symdesign chooses them (docs/margins.md), with the
    frequencies they were found at."""
    import control
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        gm, pm, sm, w180, wc, ws = control.stability_margins(sys, returnall=True)
    keep = [(g, w) for g, w in zip(np.atleast_1d(gm), np.atleast_1d(w180)) if g > 0 and np.isfinite(g)]
    if sys.dt:                                         # python-control leaves out w = pi/T
        Ln = _response(sys, math.pi / sys.dt)
        if Ln.real < 0 and abs(Ln.imag) < 1e-9 * abs(Ln):
            keep.append((1 / abs(Ln), math.pi / sys.dt))
    out = {"gm": None, "wpc": None, "pm": None, "wgc": None, "sm": float(np.min(sm)) if np.size(sm) else None}
    if keep:
        out["gm"], out["wpc"] = min(keep, key=lambda c: abs(math.log(c[0])))
    pm, wc = np.atleast_1d(pm), np.atleast_1d(wc)
    if pm.size:
        i = int(np.argmin(np.abs(pm)))
        out["pm"], out["wgc"] = float(pm[i]), float(wc[i])
    return out


def _phase_crossover(sys, w) -> bool:
    L = _response(sys, w)
    return L.real < 0 and abs(L.imag) <= 1e-6 * abs(L)


def _gain_crossover(sys, w) -> bool:
    return abs(abs(_response(sys, w)) - 1.0) <= 1e-6


@pytest.fixture(scope="module", params=sorted(CASES))
def case(request):
    path, overrides = CASES[request.param]
    d = design(load_config(path, overrides))
    A, B = _plant(path, overrides, d)
    return d, _reference_loops(A, B, d)


def test_described_loops_are_the_python_control_interconnection(case):
    d, ref = case
    loops = design_loops(d)
    for key, sys in ref.items():
        L = loops[key]
        top = math.pi / L.dt if L.dt else 10 * float(np.max(np.abs(np.roots(d.Tf_den))))
        w = np.linspace(top * 1e-3, top * (0.999 if L.dt else 1.0), 400)
        x = np.exp(1j * w * L.dt) if L.dt else 1j * w
        mine, theirs = L.response(w), np.array([complex(sys(xi)) for xi in x])
        assert np.allclose(mine, theirs, rtol=1e-6, atol=0), key


def test_described_margins_agree_with_python_control(case):
    # python-control finds the crossings of a sampled loop as roots in z, which are off where
    # the loop's poles crowd near z = 1 (the digital inner loops, Ti = 0.25 to 0.5 ms; see
    # tests/designs/test_margins.py): where its crossing is not one on its own system (a
    # phase crossover off the real axis, a gain crossover with |L| != 1), symdesign's must be
    # one on that system, with the value it reports.
    d, ref = case
    margins = design_margins(d)
    for key, sys in ref.items():
        m, r = margins[key], _margins(sys)
        if r["gm"] is not None and _phase_crossover(sys, r["wpc"]):
            assert m.gain_margin == pytest.approx(r["gm"], rel=1e-6), key
        elif r["gm"] is None:
            assert m.gain_margin is None, key
        if m.gain_margin is not None:
            assert _phase_crossover(sys, m.gain_margin_frequency), key
            assert m.gain_margin == pytest.approx(1 / abs(_response(sys, m.gain_margin_frequency)), rel=1e-6)
        if r["pm"] is not None and _gain_crossover(sys, r["wgc"]):
            assert m.phase_margin == pytest.approx(r["pm"], abs=1e-5), key
        elif r["pm"] is None:
            assert m.phase_margin is None, key
        if m.phase_margin is not None:
            assert _gain_crossover(sys, m.phase_margin_frequency), key
            phase = np.degrees(np.angle(_response(sys, m.phase_margin_frequency))) % 360.0 - 180.0
            assert m.phase_margin == pytest.approx(phase, abs=1e-5), key
        # python-control's stability margin is the smallest local minimum of |1 + L|.
        assert m.modulus_margin <= r["sm"] * (1 + 1e-6), key
        assert m.modulus_margin == pytest.approx(r["sm"], rel=1e-4), key
        assert abs(1 + _response(sys, m.modulus_margin_frequency)) == pytest.approx(m.modulus_margin, rel=1e-6)


def test_the_inner_loop_closes_into_tf(case):
    d, _ = case
    L = design_loops(d)["inner"]
    chi = np.polyadd(L.num, L.den)
    assert np.allclose(chi / chi[0], np.asarray(d.Tf_den) / d.Tf_den[0], rtol=1e-9)


def test_the_rigid_axis_written_as_a_description_has_the_rigid_margins():
    rigid = {"J": 0.0023, "Fc": 0.28, "Fv": 0.0176}
    custom = {**rigid, "equations": ["diff(q, t) = v", "J*diff(q, t, 2) = u - Fv*v - friction(v)"],
              "states": ["q", "v"], "input": "u", "outputs": ["q", "v"]}
    # The position loop: K over (q, v), both integrators (the velocity loop is rigid_current's).
    for loop, extra in (("position", {"Pv": 30.0, "Pp": 40.0, "settling_time": 0.1, "overshoot": 5.0}),):
        dsg = {"loop": loop, "friction": "tanh", **extra}
        a = design(config_from_dict({"plant": rigid, "design": dsg}))
        b = design(config_from_dict({"plant": custom, "design": dsg}))
        assert a.states == () and b.states
        ma, mb = design_margins(a), design_margins(b)
        for key in ma:
            for name, va in ma[key].to_dict().items():
                vb = mb[key].to_dict()[name]
                assert (va is None) == (vb is None), (loop, key, name)
                if va is not None:
                    assert vb == pytest.approx(va, rel=1e-6, abs=1e-12), (loop, key, name)
