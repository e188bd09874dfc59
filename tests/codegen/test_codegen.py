"""Code generation: the committed ``generated/`` folder, the generated
controllers against the numeric twin's control law, fast regeneration, bad input.

What is shown here:

1. ``generated/`` is what ``examples/generated.toml`` renders today (a failing test
   prints a unified diff and the command that updates it: ``symdesign regenerate``);
   rendering is deterministic and carries no timestamps or versions outside
   ``MANIFEST.json``.
2. Every generated Python controller imports (standard library only, typed methods,
   ``ruff check`` clean); every generated C controller compiles with
   ``gcc -std=c99 -Wall -Wextra -Werror -pedantic``, all of them link into one
   program, and each is called through ctypes.
3. The Python controller, the C controller and
   :func:`symdesign.twin.law.twin_law` (built from
   :func:`symdesign.twin.design.numeric_design`, independently of the code generator) are
   driven with the same random input sequences and agree to 1e-12 relative, sample
   by sample, outer and inner loop, with and without limits; the saturation and
   anti-windup branches are hit; ``reset()`` restores the initial behaviour.
4. A changed plant parameter regenerates without a SymPy derivation.
5. Bad input gives one line ``symdesign: error: ...`` and exit status 2; a failed
   write leaves the previous file intact.
"""

from __future__ import annotations

import ctypes
import difflib
import hashlib
import importlib.util
import json
import math
import os
import platform
import re
import shutil
import subprocess
import sys
import typing
from pathlib import Path

import numpy as np
import pytest

import symdesign.codegen.generate as cg
import symdesign.codegen.render as cg_render
from symdesign import design, load_config
from symdesign.cli import main
from symdesign.symbolic import cache as derivation
from symdesign.twin.design import numeric_design
from symdesign.twin.law import twin_law

ROOT = Path(__file__).resolve().parents[2]
PLAN = ROOT / "examples" / "generated.toml"
GENERATED = ROOT / "generated"
UPDATE_COMMAND = "symdesign regenerate"
LIMITS = ["limits.u_max=0.5", "limits.c_max=0.8"]
U_MAX, C_MAX = 0.5, 0.8
RTOL = 1e-12
GCC_FLAGS = ["-std=c99", "-Wall", "-Wextra", "-Werror", "-pedantic"]
SOURCE_SUFFIXES = (".py", ".c", ".h")

GCC = shutil.which("gcc")
needs_gcc = pytest.mark.skipif(GCC is None, reason="gcc is not installed")


# ============================================================================ the cases
def _cases() -> list[dict]:
    """Every controller the tests drive: the committed ones, plus limited variants
    generated into a temporary folder (both limits, one limit, another inner rate)."""
    cases = []
    for item in cg.plan(PLAN):
        base = {"config": item["config"], "set": item["set"]}
        cases.append({**base, "name": item["name"], "where": "committed"})
        cases.append({**base, "name": item["name"] + "_lim", "where": "tmp",
                      "set": item["set"] + LIMITS})
    cases += [
        {"name": "vel_umax_only", "config": "velocity_settling.toml", "where": "tmp",
         "set": ["limits.u_max=0.5"]},
        {"name": "pos_cmax_only", "config": "position_settling.toml", "where": "tmp",
         "set": ["reference.kind=sine", "limits.c_max=0.8"]},
        {"name": "pos_ti1ms_lim", "config": "position_settling.toml", "where": "tmp",
         "set": ["design.inner_sample_time=0.001"] + LIMITS},
        {"name": "vel_pp_ti2ms_lim", "config": "velocity_settling.toml", "where": "tmp",
         "set": ["design.controller=pole_placement", "design.inner_sample_time=0.002"] + LIMITS},
    ]
    cases += [{"name": name, "config": config, "where": "tmp", "set": sets}
              for name, config, sets in COMPENSATED]
    return cases


#: Friction compensation in the generated inner loop: every option, with and
#: without limits, in both loops; the tests below drive them like every other controller.
COMPENSATED = [
    ("vel_ff_ref", "velocity_settling.toml", ["compensation.feedforward=reference"]),
    ("vel_ff_meas_tanh_lim", "velocity_settling.toml",
     ["compensation.feedforward=measured", "compensation.deadzone=0.01", "compensation.shape=tanh"]
     + LIMITS),
    ("vel_obs_lim", "velocity_settling.toml", ["compensation.estimator=observer"] + LIMITS),
    ("vel_adapt_meas_lim", "velocity_settling.toml",
     ["compensation.feedforward=measured", "compensation.deadzone=0.05",
      "compensation.estimator=adaptive", "compensation.adaptation_gain=200"] + LIMITS),
    ("pos_adapt", "position_settling.toml",
     ["compensation.feedforward=reference", "compensation.estimator=adaptive"]),
    ("pos_obs_ff_tanh", "position_settling.toml",
     ["reference.kind=sine", "compensation.feedforward=reference", "compensation.shape=tanh",
      "compensation.estimator=observer", "compensation.observer_bandwidth=500"]),
    ("pos_pp_obs_lim", "position_settling.toml",
     ["design.controller=pole_placement", "compensation.estimator=observer"] + LIMITS),
    # The trajectory feedforward: each form of the reference velocity, with a lead.
    ("vel_traj_adapt", "velocity_settling.toml",
     ["reference.kind=sine", "compensation.feedforward=trajectory", "compensation.lead=3",
      "compensation.estimator=adaptive"]),
    ("vel_traj_step", "velocity_settling.toml", ["compensation.feedforward=trajectory"]),
    ("vel_traj_ramp_lim", "velocity_settling.toml",
     ["reference.kind=ramp", "compensation.feedforward=trajectory", "compensation.lead=1"] + LIMITS),
    ("pos_traj_tanh_lim", "position_settling.toml",
     ["reference.kind=sine", "compensation.feedforward=trajectory", "compensation.shape=tanh",
      "compensation.lead=2"] + LIMITS),
    ("pos_traj_ramp_obs", "position_settling.toml",
     ["reference.kind=ramp", "compensation.feedforward=trajectory", "compensation.estimator=observer"]),
]


