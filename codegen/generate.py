"""Generate controllers from configurations, and regenerate everything in ``generated/``.

:func:`generate` designs one configuration (from the cached closed forms — no SymPy
derivation runs when only numbers changed), renders it and writes the files plus an
entry in the folder's ``MANIFEST.json``.  :func:`regenerate` does that for every
controller listed in ``examples/generated.toml``, the plan of what ``generated/``
holds.

Examples
--------
>>> import tempfile, symdesign
>>> cfg = symdesign.load_config("examples/velocity_settling.toml")
>>> with tempfile.TemporaryDirectory() as out:
...     [p.name for p in generate(cfg, name="vel", out_dir=out)]
['vel.c', 'vel.h', 'vel.py']
"""

from __future__ import annotations

import functools
import hashlib
import json
import platform
import tomllib
from collections.abc import Iterable, Sequence
from importlib import metadata
from pathlib import Path
from typing import Any

from symdesign.codegen.render import LANGUAGES, render_files, write_files
from symdesign.codegen.spec import check_name, controller_spec, spec_hash
from symdesign.config import Config, load_config
from symdesign.errors import ConfigError

__all__ = ["generate", "regenerate", "plan", "render_plan", "MANIFEST", "PLAN", "parse_languages"]

MANIFEST = "MANIFEST.json"
PLAN = Path("examples") / "generated.toml"


def parse_languages(text: str | Sequence[str]) -> tuple[str, ...]:
    """``"python,c"`` -> ``("python", "c")``, checked against the known languages."""
    items = text.split(",") if isinstance(text, str) else list(text)
    langs = tuple(dict.fromkeys(s.strip() for s in items if s.strip()))
    bad = [x for x in langs if x not in LANGUAGES]
    if bad or not langs:
        raise ConfigError(f"unknown language {', '.join(bad) or repr(text)}; choose from "
                          f"{', '.join(LANGUAGES)} (comma-separated)")
    return langs


@functools.lru_cache(maxsize=1)
def _versions() -> dict[str, str]:
    out = {"python": platform.python_version()}
    for pkg in ("symdesign", "sympy", "numpy", "scipy", "control", "jinja2"):
        try:
            out[pkg] = metadata.version(pkg)
        except metadata.PackageNotFoundError:
            out[pkg] = "unknown"
    return out


def _render(cfg: Config, name: str, languages: Iterable[str]) -> tuple[dict[str, str], dict]:
    from symdesign.designs.evaluate import design
    check_name(name)
    langs = parse_languages(tuple(languages))
    spec = controller_spec(design(cfg), name=name)
    return render_files(spec, languages=langs), spec


def _entry(spec: dict[str, Any], files: dict[str, str], source: dict[str, Any]) -> dict[str, Any]:
    return {"spec_hash": spec_hash(spec), "source": source,
            "files": {f: hashlib.sha256(t.encode()).hexdigest() for f, t in sorted(files.items())}}


def _manifest_text(entries: dict[str, Any]) -> str:
    data = {"generator": "symdesign (codegen/)", "versions": _versions(),
            "controllers": dict(sorted(entries.items()))}
    return json.dumps(data, indent=2, sort_keys=True) + "\n"


def _read_manifest(out_dir: Path) -> dict[str, Any]:
    path = out_dir / MANIFEST
    if not path.is_file():
        return {}
    try:
        return json.loads(path.read_text(encoding="utf-8")).get("controllers", {})
    except ValueError:
        return {}


def generate(cfg: Config, *, name: str, out_dir: str | Path = "generated",
             languages: Iterable[str] = ("python", "c"),
             source: dict[str, Any] | None = None) -> list[Path]:
    """Design ``cfg``, render controller ``name`` and write it into ``out_dir``."""
    out = Path(out_dir)
    files, spec = _render(cfg, name, languages)
    entries = _read_manifest(out)
    entries[name] = _entry(spec, files, source or {"config": cfg.to_dict()})
    written = write_files({**files, MANIFEST: _manifest_text(entries)}, out)
    return [p for p in written if p.name != MANIFEST]


def plan(path: str | Path = PLAN) -> list[dict[str, Any]]:
    """The controllers of the plan file: ``[{name, config, set}]`` (paths relative to it)."""
    p = Path(path)
    try:
        data = tomllib.loads(p.read_text(encoding="utf-8"))
    except FileNotFoundError:
        raise ConfigError(f"plan file {str(p)!r} does not exist") from None
    except tomllib.TOMLDecodeError as exc:
        raise ConfigError(f"{str(p)!r} is not valid TOML: {exc}") from None
    items = []
    for item in data.get("controller", []):
        unknown = set(item) - {"name", "config", "set"}
        if unknown or "name" not in item or "config" not in item:
            raise ConfigError(f"{str(p)!r}: each [[controller]] needs name and config (and may "
                              f"have set); got {sorted(item)}")
        items.append({"name": check_name(item["name"]), "config": item["config"],
                      "set": list(item.get("set", []))})
    return items


def render_plan(path: str | Path = PLAN, *, languages: Iterable[str] = ("python", "c")
                ) -> dict[str, str]:
    """Every file the plan produces (including the manifest), by file name, unwritten."""
    p = Path(path)
    langs = tuple(languages)
    files: dict[str, str] = {}
    entries: dict[str, Any] = {}
    for item in plan(p):
        cfg = load_config(p.parent / item["config"], item["set"])
        rendered, spec = _render(cfg, item["name"], langs)
        files.update(rendered)
        entries[item["name"]] = _entry(spec, rendered, {"config": item["config"], "set": item["set"]})
    files[MANIFEST] = _manifest_text(entries)
    return files


def regenerate(out_dir: str | Path = "generated", *, plan_path: str | Path = PLAN) -> list[Path]:
    """Regenerate every controller of the plan into ``out_dir``.

    Files that the folder's previous manifest lists but the plan no longer produces
    are removed; no other file is touched.
    """
    out = Path(out_dir)
    files = render_plan(plan_path)
    previous = {f for entry in _read_manifest(out).values() for f in entry.get("files", {})}
    written = write_files(files, out)
    for stale in sorted(previous - set(files)):
        (out / stale).unlink(missing_ok=True)
    return written
