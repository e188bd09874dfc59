"""The array path of ``coshsqrt`` reuses its last value only for inputs of the same bits."""

import numpy as np

from symdesign.symbolic import numeric
from symdesign.symbolic.numeric import NUMERIC


def _fresh(w, s):
    numeric._LAST_COSHSQRT = None
    return NUMERIC["coshsqrt"](w, s)


def test_a_repeated_call_gives_the_same_bits_in_its_own_array():
    rng = np.random.default_rng(3)
    w = rng.uniform(-4.0, 4.0, 4096)
    s = rng.uniform(-1.0, 1.0, 4096)
    first = _fresh(w, s)
    again = NUMERIC["coshsqrt"](w.copy(), s.copy())
    assert again is not first and again.flags.writeable
    assert np.array_equal(again.view(np.int64), first.view(np.int64))
    again[:] = 0.0                      # a caller writing into its value changes no later call
    third = NUMERIC["coshsqrt"](w, s)
    assert np.array_equal(third.view(np.int64), first.view(np.int64))


def test_inputs_that_differ_in_one_bit_are_computed_again():
    rng = np.random.default_rng(4)
    w = rng.uniform(-4.0, 4.0, 2048)
    s = rng.uniform(-1.0, 1.0, 2048)
    _fresh(w, s)
    w2 = w.copy()
    w2[17] = np.nextafter(w2[17], np.inf)
    s2 = s.copy()
    s2[5] = np.nextafter(s2[5], -np.inf)
    for a, b in ((w2, s), (w, s2)):
        got = NUMERIC["coshsqrt"](a, b)
        numeric._LAST_COSHSQRT = None
        want = NUMERIC["coshsqrt"](a, b)
        assert np.array_equal(got.view(np.int64), want.view(np.int64))
    # Elementwise, each value is the scalar call's.
    got = NUMERIC["coshsqrt"](w2, s)
    assert all(got[i] == float(NUMERIC["coshsqrt"](np.array(w2[i]), np.array(s[i]))) for i in range(0, 2048, 97))


def test_signed_zero_and_nan_are_not_taken_for_each_other():
    w = np.zeros(2048)
    s = np.zeros(2048)
    _fresh(w, s)
    s_neg = -s                          # -0.0: equal as numbers, other bits
    assert np.array_equal(NUMERIC["coshsqrt"](w, s_neg), np.ones(2048))
    assert numeric._LAST_COSHSQRT[1].view(np.int64)[0] == s_neg.view(np.int64)[0]
    w_nan = w.copy()
    w_nan[0] = np.nan
    out = NUMERIC["coshsqrt"](w_nan, s)
    assert np.isnan(out[0]) and np.all(out[1:] == 1.0)
    out = NUMERIC["coshsqrt"](w_nan, s)
    assert np.isnan(out[0]) and np.all(out[1:] == 1.0)