CASES = {c["name"]: c for c in _cases()}
COMMITTED = [n for n, c in CASES.items() if c["where"] == "committed"]


def _cfg(case: dict):
    return load_config(PLAN.parent / case["config"], case["set"])


@pytest.fixture(scope="module")
def variant_dir(tmp_path_factory) -> Path:
    """The limited variants, generated with :func:`symdesign.codegen.generate.generate`."""
    out = tmp_path_factory.mktemp("variants")
    for name, case in CASES.items():
        if case["where"] == "tmp":
            cg.generate(_cfg(case), name=name, out_dir=out)
    return out


def _folder(case: dict, variant_dir: Path) -> Path:
    return GENERATED if case["where"] == "committed" else variant_dir


# ======================================================================= 1. sync, determinism
def _stale_report(expected: dict[str, str], folder: Path) -> str | None:
    """``None`` when ``folder`` holds exactly ``expected``; else a message with a unified
    diff of every stale, missing or extra file and the command that updates it.

    ``MANIFEST.json`` records the tool versions of whoever regenerated last; those are
    compared apart (a different SymPy/NumPy here is not a stale folder), everything
    else in it byte for byte."""
    chunks = []
    present = {p.name for p in folder.iterdir()
               if p.is_file() and (p.suffix in SOURCE_SUFFIXES or p.name == cg.MANIFEST)}
    for fname in sorted(set(expected) | present, key=lambda f: (f == cg.MANIFEST, f)):
        path = folder / fname
        new = expected.get(fname)
        old = path.read_text(encoding="utf-8") if path.is_file() else None
        if new is not None and old is not None and fname == cg.MANIFEST:
            new = _manifest_without_versions(new)
            old = _manifest_without_versions(old)
        if old == new:
            continue
        diff = difflib.unified_diff(
            [] if old is None else old.splitlines(keepends=True),
            [] if new is None else new.splitlines(keepends=True),
            fromfile=f"committed {path}" + (" (missing)" if old is None else ""),
            tofile=f"regenerated {fname}" + (" (should not exist)" if new is None else ""))
        lines = list(diff)
        if len(lines) > 80:
            lines = lines[:80] + [f"... ({len(lines) - 80} more diff lines)\n"]
        chunks.append("".join(lines) or f"{fname}: differs\n")
    if not chunks:
        return None
    return (f"{folder} is stale ({len(chunks)} file(s) differ from what "
            f"{PLAN.relative_to(ROOT)} renders); update it with `{UPDATE_COMMAND}` "
            f"(run from the repository root)\n\n" + "\n".join(chunks))


def _manifest_without_versions(text: str) -> str:
    data = json.loads(text)
    data.pop("versions", None)
    return json.dumps(data, indent=2, sort_keys=True) + "\n"


@pytest.fixture(scope="module")
def rendered_plan() -> dict[str, str]:
    return cg.render_plan(PLAN)


@pytest.fixture(scope="module")
def fresh_dir(tmp_path_factory, rendered_plan) -> Path:
    """What the plan renders today, written to a folder (tests that are about the
    rendered text, not about whether ``generated/`` is current, read this)."""
    out = tmp_path_factory.mktemp("fresh")
    for fname, text in rendered_plan.items():
        (out / fname).write_text(text, encoding="utf-8")
    return out


def test_committed_generated_folder_is_up_to_date(rendered_plan):
    report = _stale_report(rendered_plan, GENERATED)
    if report:
        pytest.fail(report, pytrace=False)


def test_regenerate_writes_exactly_the_rendered_plan(tmp_path, rendered_plan):
    written = cg.regenerate(tmp_path, plan_path=PLAN)
    assert sorted(p.name for p in written) == sorted(rendered_plan)
    assert {p.name: p.read_text(encoding="utf-8") for p in tmp_path.iterdir()} == rendered_plan
    report = _stale_report(rendered_plan, tmp_path)
    assert report is None
    # A file the previous manifest lists (with the hash of its content) but the plan no
    # longer makes is removed; a file regenerate never made (the user's own) is kept; a
    # second run changes nothing.
    (tmp_path / "old_controller.py").write_text("# stale\n")
    (tmp_path / "mine.py").write_text("print(1)\n")
    manifest = json.loads((tmp_path / cg.MANIFEST).read_text())
    manifest["controllers"]["old_controller"] = {
        "files": {"old_controller.py": hashlib.sha256(b"# stale\n").hexdigest()}}
    (tmp_path / cg.MANIFEST).write_text(json.dumps(manifest))
    cg.regenerate(tmp_path, plan_path=PLAN)
    assert not (tmp_path / "old_controller.py").exists()
    assert (tmp_path / "mine.py").read_text() == "print(1)\n"
    before = {p.name: p.stat().st_mtime_ns for p in tmp_path.iterdir()}
    cg.regenerate(tmp_path, plan_path=PLAN)
    assert {p.name: p.stat().st_mtime_ns for p in tmp_path.iterdir()} == before


