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
import os
import platform
import stat
import tomllib
import warnings
from collections.abc import Callable, Iterable, Sequence
from importlib import metadata
from pathlib import Path
from typing import Any

from symdesign.codegen.quantization import quantization_report
from symdesign.codegen.render import LANGUAGES, render_files, write_files
from symdesign.codegen.spec import check_name, controller_spec, spec_hash
from symdesign.config import Config, load_config
from symdesign.errors import ConfigError, QuantizationError
from symdesign.fileio import LOCK_NAME, check_folder, check_target, folder_lock, inside, is_temporary, name_max

__all__ = ["generate", "regenerate", "plan", "render_plan", "MANIFEST", "PLAN", "parse_languages",
           "QuantizationWarning", "quantization_line", "FMU", "ALL_LANGUAGES"]

MANIFEST = "MANIFEST.json"
PLAN = Path("examples") / "generated.toml"
#: Names a manifest may never list as a controller's file.
_RESERVED = (MANIFEST, LOCK_NAME)


#: ``--lang fmu``: ``NAME.fmu``, an FMI 2.0 co-simulation FMU of the C (:mod:`~symdesign.codegen.fmu.package`).
FMU = "fmu"
#: Every language ``generate`` knows: the templates' (:data:`~symdesign.codegen.render.LANGUAGES`) and ``fmu``.
ALL_LANGUAGES = (*LANGUAGES, FMU)


def parse_languages(text: str | Sequence[str]) -> tuple[str, ...]:
    """``"python,c"`` -> ``("python", "c")``, checked against the known languages.

    >>> parse_languages("python, fmu")
    ('python', 'fmu')
    """
    items = text.split(",") if isinstance(text, str) else list(text)
    langs = tuple(dict.fromkeys(s.strip() for s in items if s.strip()))
    bad = [x for x in langs if x not in ALL_LANGUAGES]
    if bad or not langs:
        raise ConfigError(f"unknown language {', '.join(bad) or repr(text)}; choose from "
                          f"{', '.join(ALL_LANGUAGES)} (comma-separated)")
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


class QuantizationWarning(UserWarning):
    """The stored coefficients move a closed-loop pole by more than the threshold."""


def quantization_line(name: str, report: dict[str, Any]) -> str:
    """One line of the quantization report of controller ``name``.

    >>> quantization_line("vel", {"precision": "float", "realization": "direct", "poles": 2,
    ...     "max_pole_displacement": 1e-7, "threshold": 0.01, "max_pole_radius": 0.2, "stable": True})
    'vel: float, direct: 2 closed-loop poles moved by at most 1e-07 (threshold 0.01), largest |z| 0.2: stable'
    """
    return (f"{name}: {report['precision']}, {report['realization']}: {report['poles']} closed-loop "
            f"poles moved by at most {report['max_pole_displacement']:.6g} (threshold "
            f"{report['threshold']:g}), largest |z| {report['max_pole_radius']:.6g}: "
            + ("stable" if report["stable"] else "UNSTABLE"))


def _design_of(cfg_or_design):
    """The evaluated design: ``design(cfg)`` for a :class:`~symdesign.config.Config`, the
    object itself for a design (anything with the design's numbers and its ``config``)."""
    if isinstance(cfg_or_design, Config):
        from symdesign.designs.evaluate import design
        return design(cfg_or_design)
    if not isinstance(getattr(cfg_or_design, "config", None), Config):
        raise ConfigError(f"cannot generate a controller from a {type(cfg_or_design).__name__}; give a "
                          "Config (symdesign.load_config) or a Design (symdesign.design)")
    return cfg_or_design


