"""What the everyday entry points import, each checked in a fresh interpreter.

``import symdesign`` (and ``symdesign.config``) loads none of the heavy libraries; the
API names load on first use; ``symdesign --help`` needs no numpy; a warm ``symdesign
generate`` (derivation and printed-terms caches filled) loads no SymPy, python-control,
matplotlib or ``scipy.signal``.  No times are asserted (benchmarks/bench_startup.py
measures them).
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

import symdesign

ROOT = Path(__file__).resolve().parents[1]
HEAVY = ("sympy", "scipy", "scipy.signal", "control", "matplotlib", "dask", "pandas")


def _loaded(code: str, env: dict[str, str] | None = None) -> list[str]:
    """The heavy modules loaded after running ``code`` in a fresh interpreter."""
    probe = f"{code}\nimport sys, json\nprint(json.dumps(sorted(m for m in {HEAVY!r} if m in sys.modules)))"
    res = subprocess.run([sys.executable, "-c", probe], cwd=ROOT, capture_output=True, text=True,
                         env=env, check=False)
    assert res.returncode == 0, res.stderr
    return json.loads(res.stdout.strip().splitlines()[-1])


@pytest.mark.parametrize("code", ["import symdesign", "import symdesign.config",
                                  "from symdesign import load_config, config_from_dict, Config, Structure",
                                  "from symdesign import SymdesignError, EffortLimitError",
                                  "import symdesign.cli"])
def test_light_imports_load_no_heavy_library(code):
    assert _loaded(code) == []


def test_help_needs_no_numpy():
    code = ("import sys, contextlib, io\nfrom symdesign.cli import main\n"
            "with contextlib.redirect_stdout(io.StringIO()):\n"
            "    try:\n        main(['--help'])\n    except SystemExit:\n        pass\n"
            "assert 'numpy' not in sys.modules, 'numpy'")
    assert _loaded(code) == []


def test_warm_generate_loads_no_sympy_control_matplotlib_or_scipy_signal(tmp_path):
    env = dict(os.environ, SYMDESIGN_CACHE_DIR=str(tmp_path / "cache"))
    out = tmp_path / "out"
    out.mkdir()

    def generate(change: str) -> list[str]:
        return _loaded("from symdesign.cli import main\n"
                       f"assert main(['generate', 'examples/position_settling.toml', '--set', {change!r}, "
                       f"'--out', {str(out)!r}]) == 0", env)

    cold = generate("plant.J=0.0023")              # fills the caches
    assert "sympy" in cold
    warm = generate("plant.J=0.0031")
    assert not {"sympy", "control", "matplotlib", "scipy.signal"} & set(warm), warm
    assert warm == [], warm                        # not even scipy or dask/pandas today
    assert (out / "position_settling.c").is_file()


def test_design_from_a_warm_cache_loads_no_sympy(tmp_path):
    env = dict(os.environ, SYMDESIGN_CACHE_DIR=str(tmp_path))
    code = ("import symdesign\ncfg = symdesign.load_config('examples/velocity_settling.toml')\n"
            "d = symdesign.design(cfg)\nassert d.N1 is not None")
    _loaded(code, env)
    assert "sympy" not in _loaded(code, env)


def test_source_hash_needs_no_sympy():
    assert _loaded("from symdesign.symbolic.cache import source_hash\nsource_hash()") == []


def test_the_api_resolves_lazily_to_its_modules():
    from symdesign.designs.batch import batch_design
    from symdesign.designs.evaluate import Design, design
    from symdesign.sim.exact import simulate
    from symdesign.symbolic.cache import Derivation, derive
    assert symdesign.batch_design is batch_design and symdesign.simulate is simulate
    assert symdesign.design is design and symdesign.Design is Design
    assert symdesign.derive is derive and symdesign.Derivation is Derivation
    from symdesign import EffortLimitError, UnplaceableLoopError
    assert issubclass(EffortLimitError, symdesign.SymdesignError)
    assert issubclass(UnplaceableLoopError, symdesign.ConfigError)
    for name in symdesign.__all__:
        assert getattr(symdesign, name) is not None, name
        assert name in dir(symdesign), name
    assert isinstance(symdesign.__version__, str)
    with pytest.raises(AttributeError, match="no attribute 'nothing'"):
        symdesign.nothing  # noqa: B018


def test_no_subpackage_shadows_an_api_name():
    """A submodule named like an API name would replace it once imported."""
    package = Path(symdesign.__file__).parent
    children = {p.stem for p in package.iterdir() if p.suffix == ".py" or (p / "__init__.py").is_file()}
    children.add("codegen")
    assert not children & set(symdesign.__all__), children & set(symdesign.__all__)