def test_stale_report_shows_a_diff_and_the_update_command(tmp_path, rendered_plan, fresh_dir):
    """The sync test's failure message, on a tampered copy of an up-to-date folder."""
    copy = tmp_path / "generated"
    shutil.copytree(fresh_dir, copy)
    assert _stale_report(rendered_plan, copy) is None
    text = (copy / "vel_case4_step.py").read_text()
    line = next(x for x in text.splitlines() if "N1_0: float =" in x)
    (copy / "vel_case4_step.py").write_text(text.replace(line, line + "1"))
    (copy / "pos_case1.h").unlink()
    (copy / "leftover.c").write_text("/* old */\n")
    report = _stale_report(rendered_plan, copy)
    assert report is not None
    assert f"`{UPDATE_COMMAND}`" in report
    assert "3 file(s) differ" in report
    assert f"-{line}1\n+{line}\n" in report                 # unified diff of the constant
    assert "pos_case1.h (missing)" in report and "leftover.c (should not exist)" in report
    assert "--- committed" in report and "+++ regenerated" in report


def test_rendering_is_deterministic(rendered_plan):
    again = cg.render_plan(PLAN)
    assert list(again) == list(rendered_plan)
    for fname, text in rendered_plan.items():
        assert again[fname].encode() == text.encode(), fname


def test_rendering_is_deterministic_across_processes(rendered_plan):
    """A fresh interpreter with another hash seed renders the same bytes."""
    code = ("import hashlib, json, sys; from symdesign.codegen.generate import render_plan; "
            "f = render_plan(sys.argv[1]); "
            "print(json.dumps({k: hashlib.sha256(v.encode()).hexdigest() for k, v in f.items()}))")
    env = {**os.environ, "PYTHONHASHSEED": "12345"}
    out = subprocess.run([sys.executable, "-c", code, str(PLAN)], cwd=ROOT, env=env,
                         capture_output=True, text=True, timeout=120, check=True)
    theirs = json.loads(out.stdout)
    ours = {k: hashlib.sha256(v.encode()).hexdigest() for k, v in rendered_plan.items()}
    assert theirs == ours


def _version_strings() -> dict[str, str]:
    import jinja2
    import scipy
    import sympy

    import symdesign
    out = {"python": platform.python_version(), "symdesign": symdesign.__version__,
           "sympy": sympy.__version__, "numpy": np.__version__, "scipy": scipy.__version__,
           "jinja2": jinja2.__version__}
    try:
        import control
        out["control"] = control.__version__
    except ImportError:  # pragma: no cover
        pass
    return out


def test_files_carry_banner_and_no_timestamp_or_version(rendered_plan):
    date = re.compile(r"(?<!\d)(19|20)\d\d[-/.](0[1-9]|1[0-2])[-/.](0[1-9]|[12]\d|3[01])(?!\d)")
    clock = re.compile(r"(?<![\d.])\d{1,2}:\d\d(:\d\d)?(?![\d.])")
    versions = {k: re.compile(rf"(?<![\w.]){re.escape(v)}(?![\w.])")
                for k, v in _version_strings().items()}
    for fname, text in rendered_plan.items():
        if fname == cg.MANIFEST:
            continue
        head = "\n".join(text.splitlines()[:3])
        assert "do not edit by hand" in head, fname
        assert UPDATE_COMMAND in head, fname
        assert not date.search(text), (fname, date.search(text))
        assert not clock.search(text), (fname, clock.search(text))
        for tool, pat in versions.items():
            assert not pat.search(text), f"{fname} contains the {tool} version"
    manifest = json.loads(rendered_plan[cg.MANIFEST])
    assert set(manifest["versions"]) >= {"python", "symdesign", "sympy"}
    assert manifest["versions"]["sympy"] == _version_strings()["sympy"]
    assert not date.search(rendered_plan[cg.MANIFEST])
    assert sorted(manifest["controllers"]) == sorted(COMMITTED)
    for name, entry in manifest["controllers"].items():
        assert entry["files"] == {f: hashlib.sha256(rendered_plan[f].encode()).hexdigest()
                                  for f in (f"{name}.c", f"{name}.h", f"{name}.py")}


def test_documentation_holds_parameters_and_derivation_hash(variant_dir, fresh_dir):
    src_hash = derivation.source_hash()
    for name in ("pos_case4_sine", "vel_case2"):
        cfg = _cfg(CASES[name])
        mod = _import_controller(fresh_dir / f"{name}.py")
        assert src_hash in mod.__doc__ and src_hash in (fresh_dir / f"{name}.h").read_text()
        assert f'"J": {cfg.plant.J!r}' in mod.__doc__
        assert cfg.design.loop in mod.__doc__ and "forward Euler" in mod.__doc__
    doc = _import_controller(variant_dir / "pos_case4_step_lim.py").__doc__
    assert "|u| <= 0.5, |c| <= 0.8" in doc


