"""Load generated controllers as Python objects: from a file, or generated on demand.

:func:`generated_controller` renders the Python controller of a configuration (from
the cached closed forms) into the cache folder, keyed by its spec hash, and imports
it — so simulations always run the generated code, never a re-implementation.

Examples
--------
>>> import symdesign
>>> ctl = generated_controller(symdesign.load_config("examples/velocity_settling.toml"))
>>> round(ctl.outer_step(1.0, 0.0), 6)
2.136004
"""

from __future__ import annotations

import hashlib
import importlib.util
import sys
from pathlib import Path
from types import ModuleType
from typing import Any

from symdesign.config import Config
from symdesign.symbolic.cache import cache_dir

__all__ = ["load_module", "generated_controller"]


def load_module(path: str | Path, *, name: str | None = None) -> ModuleType:
    """Import a generated Python controller module from ``path``."""
    p = Path(path)
    mod_name = name or f"symdesign_generated_{p.stem}"
    spec = importlib.util.spec_from_file_location(mod_name, p)
    if spec is None or spec.loader is None:
        raise ImportError(f"cannot import a module from {str(p)!r}")
    module = importlib.util.module_from_spec(spec)
    sys.modules[mod_name] = module
    spec.loader.exec_module(module)
    return module


def generated_controller(cfg: Config, *, name: str = "controller", design: Any = None) -> Any:
    """A fresh ``Controller`` instance of the code generated for ``cfg``."""
    from symdesign.codegen.render import render_files, write_atomic
    from symdesign.codegen.spec import controller_spec
    from symdesign.designs.evaluate import design as evaluate
    spec = controller_spec(design if design is not None else evaluate(cfg), name=name)
    text = render_files(spec, languages=("python",))[f"{name}.py"]
    # Keyed by the rendered text, not only the spec: a changed template is a new file.
    key = hashlib.sha256(text.encode()).hexdigest()[:16]
    folder = cache_dir() / "controllers"
    folder.mkdir(parents=True, exist_ok=True)
    path = folder / f"{name}_{key}.py"
    if not path.is_file():
        write_atomic(path, text)
    return load_module(path, name=f"symdesign_generated_{name}_{key}").Controller()
