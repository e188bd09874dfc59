"""The closed-form coprimality checks give the exact per-design check's answers."""

import numpy as np
import pytest

from symdesign import load_config
from symdesign.designs import coprime
from symdesign.designs.batch import _parameters, batch_design
from symdesign.errors import NotCoprimeError
from symdesign.symbolic import diophantine
from symdesign.symbolic.cache import derive

TRACK, FEED = "Np N1 + Dr Q1 = 1", "Np N2 + Dp Dc = 1"


def _old(a, b, equation):
    """The per-design rule: its condition number, or its error message."""
    try:
        return coprime.exact_check(a, b, equation, None)
    except NotCoprimeError as exc:
        return str(exc)


def _det(a, b):
    return np.array([np.linalg.det(diophantine.sylvester_array(x, y, len(y) - 2, len(x) - 2))
                     for x, y in zip(a, b)])


def _assert_same_answers(a, b, equation, det=None):
    """check_rows on all rows against exact_check row by row: the same error for the
    first refused row, and for each row alone; otherwise figures >= the exact condition."""
    expected = [_old(x, y, equation) for x, y in zip(a, b)]
    bad = [i for i, e in enumerate(expected) if isinstance(e, str)]
    det = _det(a, b) if det is None else det
    if bad:
        with pytest.raises(NotCoprimeError) as exc:
            coprime.check_rows(a, b, det, equation, None, lambda i: f"row {i}")
        assert str(exc.value) == f"row {bad[0]}: {expected[bad[0]]}"
        for i in bad:
            with pytest.raises(NotCoprimeError) as exc:
                coprime.check_rows(a[i:i + 1], b[i:i + 1], det[i:i + 1], equation, None, lambda k: "one")
            assert str(exc.value) == f"one: {expected[i]}"
    good = [i for i in range(len(a)) if i not in set(bad)]
    fig = coprime.check_rows(a[good], b[good], det[good], equation, None, str)
    cond = np.array([expected[i] for i in good])
    assert np.all(fig >= cond * (1 - 1e-9)), np.min(fig / cond)
    return bad, fig / cond


def _random_pairs(rng, n, da, db, monic_b=True):
    a = np.column_stack([np.zeros(n), rng.normal(size=(n, da))])          # Np(0) = 0
    b = np.column_stack([np.ones(n), rng.normal(size=(n, db))]) if monic_b else rng.normal(size=(n, db + 1))
    return a, b


@pytest.mark.parametrize("da, db", [(2, 1), (2, 2), (3, 1), (3, 2), (3, 3)])
def test_random_rows_get_the_exact_checks_answers(da, db):
    rng = np.random.default_rng(100 * da + db)
    a, b = _random_pairs(rng, 1200, da, db)
    # Plant common roots, near-common roots at every distance, and clustered roots.
    for k, i in enumerate(range(0, 450, 3)):
        root = rng.uniform(-2, 2)
        gap = 10.0 ** -(k % 14)
        ra = np.concatenate([[0.0], [root], rng.uniform(-2, 2, da - 2)])
        rb = np.concatenate([[root + gap * (k % 2)], rng.uniform(-2, 2, db - 1)]) if k % 5 else \
            np.concatenate([[root + gap], [root - gap], rng.uniform(-2, 2, max(db - 2, 0))])[:db]
        a[i] = np.poly(ra)[::-1] / np.poly(ra)[::-1][-1] * rng.uniform(0.1, 2.0)
        pb = np.poly(rb)[::-1]
        b[i] = pb / pb[0]
    bad, ratio = _assert_same_answers(a, b, FEED if db == da else TRACK)
    assert len(bad) >= 40                             # the planted ones are refused
    assert np.median(ratio) < 10                      # the closed-form bound is near the exact figure


CASES = [
    ("examples/velocity_settling.toml", []),
    ("examples/velocity_settling.toml", ["design.friction=omit", "reference.kind=sine"]),
    ("examples/position_settling.toml", []),
    ("examples/position_settling.toml", ["reference.kind=ramp", "design.deadbeat_model=design"]),
    ("examples/position_itae.toml", ["reference.kind=sine"]),
]