# =============================================================== 2. import, ruff, gcc, ctypes
_MODULES: dict[Path, object] = {}


def _import_controller(path: Path):
    """Import a generated module from its file path (once per path)."""
    path = Path(path)
    if path not in _MODULES:
        modname = f"_generated_{path.parent.name}_{path.stem}"
        spec = importlib.util.spec_from_file_location(modname, path)
        mod = importlib.util.module_from_spec(spec)
        spec.loader.exec_module(mod)
        _MODULES[path] = mod
    return _MODULES[path]


@pytest.mark.parametrize("name", sorted(CASES))
def test_python_controller_imports_with_the_stated_interface(name, variant_dir):
    case = CASES[name]
    path = _folder(case, variant_dir) / f"{name}.py"
    mod = _import_controller(path)
    assert mod.__all__ == ["Controller"]
    ctrl = mod.Controller()
    for meth, hints in (("outer_step", {"r": float, "y": float, "return": float}),
                        ("inner_step", {"c": float, "q": float, "v": float, "return": float}),
                        ("reset", {"return": type(None)})):
        assert typing.get_type_hints(getattr(mod.Controller, meth)) == hints, meth
        assert callable(getattr(ctrl, meth))
    cfg = _cfg(case)
    assert mod.Controller.T == cfg.design.sample_time
    assert mod.Controller.INNER_RATIO == cfg.design.inner_ratio
    assert mod.Controller.U_MAX == cfg.limits.u_max and mod.Controller.C_MAX == cfg.limits.c_max
    # Standard library only.
    import ast
    tree = ast.parse(path.read_text(encoding="utf-8"))
    imported = {n.name.split(".")[0] for node in ast.walk(tree) if isinstance(node, ast.Import)
                for n in node.names}
    imported |= {node.module.split(".")[0] for node in ast.walk(tree)
                 if isinstance(node, ast.ImportFrom) and node.module}
    assert imported <= set(sys.stdlib_module_names), imported - set(sys.stdlib_module_names)


def _ruff() -> list[str] | None:
    exe = Path(sys.executable).with_name("ruff")
    if exe.is_file():
        return [str(exe)]
    if importlib.util.find_spec("ruff") is not None:
        return [sys.executable, "-m", "ruff"]
    return [shutil.which("ruff")] if shutil.which("ruff") else None


def test_generated_python_passes_ruff(variant_dir):
    ruff = _ruff()
    if ruff is None:
        pytest.fail("ruff is not installed (it is in the test extras: pip install -e '.[test]')")
    files = sorted(GENERATED.glob("*.py")) + sorted(variant_dir.glob("*.py"))
    assert len(files) == len(CASES)
    # --isolated: ruff's default rules, as in a user's project that imports the module.
    out = subprocess.run(ruff + ["check", "--isolated", "--no-cache", *map(str, files)], cwd=ROOT,
                         capture_output=True, text=True, timeout=120, check=False)
    assert out.returncode == 0, out.stdout + out.stderr


_STRUCT = r"typedef struct \{{(?P<body>[^}}]*)\}}\s*{name}_state\s*;"


def _state_fields(header: Path, name: str) -> list[str]:
    """The ``double X;`` fields of ``NAME_state`` in the header, in order."""
    m = re.search(_STRUCT.format(name=re.escape(name)), header.read_text(encoding="utf-8"))
    assert m, f"no 'typedef struct {{...}} {name}_state;' in {header}"
    body = re.sub(r"/\*.*?\*/", "", m["body"], flags=re.DOTALL)
    fields = re.findall(r"\bdouble\s+(\w+)\s*;", body)
    assert len(fields) == body.count(";"), f"{header}: the state struct is not all doubles"
    return fields


def _gcc(args: list[str], cwd: Path) -> None:
    out = subprocess.run([GCC, *args], cwd=cwd, capture_output=True, text=True, timeout=120,
                         check=False)
    assert out.returncode == 0, f"gcc {' '.join(args)}\n{out.stdout}{out.stderr}"


_LIBS: dict[tuple[Path, str], Path] = {}


def _compile(folder: Path, name: str, build: Path) -> Path:
    key = (folder, name)
    if key not in _LIBS:
        lib = build / f"lib{name}_{abs(hash(str(folder))) % 10**8}.so"
        _gcc(GCC_FLAGS + ["-shared", "-fPIC", "-I", str(folder), "-o", str(lib),
                          str(folder / f"{name}.c"), "-lm"], cwd=build)
        _LIBS[key] = lib
    return _LIBS[key]


@pytest.fixture(scope="module")
def build_dir(tmp_path_factory) -> Path:
    return tmp_path_factory.mktemp("cbuild")


GUARD = 8
SENTINEL = -123456.75


