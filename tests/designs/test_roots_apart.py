"""``roots_apart`` against the distances of the complex roots, pair by pair."""

import numpy as np

from symdesign.designs.coprime import poly_roots, roots_apart


def _reference(a, b, far):
    ra, rb = poly_roots(a), poly_roots(b)
    d = np.abs(ra[:, :, None] - rb[:, None, :]) ** 2
    thr = far * far * np.maximum(1.0, np.abs(ra) ** 2)[:, :, None]
    return np.all(d >= thr, axis=(1, 2))


def test_roots_apart_matches_the_complex_distances():
    rng = np.random.default_rng(7)
    n = 3000
    for la, lb in ((4, 4), (3, 4), (4, 2), (3, 3), (2, 2)):
        a = rng.normal(size=(n, la))
        b = rng.normal(size=(n, lb))
        a[: n // 3, 0] = 0.0                     # a root q = 0
        b[n // 3: n // 2, 0] = 0.0
        # Planted near-common roots: b = (q - r)(...) with r a root of a, moved a little.
        ra = poly_roots(a)[:, -1]
        moved = ra.real * (1.0 + rng.choice([1e-8, 1e-5, 1e-3, 1e-1], n))
        b[:, 0], b[:, 1] = -moved * b[:, 1], b[:, 1]
        for far in (1e-4, 1e-2):
            want = _reference(a, b, far)
            got = roots_apart(a, b, far)
            # The squared distances are sums of the same squares in another order where a
            # root is complex: allow disagreement only within a few roundoffs of the threshold.
            ra, rb = poly_roots(a), poly_roots(b)
            d = np.abs(ra[:, :, None] - rb[:, None, :]) ** 2
            thr = far * far * np.maximum(1.0, np.abs(ra) ** 2)[:, :, None]
            edge = np.any(np.abs(d - thr) <= 1e-12 * thr, axis=(1, 2))
            assert np.array_equal(got[~edge], want[~edge])
            assert 0 < want.sum() < n                # both answers occur
