"""The documentation site, built once per test session (``sphinx-build -W``, as ``make docs``).

The notebooks are executed by the build with myst-nb's cache (``docs/_build/.jupyter_cache``),
so a session after ``make docs`` re-executes only a notebook whose code changed.
"""

from __future__ import annotations

import subprocess
import sys
from dataclasses import dataclass
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
DOCS = ROOT / "docs"
HTML = DOCS / "_build" / "html"


@dataclass(frozen=True)
class BuiltSite:
    """A finished build: its HTML folder and the build's output."""

    html: Path
    log: str


@pytest.fixture(scope="session")
def built_site() -> BuiltSite:
    """Build the site into docs/_build/html with warnings as errors; fail with the log."""
    cmd = [sys.executable, "-m", "sphinx", "-W", "--keep-going", "-b", "html", "-q", str(DOCS), str(HTML)]
    res = subprocess.run(cmd, cwd=ROOT, capture_output=True, text=True, timeout=1800, check=False)
    log = res.stdout + res.stderr
    if res.returncode != 0:
        pytest.fail(f"sphinx-build failed (exit status {res.returncode}):\n{log[-8000:]}")
    return BuiltSite(html=HTML, log=log)