class CController:
    """A generated C controller through ctypes, with the same methods as the Python one.

    The state is a ctypes array of doubles sized from the header's struct, followed by
    ``GUARD`` sentinel doubles that must never be written."""

    def __init__(self, lib: Path, name: str, fields: list[str]):
        self.lib = ctypes.CDLL(str(lib))
        self.fields = fields
        dp = ctypes.POINTER(ctypes.c_double)
        d = ctypes.c_double
        self._init = self._fn(f"{name}_init", None, [dp])
        self._reset = self._fn(f"{name}_reset", None, [dp])
        self._outer = self._fn(f"{name}_outer_step", d, [dp, d, d])
        self._inner = self._fn(f"{name}_inner_step", d, [dp, d, d, d])
        self.buf = (ctypes.c_double * (len(fields) + GUARD))(*([math.nan] * len(fields)
                                                                + [SENTINEL] * GUARD))
        self._init(self.buf)
        assert list(self.buf[:len(fields)]) == [0.0] * len(fields), "init must zero the state"

    def _fn(self, sym, restype, argtypes):
        f = getattr(self.lib, sym)
        f.restype, f.argtypes = restype, argtypes
        return f

    def reset(self) -> None:
        self._reset(self.buf)

    def outer_step(self, r: float, y: float) -> float:
        return self._outer(self.buf, r, y)

    def inner_step(self, c: float, q: float, v: float) -> float:
        return self._inner(self.buf, c, q, v)

    def state(self) -> list[float]:
        return list(self.buf[:len(self.fields)])

    def guard_intact(self) -> bool:
        return list(self.buf[len(self.fields):]) == [SENTINEL] * GUARD


def _c_controller(case: dict, variant_dir: Path, build_dir: Path) -> CController:
    folder = _folder(case, variant_dir)
    name = case["name"]
    lib = _compile(folder, name, build_dir)
    return CController(lib, name, _state_fields(folder / f"{name}.h", name))


@needs_gcc
@pytest.mark.parametrize("name", sorted(CASES))
def test_c_controller_compiles_and_exports_only_prefixed_symbols(name, variant_dir, build_dir):
    case = CASES[name]
    folder = _folder(case, variant_dir)
    lib = _compile(folder, name, build_dir)
    nm = shutil.which("nm")
    if nm:
        out = subprocess.run([nm, "-D", "--defined-only", str(lib)], capture_output=True,
                             text=True, check=True)
        syms = {line.split()[-1] for line in out.stdout.splitlines() if line.strip()}
        assert syms == {f"{name}_{f}" for f in ("init", "reset", "outer_step", "inner_step")}
    src = (folder / f"{name}.c").read_text() + (folder / f"{name}.h").read_text()
    assert not re.search(r"\b(malloc|calloc|realloc|free)\s*\(", src), "no dynamic memory"
    ctrl = _c_controller(case, variant_dir, build_dir)
    ctrl.outer_step(1.0, 0.0)
    ctrl.inner_step(0.5, 0.1, 0.2)
    assert ctrl.guard_intact()


@needs_gcc
def test_all_c_controllers_link_into_one_program(tmp_path, variant_dir):
    """Every symbol is prefixed: all controllers (committed and variants) link together,
    at -O2 with the same warnings; the program prints each struct's size."""
    units = [(_folder(c, variant_dir), n) for n, c in CASES.items()]
    main_c = ['#include <stdio.h>']
    main_c += [f'#include "{n}.h"' for _, n in units]
    main_c += ["int main(void)", "{"]
    for _, n in units:
        main_c += [f"    {{ {n}_state s; {n}_init(&s); {n}_reset(&s);",
                   f"      (void){n}_inner_step(&s, {n}_outer_step(&s, 1.0, 0.0), 0.0, 0.0);",
                   f'      printf("{n} %u\\n", (unsigned)sizeof s); }}']
    main_c += ["    return 0;", "}", ""]
    (tmp_path / "main.c").write_text("\n".join(main_c))
    incs = [arg for d in sorted({d for d, _ in units}) for arg in ("-I", str(d))]
    srcs = [str(d / f"{n}.c") for d, n in units]
    _gcc(GCC_FLAGS + ["-O2"] + incs + ["-o", "prog", "main.c", *srcs, "-lm"], cwd=tmp_path)
    out = subprocess.run([str(tmp_path / "prog")], capture_output=True, text=True, check=True)
    sizes = dict(line.split() for line in out.stdout.splitlines())
    for d, n in units:
        assert int(sizes[n]) == 8 * len(_state_fields(d / f"{n}.h", n)), n


# ============================================================ 3. against the numeric twin
N_OUTER = 250


def _inputs(seed: int, n_outer: int, ratio: int) -> dict[str, list]:
    """Random r, y per outer sample and q, v per inner sample.  The amplitude of each
    outer sample's inputs is log-uniform over 1e-4..3, so limited controllers see both
    saturated and unsaturated samples (the position loop's K2 q term is ~500 q)."""
    rng = np.random.default_rng(seed)
    scale = 10.0 ** rng.uniform(-4.0, 0.5, size=n_outer)
    r = rng.uniform(-1.0, 1.0, n_outer) * scale
    y = rng.uniform(-1.0, 1.0, n_outer) * scale
    q = rng.uniform(-1.0, 1.0, (n_outer, ratio)) * scale[:, None]
    v = rng.uniform(-1.0, 1.0, (n_outer, ratio)) * scale[:, None]
    return {"r": r.tolist(), "y": y.tolist(), "q": q.tolist(), "v": v.tolist()}


