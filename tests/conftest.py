"""Shared pytest configuration of the symdesign test suite.

* Hypothesis profiles: ``dev`` (default, a moderate number of examples so the whole
  suite stays quick) and ``ci`` (more examples, derandomized so a CI failure
  reproduces, no example database); ``thorough`` for long local sweeps.  Choose one
  with ``HYPOTHESIS_PROFILE=ci``.
  Tests scale their own ``max_examples`` from the active profile's value.
* The derivation cache: every test session derives into its own temporary folder
  (``SYMDESIGN_CACHE_DIR``), so tests never read a stale cache nor write to
  ``~/.cache``.
* The documentation site, built once per session (:func:`built_site`, ``sphinx-build -W``
  as ``make docs``); the notebooks and the browser tests read that build.
"""

from __future__ import annotations

import os
import subprocess
import sys
from dataclasses import dataclass
from pathlib import Path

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
    """Point ``SYMDESIGN_CACHE_DIR`` at a per-run temporary folder (restored after).

    Under pytest-xdist every worker of the run shares one folder (beside the workers' own
    temporary folders), so a structure is derived once per run, not once per worker: the
    cache writes each entry atomically and checks its digest before use, so workers may
    write it at the same time.
    """
    if os.environ.get("PYTEST_XDIST_WORKER"):
        path = tmp_path_factory.getbasetemp().parent / "symdesign-cache"
        path.mkdir(exist_ok=True)
    else:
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


ROOT = Path(__file__).resolve().parents[1]
DOCS = ROOT / "docs"
HTML = DOCS / "_build" / "html"


@dataclass(frozen=True)
class BuiltSite:
    """A finished build: its HTML folder and the build's output."""

    html: Path
    log: str

    @property
    def executed_notebooks(self) -> Path:
        """Where myst-nb wrote the notebooks it executed, with their outputs."""
        return self.html.parent / "jupyter_execute" / "notebooks"


@pytest.fixture(scope="session")
def built_site() -> BuiltSite:
    """Build the site into docs/_build/html with warnings as errors; fail with the log.

    ``SYMDESIGN_TEST_REUSE_DOCS=1`` reuses the build already in docs/_build/html (made by
    ``make docs``) instead, for a quick local run of the browser tests; CI never sets it.
    """
    if os.environ.get("SYMDESIGN_TEST_REUSE_DOCS") == "1" and (HTML / "index.html").is_file():
        return BuiltSite(html=HTML, log="(reused)")
    # nb_execution_mode=force: every notebook runs in this session, whatever the cache
    # holds, so a change of symdesign that breaks a notebook fails here
    # (tests/test_notebooks.py reads the executed notebooks this build writes).
    cmd = [sys.executable, "-m", "sphinx", "-W", "--keep-going", "-b", "html", "-q",
           "-D", "nb_execution_mode=force", str(DOCS), str(HTML)]
    res = subprocess.run(cmd, cwd=ROOT, capture_output=True, text=True, timeout=1800, check=False)
    log = res.stdout + res.stderr
    if res.returncode != 0:
        pytest.fail(f"sphinx-build failed (exit status {res.returncode}):\n{log[-8000:]}")
    return BuiltSite(html=HTML, log=log)


def pytest_collection_modifyitems(config, items):
    """Group the tests for pytest-xdist (``make test`` runs one worker per core, at most
    four, with ``--dist loadgroup``): each test module runs on one worker, in order, so its
    module-scoped fixtures are built once; every test that reads the built documentation
    site runs on one worker, so the site is built once, into its one folder."""
    for item in items:
        group = "built-site" if "built_site" in item.fixturenames else item.nodeid.split("::")[0]
        item.add_marker(pytest.mark.xdist_group(group))
