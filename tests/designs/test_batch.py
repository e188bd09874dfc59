"""Batch design: N parameter sets at once equal N single designs."""

from dataclasses import replace

import numpy as np
import pytest

from symdesign import design, load_config
from symdesign.designs.batch import _check_coprime_rows, _lfilter_rows, batch_design
from symdesign.designs.evaluate import _check_coprime
from symdesign.errors import ConfigError, NotCoprimeError, ParameterError

#: Every number of the design: gains, Tf, Np, Dp, Nr, Dr and the deadbeat polynomials.
CORE_RTOL = 1e-12
#: The two diagnostics: ``achieved`` reads a 4000-step recursion with poles near q = 1,
#: and ``sylvester_condition`` a condition number, whose relative error is about
#: eps * cond; numpy's array power differs from the scalar one in the last bit, and these
#: two amplify that bit (to about 2e-9 at worst here).
DIAGNOSTIC_RTOL = 1e-8
DIAGNOSTICS = ("achieved", "sylvester_condition")

CASES = [
    ("examples/velocity_settling.toml", []),
    ("examples/velocity_settling.toml", ["design.friction=omit", "reference.kind=sine",
                                         "reference.amplitude=3.0"]),
    ("examples/velocity_itae.toml", ["design.controller=pole_placement"]),
    ("examples/position_settling.toml", []),
    ("examples/position_settling.toml", ["reference.kind=ramp", "design.deadbeat_model=design"]),
    ("examples/position_itae.toml", ["reference.kind=sine"]),
    ("examples/position_itae.toml", ["design.controller=pole_placement", "design.friction=omit"]),
]


def _params(cfg, n, seed):
    rng = np.random.default_rng(seed)
    p = {"J": cfg.plant.J * rng.uniform(0.5, 2.0, n), "Fc": cfg.plant.Fc * rng.uniform(0.0, 2.0, n),
         "Fv": cfg.plant.Fv * rng.uniform(0.5, 2.0, n), "lam": rng.uniform(1.0, 3.0, n),
         "Pv": cfg.design.Pv * rng.uniform(0.5, 2.0, n), "Ts": rng.uniform(0.008, 0.02, n),
         "PO": rng.uniform(0.02, 0.15, n)}
    if cfg.design.loop == "position":
        p["Pp"] = cfg.design.Pp * rng.uniform(0.5, 2.0, n)
    return p


def _single(cfg, p, i):
    d = cfg.design
    one = replace(cfg, plant=replace(cfg.plant, J=p["J"][i], Fc=p["Fc"][i], Fv=p["Fv"][i]),
                  design=replace(d, lam=p["lam"][i], settling_time=p["Ts"][i], overshoot=100 * p["PO"][i],
                                 Pv=p["Pv"][i], Pp=p["Pp"][i] if "Pp" in p else d.Pp))
    return design(one).to_dict()


def _differences(a, b, path=""):
    """Largest relative difference per top-level key, asserting equal structure."""
    if isinstance(b, dict):
        assert set(a) == set(b), path
        out = {}
        for k in b:
            for kk, v in _differences(a[k], b[k], f"{path}.{k}").items():
                out[kk] = max(out.get(kk, 0.0), v)
        return out
    if isinstance(b, list):
        assert len(a) == len(b), path
        out = {}
        for x, y in zip(a, b):
            for kk, v in _differences(x, y, path).items():
                out[kk] = max(out.get(kk, 0.0), v)
        return out
    if b is None or isinstance(b, (bool, str)):
        assert a == b, (path, a, b)
        return {}
    diff = 0.0 if a == b else abs(a - b) / abs(b)
    return {path.split(".")[1] if path.count(".") else path: diff}


@pytest.mark.parametrize("config, sets", CASES)
def test_batch_equals_single_designs(config, sets):
    cfg = load_config(config, sets)
    n = 8
    p = _params(cfg, n, seed=len(sets))
    b = batch_design(cfg, p)
    assert b.n == n and b.Np.shape[0] == n
    for i in range(n):
        diff = _differences(b.to_dict(i), _single(cfg, p, i))
        diagnostics = {k: diff.pop(k, 0.0) for k in DIAGNOSTICS}
        assert max(diff.values()) <= CORE_RTOL, (i, diff)
        assert max(diagnostics.values()) <= DIAGNOSTIC_RTOL, (i, diagnostics)