def _drive(ctrl, inp: dict, n_outer: int | None = None, c_inner=None,
           watch_w=None) -> dict[str, np.ndarray]:
    """Per outer sample ``k``: ``c = outer_step(r, y)``, then ``inner_ratio`` calls
    ``inner_step(c_inner[k], q, v)`` (``c_inner`` defaults to the controller's own ``c``).
    ``watch_w`` (the twin only) records whether each inner step held the integrator."""
    n = len(inp["r"]) if n_outer is None else n_outer
    cs, us, held = [], [], []
    for k in range(n):
        c = ctrl.outer_step(inp["r"][k], inp["y"][k])
        cs.append(c)
        ci = c if c_inner is None else c_inner[k]
        for q, v in zip(inp["q"][k], inp["v"][k]):
            w0 = watch_w() if watch_w else None
            us.append(ctrl.inner_step(ci, q, v))
            if watch_w:
                held.append(watch_w() == w0)
    return {"c": np.array(cs), "u": np.array(us), "held": np.array(held, dtype=bool)}


def _assert_close(label: str, got: np.ndarray, ref: np.ndarray) -> None:
    """Sample by sample: ``|got - ref| <= 1e-12 max(1, |ref|)``."""
    assert got.shape == ref.shape, label
    err = np.abs(got - ref)
    bad = np.flatnonzero(~(err <= RTOL * np.maximum(1.0, np.abs(ref))))
    if bad.size:
        i = bad[0]
        pytest.fail(f"{label}: {bad.size} of {ref.size} samples differ by more than {RTOL} "
                    f"relative; first at sample {i}: got {got[i]!r}, twin {ref[i]!r} "
                    f"(difference {err[i]:.3e})", pytrace=False)


# Why the inner loops are fed the twin's command sequence rather than their own c:
# the symbolic design and the numeric twin compute N1, N2, Dc independently and agree
# to ~1e-14 relative (2.7e-14 for the friction-omitted position loop), so the outer
# outputs differ by up to ~4e-13 relative.  The position loop's inner law amplifies a
# difference in c by Pp Pv Ti per inner sample into the integrator and then cancels it
# against K2 q in u* = w - K1 v - K2 q, so a chained comparison with the twin would
# measure that conditioning (seen: up to 1e-10 per sample, 7e-12 normwise), not the
# generated code.  Each loop is therefore compared on identical inputs; the chained
# Python-vs-C run below (same coefficients) checks the composition.
#
# The outer law is compared twice: sample by sample at RTOL with the twin's law written
# with the closed forms' coefficients (the generated code against an independent
# implementation of the same law), and normwise with the twin's own design.  The
# position loop's deadbeat coefficients carry the two designs' ~2e-14 disagreement
# through a Diophantine solve of condition ~1e2 and the IIR law: up to ~3e-12 per
# sample, measured, so the normwise bound there is DESIGN_RTOL.
DESIGN_RTOL = 1e-10


def _twin(cfg, *, own_coefficients: bool = False):
    d = design(cfg)
    numeric = numeric_design(cfg.with_gains(Pv=d.Pv, Pp=d.Pp))
    if own_coefficients and numeric["N1"] is not None:
        numeric = {**numeric, "N1": list(d.N1), "N2": list(d.N2), "Dc": list(d.Dc)}
    return twin_law(cfg, numeric)


@pytest.mark.parametrize("name", sorted(CASES))
def test_controllers_match_the_twin_law_sample_by_sample(name, variant_dir, build_dir):
    case = CASES[name]
    cfg = _cfg(case)
    folder = _folder(case, variant_dir)
    ratio = cfg.design.inner_ratio
    seed = int(hashlib.sha256(name.encode()).hexdigest()[:8], 16)
    inp = _inputs(seed, N_OUTER, ratio)

    twin = _twin(cfg)
    ref = _drive(twin, inp, watch_w=lambda: twin.w)
    same = _twin(cfg, own_coefficients=True)
    ref_c = _drive(same, inp)["c"]
    impls = {"python": _import_controller(folder / f"{name}.py").Controller()}
    if GCC is not None:
        impls["C"] = _c_controller(case, variant_dir, build_dir)
    c_in = ref["c"].tolist()       # every inner loop gets the same command sequence
    for lang, ctrl in impls.items():
        got = _drive(ctrl, inp, c_inner=c_in)
        _assert_close(f"{name} [{lang}] outer loop c", got["c"], ref_c)
        assert np.linalg.norm(got["c"] - ref["c"]) <= DESIGN_RTOL * np.linalg.norm(ref["c"]), name
        _assert_close(f"{name} [{lang}] inner loop u", got["u"], ref["u"])
        # reset() returns to the initial behaviour: the same inputs give the same outputs.
        ctrl.reset()
        if lang == "C":
            assert ctrl.state() == [0.0] * len(ctrl.fields) and ctrl.guard_intact()
        again = _drive(ctrl, inp, n_outer=40, c_inner=c_in)
        np.testing.assert_array_equal(again["c"], got["c"][:40])
        np.testing.assert_array_equal(again["u"], got["u"][:40 * ratio])
        fresh = (_import_controller(folder / f"{name}.py").Controller() if lang == "python"
                 else _c_controller(case, variant_dir, build_dir))
        first = _drive(fresh, inp, n_outer=40, c_inner=c_in)
        np.testing.assert_array_equal(again["c"], first["c"])
        np.testing.assert_array_equal(again["u"], first["u"])

    # Chained as in use (each inner loop gets its own controller's c): Python and C,
    # built from the same coefficients, agree normwise over the whole sequence.
    if "C" in impls:
        chained = {}
        for lang, ctrl in impls.items():
            ctrl.reset()
            chained[lang] = _drive(ctrl, inp)
        for key in ("c", "u"):
            a, b = chained["python"][key], chained["C"][key]
            assert np.linalg.norm(a - b) <= RTOL * np.linalg.norm(b), (name, key)

    # The inputs exercise the branches the limits add.
    u, c, held = ref["u"], ref["c"], ref["held"]
    if cfg.limits.u_max is not None:
        sat = np.abs(u) == cfg.limits.u_max
        assert np.any(u == cfg.limits.u_max) and np.any(u == -cfg.limits.u_max), "u saturates"
        assert np.any(~sat), "some u are not saturated"
        assert np.any(sat & held), "anti-windup holds the integrator"
        assert np.any(sat & ~held), "saturated, error driving back: integrating"
        assert not np.any(~sat & held), "unsaturated samples always integrate"
    else:
        assert not np.any(held)
        assert np.max(np.abs(u)) > U_MAX            # the limit would have mattered
    if cfg.limits.c_max is not None:
        clamped = np.abs(c) == cfg.limits.c_max
        assert np.any(clamped) and np.any(~clamped), "c is clamped only sometimes"
    elif cfg.design.controller == "deadbeat":
        assert np.max(np.abs(c)) > C_MAX
    if cfg.design.controller == "pole_placement":
        np.testing.assert_array_equal(c, np.clip(inp["r"], -(cfg.limits.c_max or np.inf),
                                                 cfg.limits.c_max or np.inf))


