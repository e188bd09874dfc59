"""Laws of the closed forms: exact identities, the cache, and the derive output."""

import itertools
import json

import numpy as np
import pytest
import sympy as sp

from symdesign.config import Structure, load_config
from symdesign.designs.evaluate import design
from symdesign.symbolic import cache as dv
from symdesign.symbolic.deadbeat import deadbeat_polynomials
from symdesign.symbolic.symbols import PRIMARY

STRUCTURES = [Structure(loop, fr, method, "deadbeat", model, ref)
              for loop, fr, method, model, ref in itertools.product(
                  ("velocity", "position"), ("tanh",), ("settling",), ("design", "viscous"),
                  ("step", "ramp", "sine"))]


@pytest.mark.parametrize("n, dr", [(2, 1), (2, 2), (3, 1), (3, 2)])
def test_diophantine_identities_hold_exactly(n, dr):
    N1, Q1, N2, Dc = deadbeat_polynomials(n, dr)
    q = sp.Symbol("q")
    poly = lambda name, deg, head: head + sum(sp.Symbol(f"{name}_{k}", real=True) * q**k  # noqa: E731
                                              for k in range(1, deg + 1))
    Np, Dp, Dr = poly("Np", n, 0), poly("Dp", n, 1), poly("Dr", dr, 1)
    P = lambda cs: sum(c * q**k for k, c in enumerate(cs))  # noqa: E731
    assert sp.simplify(sp.expand(sp.cancel(Np * P(N1) + Dr * P(Q1) - 1))) == 0
    assert sp.simplify(sp.expand(sp.cancel(Np * P(N2) + Dp * P(Dc) - 1))) == 0
    # minimal degrees
    assert (len(N1) - 1, len(Q1) - 1, len(N2) - 1, len(Dc) - 1) == (dr - 1, n - 1, n - 1, n - 1)


@pytest.mark.parametrize("st", STRUCTURES, ids=lambda s: s.key())
def test_derived_forms_use_only_primary_symbols_and_definitions(st):
    der = dv.derive(st)
    data = der.to_json()
    known = set(PRIMARY)
    for name, text in data["definitions"].items():
        free = {s.name for s in sp.sympify(text).free_symbols}
        assert free <= known, (name, free - known)
        known.add(name)
    for key in ("zeta", "wn", "K", "Np", "Dp", "Nr", "Dr", "N1", "Q1", "N2", "Dc"):
        val = data[key]
        texts = [] if val is None else (val if isinstance(val, list) else [val])
        for t in texts:
            assert {s.name for s in sp.sympify(t).free_symbols} <= known, key


def test_elementary_forms_evaluate_to_the_design():
    """The JSON closed forms, parsed without symdesign, give the design's numbers."""
    cfg = load_config("examples/position_settling.toml")
    der = dv.derive(cfg.structure())
    data = der.to_json()
    values = {sp.Symbol(k): v for k, v in cfg.numbers().items()}
    env = {}
    for name, text in data["definitions"].items():
        env[sp.Symbol(name)] = sp.N(sp.sympify(text).subs(values).subs(env), 30)
    d = design(cfg)
    for key in ("Np", "Dp", "N1", "Dc"):
        got = [complex(sp.N(sp.sympify(t).subs(values).subs(env))).real for t in data[key]]
        np.testing.assert_allclose(got, getattr(d, key), rtol=1e-10, atol=1e-14)


def test_new_parameters_do_not_rerun_sympy(tmp_path, monkeypatch):
    monkeypatch.setenv("SYMDESIGN_CACHE_DIR", str(tmp_path))
    dv.clear_memory_cache()
    cfg = load_config("examples/velocity_settling.toml")
    before = dv.DERIVATIONS_RUN["count"]
    design(cfg)
    assert dv.DERIVATIONS_RUN["count"] == before + 1
    assert list(tmp_path.glob("velocity_*.json"))
    design(load_config("examples/velocity_settling.toml", ["plant.J=0.004", "design.Pv=80"]))
    dv.clear_memory_cache()                       # a new process: disk cache only
    d = design(load_config("examples/velocity_settling.toml", ["plant.Fc=0.5"]))
    assert dv.DERIVATIONS_RUN["count"] == before + 1
    assert d.K[0] == pytest.approx(0.92 - 0.5 * 2 - 0.0176)


def test_cache_is_keyed_by_structure(tmp_path, monkeypatch):
    monkeypatch.setenv("SYMDESIGN_CACHE_DIR", str(tmp_path))
    dv.clear_memory_cache()
    a = dv.derive(Structure("velocity", "omit", "settling", "deadbeat", "design", "step"))
    b = dv.derive(Structure("velocity", "tanh", "settling", "deadbeat", "design", "step"))
    assert a.expanded("K") != b.expanded("K")
    assert len(list(tmp_path.glob("*.json"))) == 2


def test_corrupt_cache_file_is_rederived(tmp_path, monkeypatch):
    monkeypatch.setenv("SYMDESIGN_CACHE_DIR", str(tmp_path))
    dv.clear_memory_cache()
    st = Structure("velocity", "omit", "itae", "deadbeat", "design", "step")
    dv.derive(st)
    (path,) = tmp_path.glob("*.json")
    path.write_text("{not json")
    dv.clear_memory_cache()
    d = dv.derive(st)
    assert d.quantity("K") is not None
    json.loads(path.read_text())                  # rewritten whole


def test_controllability_conditions():
    for loop in ("velocity", "position"):
        der = dv.derive(Structure(loop, "tanh", "settling", "deadbeat", "design", "step"))
        det = der.facts["controllability"]["determinant"]
        J = PRIMARY["J"]
        assert sp.simplify(det - (1 / J if loop == "velocity" else -1 / J**2)) == 0
        assert der.facts["controllability"]["condition"] == sp.true
        assert der.facts["observability"]["condition"] == sp.true
