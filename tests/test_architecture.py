"""The walls between the layers (docs/architecture.md), statically and at run time.

* ``lint-imports`` checks the contracts of ``[tool.importlinter]`` in pyproject.toml.  It
  builds its graph from the package folder on ``sys.path``; in the checkout
  ``symdesign/codegen`` is a symbolic link to ``codegen/``, so the folder looks as
  installed.  The tests run it on a copy of the package (the link followed) in a
  temporary folder, so that a second run, with one forbidden import added to the copy,
  shows that the check can fail without touching the checkout.
* In a fresh interpreter, importing the light layers must not load the heavy libraries:
  ``import symdesign.twin`` no SymPy, ``import symdesign`` none of SymPy,
  ``scipy.signal``, python-control, Matplotlib, Dask or pandas.
"""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
PYPROJECT = ROOT / "pyproject.toml"


def _lint_imports() -> str:
    exe = Path(sys.executable).with_name("lint-imports")
    found = str(exe) if exe.is_file() else shutil.which("lint-imports")
    if found is None:
        pytest.fail("lint-imports is not installed; it is in the test extras: pip install -e '.[test]'")
    return found


def stage(dest: Path) -> Path:
    """Copy the package into ``dest`` as it is installed, the link ``symdesign/codegen`` followed.

    Parameters
    ----------
    dest : Path
        An empty folder.

    Returns
    -------
    Path
        ``dest``, which now holds ``symdesign/``.
    """
    ignore = shutil.ignore_patterns("__pycache__", "*.pyc")
    shutil.copytree(ROOT / "symdesign", dest / "symdesign", ignore=ignore, symlinks=False)
    return dest


def run_lint_imports(staged: Path, *contracts: str) -> subprocess.CompletedProcess:
    """``lint-imports`` with the project's contracts (or only ``contracts``, by id) on ``staged``."""
    env = {k: v for k, v in os.environ.items() if k != "PYTHONPATH"}
    env.update(PYTHONPATH=str(staged), COLUMNS="160")
    only = [arg for c in contracts for arg in ("--contract", c)]
    return subprocess.run([_lint_imports(), "--no-cache", "--no-logo", *only, str(PYPROJECT)], cwd=staged,
                          env=env, capture_output=True, text=True, check=False)


def test_the_import_contracts_are_kept(tmp_path):
    res = run_lint_imports(stage(tmp_path))
    assert "Contracts:" in res.stdout, res.stdout + res.stderr
    assert res.returncode == 0, res.stdout + res.stderr


def test_the_checkout_links_codegen_into_the_package():
    link = ROOT / "symdesign" / "codegen"
    assert link.is_symlink() and os.readlink(link) == "../codegen"
    assert link.resolve() == (ROOT / "codegen").resolve()


def test_lint_imports_runs_as_it_is_in_the_checkout():
    env = {k: v for k, v in os.environ.items() if k != "PYTHONPATH"}
    res = subprocess.run([_lint_imports(), "--no-cache", "--no-logo"], cwd=ROOT, env=env,
                         capture_output=True, text=True, check=False)
    assert res.returncode == 0 and "0 broken" in res.stdout, res.stdout + res.stderr


def test_the_staged_copy_is_the_installed_layout(tmp_path):
    staged = stage(tmp_path)
    assert (staged / "symdesign" / "codegen" / "render.py").is_file()
    assert (staged / "symdesign" / "codegen" / "python" / "templates" / "controller.py.jinja").is_file()
    assert not (staged / "codegen").exists()


@pytest.mark.parametrize(("contract", "module", "line"), [
    ("twin", "twin/law.py", "import sympy"),
    ("symbolic", "symbolic/specs.py", "from symdesign.sim import metrics"),
    ("config", "config/schema.py", "from symdesign.jsonsafe import json_safe"),
    ("independent-check", "sim/metrics.py", "from symdesign.twin.law import twin_law"),
    ("leaves", "errors.py", "from symdesign.config import vocabulary"),
])
def test_a_forbidden_import_breaks_its_contract(tmp_path, contract, module, line):
    staged = stage(tmp_path)
    kept = run_lint_imports(staged, contract)
    assert kept.returncode == 0 and "1 kept, 0 broken" in kept.stdout, kept.stdout + kept.stderr
    path = staged / "symdesign" / module
    path.write_text(path.read_text(encoding="utf-8") + f"\n\ndef _through_the_wall():\n    {line}\n",
                    encoding="utf-8")
    broken = run_lint_imports(staged, contract)
    assert broken.returncode != 0 and "0 kept, 1 broken" in broken.stdout, broken.stdout + broken.stderr


def _loaded_after(statement: str, modules: tuple[str, ...]) -> list[str]:
    code = (f"import sys\n{statement}\n"
            f"print(' '.join(m for m in {modules!r} if m in sys.modules))")
    env = {k: v for k, v in os.environ.items() if k != "PYTHONPATH"}
    res = subprocess.run([sys.executable, "-c", code], cwd=ROOT, env=env, capture_output=True, text=True,
                         check=False)
    assert res.returncode == 0, res.stderr
    return res.stdout.split()


def test_importing_the_twin_does_not_load_sympy():
    statement = ("import symdesign.twin\n"
                 "from symdesign.config import config_from_dict\n"
                 "cfg = config_from_dict({'plant': {'J': 0.0023, 'Fc': 0.28, 'Fv': 0.0176},\n"
                 "                        'design': {'loop': 'position', 'Pv': 50.975, 'Pp': 1500}})\n"
                 "symdesign.twin.numeric_design(cfg)")
    assert _loaded_after(statement, ("sympy",)) == []


HEAVY = ("sympy", "scipy.signal", "control", "matplotlib", "dask", "pandas")


def test_importing_symdesign_loads_none_of_the_heavy_libraries():
    assert _loaded_after("import symdesign", HEAVY) == []
