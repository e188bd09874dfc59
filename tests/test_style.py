"""The project's own code passes its linter configuration (pyproject.toml [tool.ruff]),
and no file cites what a user of the repository does not have."""

import re
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]


def test_ruff_check_passes():
    ruff = shutil.which("ruff", path=str(Path(sys.executable).parent)) or shutil.which("ruff")
    if ruff is None:
        pytest.fail("ruff is not installed; it is in the test extras: pip install -e '.[test]'")
    res = subprocess.run([ruff, "check", "."], cwd=ROOT, capture_output=True, text=True, check=False)
    assert res.returncode == 0, res.stdout + res.stderr


# What no tracked file may cite: a folder beside the repository, a design document that is
# not part of it, or the number of an issue in a tracker its users cannot see.  The method
# is docs/method.md; the architecture docs/architecture.md.
UNSEEN = re.compile(r"\.\./shared|DESIGN\.md|\bissues? ?#?[0-9]+", re.IGNORECASE)
_SKIP_DIRS = {".git", ".venv", "__pycache__", ".pytest_cache", ".hypothesis", ".cache", "build", "report"}


def _tracked_files() -> list[Path]:
    """The repository's files: ``git ls-files``, or every file but caches without git."""
    try:
        res = subprocess.run(["git", "ls-files", "-z"], cwd=ROOT, capture_output=True, check=True)
        names = [n for n in res.stdout.decode().split("\0") if n]
    except (OSError, subprocess.CalledProcessError):
        names = []
    if names:
        return [ROOT / n for n in names]
    return [p for p in ROOT.rglob("*") if p.is_file()
            and not any(part in _SKIP_DIRS or part.endswith(".egg-info") for part in p.relative_to(ROOT).parts)]


# The cited forms are split in two literals here, so that this file does not cite them.
@pytest.mark.parametrize(("text", "cited"), [
    ("as ../" "shared/notes.md states", True),
    ("see DESIGN" ".md §3", True),
    ("(issue" " 7, part 5)", True),
    ("Issue" " #12 asks", True),
    ("issues" " 3 and 4", True),
    ("the thesis's §3.10 degrees", False),
    ("docs/method.md §7", False),
    ("a tissue 3 cm wide", False),
])
def test_the_citation_pattern(text, cited):
    assert bool(UNSEEN.search(text)) is cited


def test_no_file_cites_what_its_users_do_not_have():
    files = _tracked_files()
    assert len(files) > 100 and ROOT / "docs" / "method.md" in files
    hits = []
    for path in files:
        if not path.is_file():
            continue
        data = path.read_bytes()
        if b"\0" in data:
            continue
        for number, line in enumerate(data.decode("utf-8", errors="replace").splitlines(), 1):
            if UNSEEN.search(line):
                hits.append(f"{path.relative_to(ROOT)}:{number}: {line.strip()}")
    assert not hits, "cite docs/method.md (or nothing) instead:\n" + "\n".join(hits)
