"""The evaluator's in-place rewrite gives the plain source's values and types bit for bit."""

from __future__ import annotations

import numpy as np
import pytest

from symdesign.config import Structure
from symdesign.symbolic.cache import _compile, derive
from symdesign.symbolic.expressions import ARGUMENTS
from symdesign.symbolic.inplace import HELPERS, rewrite

SOURCE = """
def f(a, b, c):
    x = a*b*c - 2*a*c + (a - b)/(b*c) - c
    return [-(x*a + b*b*b), x, -a, a*b, 3*a - b*c*2.0, (a + b + c)/7]
"""


def _both(source: str):
    plain, fast = {}, dict(HELPERS)
    exec(compile(source, "<p>", "exec"), plain)
    exec(compile(rewrite(source), "<f>", "exec"), fast)
    return plain["f"], fast["f"]


def _same(x, y) -> bool:
    return type(x) is type(y) and np.array_equal(np.asarray(x), np.asarray(y), equal_nan=True) and (
        np.asarray(x).shape == np.asarray(y).shape)


@pytest.mark.parametrize("kind", ["arrays", "floats", "mixed", "zero-d", "broadcast", "complex"])
def test_rewrite_is_bit_for_bit(kind):
    rng = np.random.default_rng(3)
    a, b, c = (rng.normal(size=257) for _ in range(3))
    args = {
        "arrays": (a, b, c),
        "floats": (float(a[0]), float(b[0]), float(c[0])),
        "mixed": (a, float(b[0]), c),
        "zero-d": (np.asarray(a[0]), np.asarray(b[0]), float(c[0])),
        "broadcast": (a[:, None], b[None, :5], c[:, None]),
        "complex": (a + 1j * b, b, c),
    }[kind]
    plain, fast = _both(SOURCE)
    kept = [np.array(x, copy=True) for x in args]
    want, got = plain(*args), fast(*args)
    assert all(_same(x, y) for x, y in zip(want, got))
    assert all(np.array_equal(k, x) for k, x in zip(kept, args))     # inputs untouched


def test_read_only_inputs_are_not_written():
    a = np.broadcast_to(np.asarray(2.0), (10,))
    b = np.arange(1.0, 11.0)
    plain, fast = _both(SOURCE)
    assert all(_same(x, y) for x, y in zip(plain(a, b, b), fast(a, b, b)))


@pytest.mark.parametrize("loop", ["velocity", "position"])
def test_evaluator_in_place_equals_plain(loop):
    der = derive(Structure(loop, "tanh", "settling", "deadbeat", "design", "step"))
    rng = np.random.default_rng(1)
    n = 64
    numbers = {"J": 0.0023 * rng.uniform(0.8, 1.2, n), "Fc": 0.28 * rng.uniform(0.8, 1.2, n),
               "Fv": 0.0176, "lam": 2.0, "T": 0.01, "Ts": 0.3, "PO": 0.05, "Pv": 50.0, "Pp": 3.0,
               "A": 1.0, "omega": 1.0, "sigma0": 0.0, "sigma1": 0.0, "wn_spec": 15.0}
    args = [numbers.get(k, np.nan) for k in ARGUMENTS]
    plain, fast = _compile(der._stored["evaluator"]), _compile(der._stored["evaluator"], in_place=True)
    with np.errstate(all="ignore"):
        want, got = plain["loop"](*args), fast["loop"](*args)
        assert want.keys() == got.keys()
        for k in want:
            if k in ("Np", "Dp", "Nr", "Dr", "K", "Tf_num", "Tf_den", "target"):
                assert all(_same(x, y) for x, y in zip(want[k], got[k])), k
        cols = [want["Np"], want["Dp"], want["Dr"]]
        for fn in ("outer", "checks"):
            w, g = plain[fn](*cols), fast[fn](*cols)
            for k in w:
                vals = w[k] if isinstance(w[k], list) else [w[k]]
                gots = g[k] if isinstance(g[k], list) else [g[k]]
                assert all(_same(x, y) for x, y in zip(vals, gots)), (fn, k)


def test_share_computes_a_repeated_subexpression_once():
    from symdesign.symbolic.inplace import share
    src = "def f(a, b, c):\n    x = a*b*c + (a - b)\n    y = (a - b)*a*b\n    return [x, y, a*b*c]\n"
    out = share(src)
    assert out.count("a * b * c") == 1 and out.count("a - b") == 1
    plain, fast = _both(src)
    a, b, c = (np.random.default_rng(5).normal(size=33) for _ in range(3))
    assert all(_same(x, y) for x, y in zip(plain(a, b, c), fast(a, b, c)))


@pytest.mark.parametrize("body", [
    "    x = a*b if c else a*b\n    return x\n",              # conditional evaluation
    "    x = a*b\n    x = x + a*b\n    return x\n",             # a name assigned twice
    "    a = a*b\n    return a*b\n",                           # an argument reassigned
    "    for _ in range(2):\n        b = b + a*c\n    return a*c\n",
])
def test_share_leaves_functions_it_cannot_reorder_alone(body):
    from symdesign.symbolic.inplace import share
    src = "def f(a, b, c):\n" + body
    assert share(src) == __import__("ast").unparse(__import__("ast").parse(src))


def test_share_picks_names_not_in_the_source():
    from symdesign.symbolic.inplace import share
    src = "def f(a, _ip_s0):\n    return [a*a + _ip_s0, a*a]\n"
    out = share(src)
    assert "_ip_s1 = a * a" in out
    ns: dict = {}
    exec(compile(out, "<s>", "exec"), ns)
    assert ns["f"](3.0, 1.0) == [10.0, 9.0]