def _render(cfg, name: str, languages: Iterable[str]) -> tuple[dict[str, str | bytes], dict, dict]:
    """The files, the spec and the quantization report; refused when the stored
    controller would make the loop unstable (:class:`~symdesign.errors.QuantizationError`).

    ``cfg`` is a configuration, designed here, or an evaluated design."""
    check_name(name)
    langs = parse_languages(tuple(languages))
    d = _design_of(cfg)
    spec = controller_spec(d, name=name)
    if FMU in langs and "states" in spec:
        raise ConfigError(f"controller {name!r}: --lang fmu packs the rigid axis's inner_step(c, q, v); "
                          f"this design's inner_step takes {', '.join(spec['states'])}: choose from "
                          "python, c")
    report = quantization_report(spec, Np=d.Np, Dp=d.Dp)
    if not report["stable"]:
        raise QuantizationError(
            f"controller {name!r} with codegen.precision = {report['precision']!r} and "
            f"codegen.realization = {report['realization']!r} would make the closed loop unstable "
            f"(a pole at |z| = {report['max_pole_radius']:.6g}, the design's largest is "
            f"{report['design_max_pole_radius']:.6g}); nothing written: use precision = 'double' "
            "or realization = 'delta' (docs/embedded.md)")
    if report["max_pole_displacement"] > report["threshold"]:
        warnings.warn(f"{quantization_line(name, report)}: the stored coefficients move a pole by more "
                      f"than {report['threshold']:g} (docs/embedded.md, Quantization)",
                      QuantizationWarning, stacklevel=3)
    files: dict[str, str | bytes] = dict(render_files(spec, languages=[x for x in langs if x != FMU]))
    if FMU in langs:
        from symdesign.codegen.fmu.package import build_fmu
        c_files = render_files(spec, languages=("c",))
        files[f"{name}.fmu"] = build_fmu(spec, c_files)
    return files, spec, report


def _entry(spec: dict[str, Any], files: dict[str, str | bytes], source: dict[str, Any],
           report: dict[str, Any]) -> dict[str, Any]:
    entry = {"spec_hash": spec_hash(spec), "source": source, "quantization": report,
             "files": {f: _sha256(t.encode() if isinstance(t, str) else t)
                       for f, t in sorted(files.items())}}
    if "compensator_note" in spec:
        # Only an unstable compensator is flagged, so every other entry stays as it was.
        entry["controller_stable"] = False
        entry["compensator_note"] = spec["compensator_note"]
    return entry


def _manifest_text(entries: dict[str, Any]) -> str:
    data = {"generator": "symdesign (codegen/)", "versions": _versions(),
            "controllers": dict(sorted(entries.items()))}
    return json.dumps(data, indent=2, sort_keys=True) + "\n"


def _manifest_error(path: Path, detail: str) -> ConfigError:
    return ConfigError(f"{str(path)!r} {detail}; it is not a manifest symdesign can use: fix it, or "
                       f"move it away to start a new one (the files it lists are then left alone)")


def _read_manifest(out_dir: Path) -> dict[str, Any]:
    """The ``controllers`` of ``out_dir``'s manifest (``{}`` when there is none), checked.

    Refused with a one-line :class:`~symdesign.errors.ConfigError` naming the file: a
    manifest that is not a regular file, not UTF-8, not JSON, not an object, whose
    ``controllers`` or an entry's ``files`` is not an object, or which lists a file
    outside ``out_dir`` (or the manifest or lock file itself).
    """
    path = out_dir / MANIFEST
    if not os.path.lexists(path):
        return {}
    check_target(path, what="manifest")           # a folder, a FIFO... is refused, never read
    try:
        data = json.loads(path.read_bytes().decode("utf-8"))
    except UnicodeDecodeError as exc:
        raise _manifest_error(path, f"is not UTF-8 text ({exc.reason} at byte {exc.start})") from None
    except ValueError as exc:
        raise _manifest_error(path, f"is not valid JSON ({exc})") from None
    except OSError as exc:
        raise ConfigError(f"cannot read the manifest {str(path)!r}: {exc.strerror or exc}") from None
    if not isinstance(data, dict):
        raise _manifest_error(path, f"holds a JSON {type(data).__name__}, not an object")
    controllers = data.get("controllers")
    if not isinstance(controllers, dict):
        raise _manifest_error(path, f"has controllers = {controllers!r}, not an object of entries")
    for name, entry in controllers.items():
        files = entry.get("files") if isinstance(entry, dict) else None
        if not isinstance(files, dict):
            raise _manifest_error(path, f"has an entry {name!r} whose files are {files!r}, not an "
                                        "object of file name -> hash")
        for fname, digest in files.items():
            try:
                inside(out_dir, fname)
            except ConfigError:
                raise _manifest_error(path, f"lists the file {fname!r} for {name!r}, which is not inside "
                                            f"the folder {str(out_dir)!r}") from None
            if fname != Path(fname).name or fname in _RESERVED or is_temporary(fname):
                raise _manifest_error(path, f"lists the file {fname!r} for {name!r}, a name symdesign "
                                            "never generates (a plain file name in the folder)")
            if not isinstance(digest, str):
                raise _manifest_error(path, f"lists the file {fname!r} for {name!r} with the hash "
                                            f"{digest!r}, not a string")
    return controllers