# ================================================================ 4. fast regeneration
def _constants(text: str) -> dict[str, str]:
    """``{K_0: "0.34...", ...}`` from a generated Python or C file."""
    return dict(re.findall(r"(K_\d|N1_\d|N2_\d|Dc_\d)(?::\s*float)?\s*=\s*([-+\d.e]+)", text))


@pytest.mark.parametrize("config, change", [("velocity_settling.toml", "plant.J=0.0025"),
                                            ("position_settling.toml", "plant.Fv=0.02")])
def test_parameter_change_regenerates_without_sympy(config, change, tmp_path):
    base = load_config(PLAN.parent / config)
    cg.generate(base, name="ctl", out_dir=tmp_path)            # warm-up: same structure
    before = {p.name: p.read_text() for p in tmp_path.iterdir()}
    count = derivation.DERIVATIONS_RUN["count"]

    changed = load_config(PLAN.parent / config, [change])
    assert changed.structure() == base.structure()
    cg.generate(changed, name="ctl", out_dir=tmp_path)
    assert derivation.DERIVATIONS_RUN["count"] == count, "a SymPy derivation ran"
    after = {p.name: p.read_text() for p in tmp_path.iterdir()}
    assert sorted(after) == sorted(before)
    for fname in ("ctl.py", "ctl.c"):
        assert after[fname] != before[fname], fname
        old_c, new_c = _constants(before[fname]), _constants(after[fname])
        assert set(old_c) >= {"K_0", "N1_0", "N2_0"} and set(new_c) == set(old_c), fname
        assert new_c != old_c, fname
    old_m, new_m = (json.loads(x[cg.MANIFEST]) for x in (before, after))
    assert old_m["controllers"]["ctl"]["spec_hash"] != new_m["controllers"]["ctl"]["spec_hash"]

    # From the disk cache too (memory cache cleared), and through the command line.
    derivation.clear_memory_cache()
    status = main(["generate", str(PLAN.parent / config), "--set", change, "--set",
                   "plant.Fc=0.3", "--out", str(tmp_path), "--name", "ctl2"])
    assert status == 0
    assert derivation.DERIVATIONS_RUN["count"] == count, "a SymPy derivation ran"
    assert (tmp_path / "ctl2.py").is_file()


# ======================================================================= 5. bad input
VEL = str(PLAN.parent / "velocity_settling.toml")


def _one_line_error(capsys, status: int, *needles: str) -> str:
    err = capsys.readouterr().err
    assert status == 2, err
    assert err.startswith("symdesign: error: ") and err.count("\n") == 1, repr(err)
    assert "Traceback" not in err
    for n in needles:
        assert n in err, (n, err)
    return err


def test_missing_output_folder(tmp_path, capsys):
    """``generate`` creates a missing folder (as ``mkdir -p``); ``regenerate`` does not."""
    missing = tmp_path / "nope"
    _one_line_error(capsys, main(["regenerate", "--plan", str(PLAN), "--out", str(missing)]),
                    str(missing))
    assert not missing.exists()
    deep = missing / "deeper"
    assert main(["generate", VEL, "--out", str(deep), "--name", "vel"]) == 0
    assert sorted(p.name for p in deep.iterdir()) == ["MANIFEST.json", "vel.c", "vel.h", "vel.py"]


def test_output_path_is_a_regular_file(tmp_path, capsys):
    """Fails for root too (unlike a read-only folder)."""
    f = tmp_path / "file.txt"
    f.write_text("keep\n")
    _one_line_error(capsys, main(["generate", VEL, "--out", str(f)]), str(f))
    assert f.read_text() == "keep\n"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["file.txt"]


