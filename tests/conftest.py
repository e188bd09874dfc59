"""Shared pytest configuration of the symdesign test suite.

* Hypothesis profiles: ``dev`` (default, a moderate number of examples so the whole
  suite stays quick) and ``ci`` (more examples, derandomized so a CI failure
  reproduces, no example database); ``thorough`` for long local sweeps.  Choose one
  with ``HYPOTHESIS_PROFILE=ci``.
  Tests scale their own ``max_examples`` from the active profile's value.
* The derivation cache: every test session derives into its own temporary folder
  (``SYMDESIGN_CACHE_DIR``), so tests never read a stale cache nor write to
  ``~/.cache``.
"""

from __future__ import annotations

import os

import pytest
from hypothesis import HealthCheck, settings

settings.register_profile(
    "dev",
    max_examples=40,
    deadline=None,
    suppress_health_check=[HealthCheck.too_slow],
)
settings.register_profile(
    "ci",
    max_examples=150,
    deadline=None,
    derandomize=True,
    database=None,
    print_blob=True,
    suppress_health_check=[HealthCheck.too_slow],
)
settings.register_profile(
    "thorough",
    max_examples=1000,
    deadline=None,
    suppress_health_check=[HealthCheck.too_slow],
)
settings.load_profile(os.environ.get("HYPOTHESIS_PROFILE", "dev"))


@pytest.fixture(scope="session", autouse=True)
def symdesign_cache_dir(tmp_path_factory):
    """Point ``SYMDESIGN_CACHE_DIR`` at a per-session temporary folder (restored after)."""
    path = tmp_path_factory.mktemp("symdesign-cache")
    old = os.environ.get("SYMDESIGN_CACHE_DIR")
    os.environ["SYMDESIGN_CACHE_DIR"] = str(path)
    yield path
    if old is None:
        os.environ.pop("SYMDESIGN_CACHE_DIR", None)
    else:
        os.environ["SYMDESIGN_CACHE_DIR"] = old


@pytest.fixture
def one_line_error(capsys):
    """``check(status, *needles)``: the command failed as bad input must: exit status 2 and
    exactly one stderr line ``symdesign: error: ...`` holding every needle; returns it."""
    def check(status: int, *needles: str) -> str:
        err = capsys.readouterr().err
        assert status == 2, err
        assert err.startswith("symdesign: error: ") and err.count("\n") == 1, repr(err)
        assert "Traceback" not in err
        for n in needles:
            assert n in err, (n, err)
        return err

    return check