def _sha256(data: bytes) -> str:
    return hashlib.sha256(data).hexdigest()


def generate(cfg, *, name: str, out_dir: str | Path = "generated",
             languages: Iterable[str] = ("python", "c"),
             source: dict[str, Any] | None = None,
             on_report: Callable[[str, dict[str, Any]], None] | None = None) -> list[Path]:
    """Design ``cfg``, render controller ``name`` and write it into ``out_dir``.

    ``cfg`` is a :class:`~symdesign.config.Config`, or an evaluated design (a
    :class:`~symdesign.designs.closed_form.Design`, rigid or of a described plant with
    its ``states``), rendered as it is.

    The closed loop's poles with the coefficients as stored are checked first
    (:func:`~symdesign.codegen.quantization.quantization_report`): a stored controller that
    would make the loop unstable is refused (:class:`~symdesign.errors.QuantizationError`,
    nothing written); a pole moved by more than the threshold gives a
    :class:`QuantizationWarning`.  The report goes into the manifest's entry (key
    ``quantization``) and, once the files are written, to ``on_report(name, report)``.

    ``out_dir`` is created when missing (as ``mkdir -p``); a path that is a file is
    refused.  Returns the controller's files (not the manifest), sorted.

    All or nothing, as a reader of the folder sees it.  **The manifest is the commit
    point**: it lists each controller's files with the SHA-256 of their content, and
    a reader trusts it.  The folder is *consistent* when every file the manifest
    lists exists with the listed hash.  A generation

    1. validates everything before touching the folder: the name, the languages,
       every target (absent or a regular file, its name within the file system's
       limit) and the existing manifest;
    2. takes the folder's lock (:func:`symdesign.fileio.folder_lock`), so concurrent
       generations into one folder serialise and none loses another's entry, and
       removes the temporaries that killed runs left behind;
    3. writes every changed file to a temporary and fsyncs it;
    4. renames the files over their targets, back to back, and the manifest last.

    Killed at any moment, the folder holds the old manifest or the new one, each
    complete, and every file it lists exists, whole (the old or the new content,
    never a mix).  Only while step 4 runs (a few renames) can a listed file already
    hold its new content under the old manifest: a hash that does not match means
    the folder is mid-update, and the next generation (or ``symdesign regenerate``)
    completes it.  Once the new manifest is in place the folder is consistent.
    """
    files, spec, report = _render(cfg, name, languages)
    out = _out_folder(out_dir, files, create=True)
    with folder_lock(out):
        entries = _read_manifest(out)
        config = cfg if isinstance(cfg, Config) else cfg.config
        entries[name] = _entry(spec, files, source or {"config": config.to_dict()}, report)
        written = write_files({**files, MANIFEST: _manifest_text(entries)}, out, last=MANIFEST)
    if on_report is not None:
        on_report(name, report)
    return [p for p in written if p.name != MANIFEST]