def test_numbers_broadcast_and_defaults_come_from_the_config():
    cfg = load_config("examples/velocity_settling.toml")
    b = batch_design(cfg, {"J": [0.002, 0.0023], "Fv": 0.02})
    assert b.Pv.tolist() == [50.975, 50.975] and b.numbers["Fv"].tolist() == [0.02, 0.02]
    one = batch_design(cfg)
    assert one.n == 1 and one.to_dict(0)["N1"] == design(cfg).to_dict()["N1"]


def test_lfilter_rows_is_scipy_lfilter():
    from scipy.signal import lfilter
    rng = np.random.default_rng(3)
    b = np.column_stack([np.zeros(5), rng.normal(size=(5, 3))])
    a = np.column_stack([np.ones(5), 0.3 * rng.normal(size=(5, 3))])
    y = _lfilter_rows(b, a, 50)
    for i in range(5):
        assert np.array_equal(y[i], lfilter(b[i], a[i], np.ones(50)))


def test_stacked_coprimality_names_the_parameter_set():
    good = [0.0, 0.3663, 0.10186]
    Np = np.array([good, [0.0, 1.0, -1.0], good])       # row 1 has the root q = 1 of Dr
    Dr = np.array([[1.0, -1.0]] * 3)
    with pytest.raises(NotCoprimeError, match=r"parameter set 1: .*root q=1"):
        _check_coprime_rows(Np, Dr, "Np N1 + Dr Q1 = 1", None, lambda i: f"parameter set {i}")
    cond = _check_coprime_rows(Np[[0, 2]], Dr[:2], "Np N1 + Dr Q1 = 1", None, str)
    exact = _check_coprime(good, [1.0, -1.0], "Np N1 + Dr Q1 = 1", None)
    assert exact <= cond[0] <= 2 * exact            # the closed-form bound on the condition number


@pytest.mark.parametrize("params, error, words", [
    ({"X": [1.0]}, ConfigError, ["unknown batch parameter 'X'", "J, Fc"]),
    ({"J": [0.002, -0.001]}, ParameterError, ["J[1] = ", "> 0"]),
    ({"J": [0.002, 0.003], "Fc": [0.1, 0.2, 0.3]}, ConfigError, ["different lengths"]),
    ({"J": []}, ConfigError, ["empty"]),
])
def test_bad_batch_input(params, error, words):
    cfg = load_config("examples/velocity_settling.toml")
    with pytest.raises(error) as exc:
        batch_design(cfg, params)
    for w in words:
        assert w in str(exc.value)


def test_batch_needs_explicit_gains():
    cfg = load_config("examples/position_settling.toml", [])
    cfg = replace(cfg, design=replace(cfg.design, Pp=None))
    with pytest.raises(ParameterError, match="needs explicit gains, Pp missing"):
        batch_design(cfg, {"J": [0.002]})
    assert batch_design(cfg, {"J": [0.002], "Pp": [1500.0]}).Pp.tolist() == [1500.0]


def test_batch_refuses_effort_limits():
    cfg = load_config("examples/velocity_settling.toml", ["design.peak_command=1.5"])
    with pytest.raises(ConfigError, match="peak_command = 1.5"):
        batch_design(cfg, {"J": [0.002, 0.003]})


def test_batch_over_lugre_bristles_equals_single_designs():
    cfg = load_config("examples/position_lugre.toml")
    sigma0 = np.array([5e4, 1e5, 2e5])
    b = batch_design(cfg, {"sigma0": sigma0})
    for i, s0 in enumerate(sigma0.tolist()):
        d = design(load_config("examples/position_lugre.toml", [f"plant.sigma0={s0!r}"]))
        for key in ("K", "Np", "Dp", "N1", "N2", "Dc"):
            a, ref = np.asarray(getattr(b, key)[i]), np.asarray(getattr(d, key))
            assert np.max(np.abs(a - ref)) <= 1e-12 * np.max(np.abs(ref)), key
    with pytest.raises(ParameterError, match="sigma0"):
        batch_design(load_config("examples/position_settling.toml"), {"sigma0": [1e5]})