@pytest.mark.parametrize("config, sets", CASES)
def test_design_rows_get_the_exact_checks_answers(config, sets):
    cfg = load_config(config, sets)
    rng = np.random.default_rng(len(sets))
    n = 400
    p = {"J": cfg.plant.J * rng.uniform(0.5, 2.0, n), "Fc": cfg.plant.Fc * rng.uniform(0.0, 2.0, n),
         "Fv": cfg.plant.Fv * rng.uniform(0.5, 2.0, n), "Pv": cfg.design.Pv * rng.uniform(0.5, 2.0, n),
         "Ts": rng.uniform(0.008, 0.02, n), "T": rng.uniform(0.5, 2.0, n) * cfg.design.sample_time}
    if cfg.design.loop == "position":
        p["Pp"] = cfg.design.Pp * rng.uniform(0.5, 2.0, n)
    try:
        b = batch_design(cfg, p)
    except NotCoprimeError:
        b = None
    der = derive(cfg.structure())
    _, evaluated, _ = _parameters(cfg, p)
    out = der.evaluate(evaluated, round_digits=cfg.reference.round_digits)
    Np, Dp, Dr = (np.column_stack([np.broadcast_to(np.asarray(c, float), (n,)) for c in out[k]])
                  for k in ("Np", "Dp", "Dr"))
    res = der.evaluate_resultants(list(Np.T), list(Dp.T), list(Dr.T))
    det_t = np.broadcast_to(np.asarray(res["tracking"], float), (n,))
    bad_t, _ = _assert_same_answers(Np, Dr, TRACK, det_t)
    bad_f, _ = _assert_same_answers(Np, Dp, FEED, np.asarray(res["feedback"], float))
    assert (b is None) == bool(bad_t or bad_f)
    if b is not None:
        assert np.all(b.sylvester_condition["feedback"] >= [_old(x, y, FEED) * (1 - 1e-9)
                                                            for x, y in zip(Np, Dp)])


def test_resultant_closed_forms_are_the_sylvester_determinants():
    cfg = load_config("examples/position_itae.toml", ["reference.kind=sine"])
    der = derive(cfg.structure())
    rng = np.random.default_rng(5)
    Np = np.column_stack([np.zeros(50), rng.normal(size=(50, 3))])
    Dp = np.column_stack([np.ones(50), rng.normal(size=(50, 3))])
    Dr = np.column_stack([np.ones(50), rng.normal(size=(50, 2))])
    res = der.evaluate_resultants(list(Np.T), list(Dp.T), list(Dr.T))
    for key, (a, b) in (("tracking", (Np, Dr)), ("feedback", (Np, Dp))):
        np.testing.assert_allclose(np.abs(res[key]), np.abs(_det(a, b)), rtol=1e-9)


def test_condition_bound_is_an_upper_bound():
    rng = np.random.default_rng(7)
    for da, db in [(2, 1), (3, 2), (3, 3), (4, 4)]:
        a = rng.normal(size=(2000, da + 1)) * rng.uniform(1e-3, 1e3, (2000, 1))
        b = rng.normal(size=(2000, db + 1))
        det = _det(a, b)
        bound = coprime.condition_bound(a, b, det)
        cond = np.array([np.linalg.cond(diophantine.sylvester_array(x, y, db - 1, da - 1))
                         for x, y in zip(a, b)])
        assert np.all(bound >= cond * (1 - 1e-9))


@pytest.mark.parametrize("deg", [1, 2, 3, 4])
def test_closed_form_roots_match_numpy(deg):
    rng = np.random.default_rng(deg)
    p = rng.normal(size=(3000, deg + 1))
    p[::7, 1:] = np.poly(np.repeat(rng.uniform(-1, 1), deg))[::-1][1:]     # repeated roots
    p[::7, 0] = 1.0 if deg else p[::7, 0]
    r = coprime.poly_roots(p)
    ref = np.array([np.roots(row[::-1]) for row in p])
    err = np.min(np.abs(r[:, :, None] - ref[:, None, :]), axis=1) / np.maximum(1, np.abs(ref))
    # Simple roots to rounding; an m-fold root is as well defined as eps^(1/m) allows.
    assert np.max(np.delete(err, np.s_[::7], axis=0)) < 1e-8
    assert np.max(err) < 1e-4


def test_rows_of_lower_degree_take_the_exact_check():
    Np = np.array([[0.0, 0.3663, 0.10186, 0.0], [0.0, 0.3, 0.1, 0.05]])   # row 0 of degree 2
    Dr = np.array([[1.0, -1.0], [1.0, -1.0]])
    fig = coprime.check_rows(Np, Dr, None, TRACK, None, str)
    assert fig[0] == coprime.exact_check(Np[0], Dr[0], TRACK, None)
    assert fig[1] >= coprime.exact_check(Np[1], Dr[1], TRACK, None)


def test_raised_degrees_bound_the_rectangular_condition_number():
    rng = np.random.default_rng(9)
    Np = np.column_stack([np.zeros(200), rng.normal(size=(200, 2))])
    Dp = np.column_stack([np.ones(200), rng.normal(size=(200, 2))])
    fig = coprime.check_rows(Np, Dp, None, FEED, (2, 2), str)
    cond = [coprime.exact_check(x, y, FEED, (2, 2)) for x, y in zip(Np, Dp)]
    assert np.all(fig >= np.array(cond) * (1 - 1e-9))


def test_a_single_design_names_the_common_root_without_a_prefix():
    from symdesign.designs import closed_form
    with pytest.raises(NotCoprimeError) as exc:
        closed_form._check_pair([0.0, 1.0, -1.0], [1.0, -1.0], 0.0, TRACK, None)
    assert str(exc.value).startswith("Np and Dr share the root q=1, so Np N1 + Dr Q1 = 1 has no solution")