def _out_folder(out_dir: str | Path, files: Iterable[str], *, create: bool) -> Path:
    """``out_dir`` checked (and, with ``create``, made) for writing ``files`` into it.

    The names are checked against the file system's limit before the folder is made,
    so a name that cannot be written leaves nothing behind.
    """
    text = os.fspath(out_dir)
    if text:
        limit = name_max(text)
        for fname in files:
            size = len(os.fsencode(fname))
            if size > limit:
                raise ConfigError(f"cannot write {fname!r} into {text!r}: the name is {size} bytes long "
                                  f"and this file system allows at most {limit}; choose a shorter "
                                  "controller name (--name)")
    return check_folder(out_dir, create=create)


def plan(path: str | Path = PLAN) -> list[dict[str, Any]]:
    """The controllers of the plan file: ``[{name, config, set}]`` (paths relative to it).

    Raises :class:`~symdesign.errors.ConfigError` (one line, naming the value and what is
    valid) for a plan that cannot be read (missing, a folder, not UTF-8, not TOML) or
    whose ``controller`` is not an array of tables of ``name`` (an identifier, each
    once), ``config`` (a path) and ``set`` (an array of ``"table.key=value"`` strings).

    >>> [item["name"] for item in plan()][:2]
    ['vel_case1', 'vel_case2']
    """
    p = Path(path)
    try:
        data = tomllib.loads(p.read_bytes().decode("utf-8"))
    except FileNotFoundError:
        raise ConfigError(f"plan file {str(p)!r} does not exist") from None
    except IsADirectoryError:
        raise ConfigError(f"plan file {str(p)!r} is a folder; give a TOML file such as "
                          f"{PLAN.as_posix()}") from None
    except UnicodeDecodeError as exc:
        raise ConfigError(f"plan file {str(p)!r} is not UTF-8 text ({exc.reason} at byte "
                          f"{exc.start}); give a TOML file") from None
    except OSError as exc:
        raise ConfigError(f"cannot read the plan file {str(p)!r}: {exc.strerror or exc}") from None
    except tomllib.TOMLDecodeError as exc:
        raise ConfigError(f"{str(p)!r} is not valid TOML: {exc}") from None
    unknown_top = set(data) - {"controller"}
    if unknown_top:
        raise ConfigError(f"{str(p)!r}: unknown key(s) {', '.join(sorted(unknown_top))}; a plan has only "
                          "[[controller]] tables")
    controllers = data.get("controller", [])
    if not isinstance(controllers, list):
        raise ConfigError(f"{str(p)!r}: controller = {controllers!r} is not an array of tables; write "
                          "each controller as a [[controller]] table with name, config and set")
    items = []
    for item in controllers:
        if not isinstance(item, dict):
            raise ConfigError(f"{str(p)!r}: controller entry {item!r} is not a table; write each "
                              "controller as a [[controller]] table with name, config and set")
        unknown = set(item) - {"name", "config", "set"}
        if unknown or "name" not in item or "config" not in item:
            raise ConfigError(f"{str(p)!r}: each [[controller]] needs name and config (and may "
                              f"have set); got {sorted(item)}")
        name, config, sets = item["name"], item["config"], item.get("set", [])
        if not isinstance(name, str):
            raise ConfigError(f"{str(p)!r}: name = {name!r} is not a string; give the controller's "
                              "name, an identifier such as vel_case1")
        try:
            check_name(name)
        except ConfigError as exc:
            raise ConfigError(f"{str(p)!r}: {exc}") from None
        if any(x["name"] == name for x in items):
            raise ConfigError(f"{str(p)!r}: the name {name!r} is given to two controllers; give each "
                              "[[controller]] its own name")
        if not isinstance(config, str) or not config:
            raise ConfigError(f"{str(p)!r}: controller {name!r} has config = {config!r}, not a path; "
                              "give the configuration file, relative to the plan (e.g. "
                              "\"velocity_settling.toml\")")
        if not isinstance(sets, list) or not all(isinstance(x, str) for x in sets):
            raise ConfigError(f"{str(p)!r}: controller {name!r} has set = {sets!r}, not an array of "
                              "strings; give overrides as set = [\"table.key=value\", ...]")
        items.append({"name": name, "config": config, "set": list(sets)})
    return items