def _without_file_permission_override():
    """In the child, before exec: drop CAP_DAC_OVERRIDE and CAP_DAC_READ_SEARCH from the
    bounding set, so that even root obeys a folder's mode bits (``prctl(PR_CAPBSET_DROP)``)."""
    libc = ctypes.CDLL(None, use_errno=True)
    for cap in (1, 2):                       # CAP_DAC_OVERRIDE, CAP_DAC_READ_SEARCH
        if libc.prctl(24, cap, 0, 0, 0) != 0:
            raise OSError(ctypes.get_errno(), "prctl(PR_CAPBSET_DROP) failed")


def test_unwritable_output_folder(tmp_path, capsys):
    """A folder the user may not write into is one line, and nothing is written.

    Root writes anywhere; as root (CI), ``generate`` runs in a child process without the
    capability to override file permissions, so the folder's mode holds for it too.
    """
    ro = tmp_path / "ro"
    ro.mkdir()
    ro.chmod(0o500)
    argv = ["generate", VEL, "--out", str(ro), "--name", "vel"]
    try:
        if os.geteuid() == 0:
            run = subprocess.run([sys.executable, "-m", "symdesign", *argv], capture_output=True, text=True,
                                 preexec_fn=_without_file_permission_override, timeout=300)
            assert run.returncode == 2 and run.stdout == "", (run.returncode, run.stderr)
            assert run.stderr.count("\n") == 1 and run.stderr.startswith("symdesign: error: ")
            assert str(ro) in run.stderr and "Traceback" not in run.stderr
        else:
            _one_line_error(capsys, main(argv), str(ro))
        assert list(ro.iterdir()) == []
    finally:
        ro.chmod(0o700)


@pytest.mark.parametrize("name", ["9bad", "with-dash", "for", "int", "", "a b"])
def test_invalid_name(name, tmp_path, capsys):
    err = _one_line_error(capsys, main(["generate", VEL, "--out", str(tmp_path),
                                        "--name", name]), repr(name))
    assert "identifier" in err
    assert list(tmp_path.iterdir()) == []


@pytest.mark.parametrize("lang", ["rust", "", "python,rust", ","])
def test_unknown_language(lang, tmp_path, capsys):
    err = _one_line_error(capsys, main(["generate", VEL, "--out", str(tmp_path),
                                        "--name", "vel", "--lang", lang]))
    assert "unknown language" in err and "python" in err and "c" in err
    assert list(tmp_path.iterdir()) == []


def test_languages_select_files(tmp_path, capsys):
    assert main(["generate", VEL, "--out", str(tmp_path), "--name", "vel", "--lang", "c"]) == 0
    assert sorted(p.name for p in tmp_path.iterdir()) == ["MANIFEST.json", "vel.c", "vel.h"]
    assert capsys.readouterr().out.split() == [str(tmp_path / "vel.c"), str(tmp_path / "vel.h")]


def _no_temp_files(folder: Path) -> None:
    leftovers = [p.name for p in folder.iterdir() if p.name.endswith(".tmp")]
    assert leftovers == [], leftovers


def test_failed_write_leaves_previous_file_intact(tmp_path, capsys, monkeypatch):
    assert main(["generate", VEL, "--out", str(tmp_path), "--name", "vel"]) == 0
    capsys.readouterr()
    old = {p.name: p.read_bytes() for p in tmp_path.iterdir()}
    seen = []
    real_replace = os.replace

    def failing_replace(src, dst):
        src, dst = Path(src), Path(dst)
        if dst.parent == tmp_path:
            # The new text is fully written to a temporary file beside the target ...
            assert src.parent == tmp_path and src.is_file() and src.read_text() != ""
            seen.append(dst.name)
            raise OSError(28, "No space left on device")   # ... then the rename fails.
        return real_replace(src, dst)

    monkeypatch.setattr(cg_render.os, "replace", failing_replace)
    status = main(["generate", VEL, "--set", "plant.J=0.0031", "--out", str(tmp_path),
                   "--name", "vel"])
    _one_line_error(capsys, status, "No space left on device")
    assert seen, "the write went through os.replace"
    assert {p.name: p.read_bytes() for p in tmp_path.iterdir()} == old
    _no_temp_files(tmp_path)


def test_unchanged_file_is_not_rewritten(tmp_path):
    cfg = load_config(VEL)
    cg.generate(cfg, name="vel", out_dir=tmp_path)
    stamp = {p.name: p.stat().st_mtime_ns for p in tmp_path.iterdir()}
    assert cg_render.write_atomic(tmp_path / "vel.py", (tmp_path / "vel.py").read_text()) is False
    cg.generate(cfg, name="vel", out_dir=tmp_path)
    assert {p.name: p.stat().st_mtime_ns for p in tmp_path.iterdir()} == stamp


def test_failed_manifest_write_is_a_one_line_error(tmp_path, capsys):
    (tmp_path / cg.MANIFEST).mkdir()          # os.replace onto a folder fails, even for root
    status = main(["generate", VEL, "--out", str(tmp_path), "--name", "vel"])
    _one_line_error(capsys, status, cg.MANIFEST)
    _no_temp_files(tmp_path)
