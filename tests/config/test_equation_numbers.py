"""compile_side: the checked grammar evaluated as numbers, and everything outside it refused."""

from __future__ import annotations

import cmath
import math

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from symdesign.config.equation_text import REAL_FUNCTIONS, SideValues, compile_side
from symdesign.errors import ConfigError

NO_CALLS = {"diff": lambda x, n: pytest.fail("no diff"), "friction": lambda v: pytest.fail("no friction")}


def at(values, **kw):
    return SideValues(values, **{**NO_CALLS, **kw})


@pytest.mark.parametrize("text", [
    "q.real", "q[0]", "'q'", "lambda: 1", "q if v else u", "q < v", "q ^ 2", "q // 2", "q % 2",
    "__import__('os')", "eval('1')", "open('f')", "getattr(q, 'x')", "(q for q in v)", "[q]",
    "sin(q, v)", "sin(x=q)", "friction(v + 1)", "diff(q, x)", "diff(q, t, 0)", "diff(q + v, t)",
    "sin", "True", "f(q)", "q @ v", "not q", "~q", "(q := 1)",
])
def test_everything_outside_the_grammar_is_refused(text):
    with pytest.raises(ConfigError, match="not allowed|not an expression") as err:
        compile_side(text, "plant.equations[0]")
    assert "plant.equations[0]" in str(err.value) and "\n" not in str(err.value)


@settings(max_examples=max(10, settings().max_examples // 2))
@given(q=st.floats(-3, 3), v=st.floats(-3, 3), k=st.floats(0.1, 5))
def test_the_arithmetic_is_pythons_and_the_functions_maths(q, v, k):
    text = "-k*(q - v)**2 / (1 + k) + sin(q)*exp(v) - Abs(v)*sign(q) + tanh(k*v) + atan(q) + sqrt(k)"
    want = (-k * (q - v) ** 2 / (1 + k) + math.sin(q) * math.exp(v)
            - abs(v) * (q > 0) + abs(v) * (q < 0) + math.tanh(k * v) + math.atan(q) + math.sqrt(k))
    got = compile_side(text, "e")(at({"q": q, "v": v, "k": k}))
    assert math.isclose(got, want, rel_tol=1e-12, abs_tol=1e-12)


def test_diff_and_friction_are_the_callers():
    seen = []
    f = compile_side("J*diff(q, t, 2) + diff(q, t) - friction(v)", "e")
    out = f(SideValues({"J": 2.0}, diff=lambda x, n: seen.append((x, n)) or 10.0 * n,
                       friction=lambda v: seen.append(v) or 0.5))
    assert out == 2.0 * 20.0 + 10.0 - 0.5 and seen == [("q", 2), ("q", 1), "v"]


def test_the_functions_are_the_callers_too():
    f = compile_side("tanh(v)", "e")
    z = f(at({"v": 1j * 1e-20}, functions={**REAL_FUNCTIONS, "tanh": cmath.tanh}))
    assert z.imag == pytest.approx(1e-20)


def test_a_name_without_value_is_one_line():
    with pytest.raises(ConfigError, match="'k' has no value"):
        compile_side("k*q", "plant.equations[1]")(at({"q": 1.0}))