def render_plan(path: str | Path = PLAN, *, languages: Iterable[str] = ("python", "c"),
                on_report: Callable[[str, dict[str, Any]], None] | None = None) -> dict[str, str]:
    """Every file the plan produces (including the manifest), by file name, unwritten."""
    p = Path(path)
    langs = tuple(languages)
    files: dict[str, str] = {}
    entries: dict[str, Any] = {}
    for item in plan(p):
        cfg = load_config(p.parent / item["config"], item["set"])
        rendered, spec, report = _render(cfg, item["name"], langs)
        if on_report is not None:
            on_report(item["name"], report)
        files.update(rendered)
        entries[item["name"]] = _entry(spec, rendered, {"config": item["config"], "set": item["set"]},
                                       report)
    files[MANIFEST] = _manifest_text(entries)
    return files


def regenerate(out_dir: str | Path = "generated", *, plan_path: str | Path = PLAN,
               on_kept: Callable[[Path, str], None] | None = None) -> list[Path]:
    """Regenerate every controller of the plan into ``out_dir`` (which must exist).

    Written as :func:`generate` writes (validated first, under the folder's lock, the
    manifest last).  Files that the folder's previous manifest lists but the plan no
    longer produces are then removed, but only a regular file whose content still has
    the hash the manifest recorded: a file edited since (or replaced by a link, a
    folder...) is kept and passed to ``on_kept(path, reason)`` (default: a
    :class:`UserWarning`).  No other file is touched; every path the manifest lists
    must lie inside ``out_dir``, else nothing is.

    >>> import json, tempfile
    >>> with tempfile.TemporaryDirectory() as out:
    ...     _ = Path(out, MANIFEST).write_text(json.dumps({"controllers": {"x": {"files": {"../v": "0"}}}}))
    ...     try:
    ...         regenerate(out)
    ...     except ConfigError as exc:
    ...         print(str(exc).split("; ")[0].replace(out, "OUT"))
    'OUT/MANIFEST.json' lists the file '../v' for 'x', which is not inside the folder 'OUT'
    """
    files = render_plan(plan_path)
    out = _out_folder(out_dir, files, create=False)
    with folder_lock(out):
        previous = _read_manifest(out)
        stale: dict[str, set[str]] = {}
        for entry in previous.values():
            for fname, digest in entry["files"].items():
                if fname not in files:
                    stale.setdefault(fname, set()).add(digest)
        written = write_files(files, out, last=MANIFEST)
        for fname in sorted(stale):
            path = out / fname
            reason = _stale_verdict(path, stale[fname])
            if reason is None:
                path.unlink()
            elif reason:
                (on_kept or _warn_kept)(path, reason)
    return written


def _stale_verdict(path: Path, digests: set[str]) -> str | None:
    """``None``: remove ``path``; ``""``: nothing there; else why it is kept."""
    try:
        st = os.lstat(path)
    except FileNotFoundError:
        return ""
    if not stat.S_ISREG(st.st_mode):
        return "not a regular file any more, so it is not the file symdesign generated"
    try:
        digest = _sha256(path.read_bytes())
    except OSError as exc:
        return f"cannot be read ({exc.strerror or exc})"
    if digest not in digests:
        return f"edited since it was generated (its hash differs from the one in {MANIFEST})"
    return None


def _warn_kept(path: Path, reason: str) -> None:
    warnings.warn(f"kept {str(path)!r}, no longer generated: {reason}", UserWarning, stacklevel=3)
