"""An installed symdesign works outside a checkout.

The package is built into a wheel (no build isolation, no index: setuptools and wheel
come from the test environment) from a copy of the sources, and installed, without
its dependencies, into a fresh virtual environment.  That environment gets the test
environment's dependencies through a ``.pth`` file naming its site-packages folders;
the ``.pth`` files *inside* those folders are not processed, so the editable install
of the checkout does not leak in (a test checks that ``symdesign`` is imported from the
fresh environment).  Every command then runs from an empty folder:
``symdesign design`` (with an empty derivation cache of its own, so that SymPy derives
in the installed copy), ``symdesign regenerate`` (whose files must equal the committed
``generated/`` ones byte for byte) and ``symdesign report`` (with the test session's
derivation cache, which the other tests have filled by then).

The build, the environment and the installation take about 10 s; the report, which
simulates 48 runs, most of the rest (about a minute of one core).
"""

from __future__ import annotations

import json
import math
import os
import shutil
import site
import subprocess
import sys
import tomllib
import zipfile
from dataclasses import dataclass
from pathlib import Path

import pytest

pytestmark = pytest.mark.install

ROOT = Path(__file__).resolve().parents[1]
#: What the wheel is built from: the sources the pyproject.toml names.
SOURCES = ("pyproject.toml", "README.md", "LICENSE", "symdesign", "codegen")
#: Three controllers of the committed plan: both loops, a sine reference, pole placement.
PLAN = {
    "vel_case4_step": ("velocity_settling.toml", []),
    "vel_case3_sine": ("velocity_settling.toml", ["design.friction=omit", "reference.kind=sine",
                                                  "reference.amplitude=3.0", "reference.omega=2.0"]),
    "pos_case2": ("position_settling.toml", ["design.controller=pole_placement"]),
}


@dataclass(frozen=True)
class Installed:
    """The built wheel, and the fresh environment symdesign is installed into."""

    wheel: Path
    python: Path
    symdesign: Path
    site_packages: Path
    env: dict[str, str]
    base: Path

    def run(self, *args: str | Path, cwd: Path, timeout: float = 600, **env: str) -> subprocess.CompletedProcess:
        """Run ``args`` in ``cwd`` with the fresh environment's settings (and ``env``); fail on an error."""
        return _check([str(a) for a in args], cwd, {**self.env, **env}, timeout)

    def empty_folder(self, name: str) -> Path:
        path = self.base / "work" / name
        path.mkdir(parents=True)
        return path


def _check(args: list[str], cwd: Path, env: dict[str, str], timeout: float = 600) -> subprocess.CompletedProcess:
    res = subprocess.run(args, cwd=cwd, env=env, capture_output=True, text=True, check=False, timeout=timeout)
    assert res.returncode == 0, f"{args}: exit status {res.returncode}\n{res.stdout}\n{res.stderr}"
    return res


@pytest.fixture(scope="module")
def installed(tmp_path_factory) -> Installed:
    base = tmp_path_factory.mktemp("install")
    env = {k: v for k, v in os.environ.items()
           if k not in ("PYTHONPATH", "PYTHONHOME", "PYTHONSTARTUP", "VIRTUAL_ENV", "PIP_REQUIRE_VIRTUALENV")}
    env.update(PIP_DISABLE_PIP_VERSION_CHECK="1", PYTHONDONTWRITEBYTECODE="1")
    # Build from a copy, so that build/ and *.egg-info never appear in the checkout.
    src = base / "src"
    src.mkdir()
    ignore = shutil.ignore_patterns("__pycache__", "*.pyc")
    for name in SOURCES:
        if (ROOT / name).is_dir():
            shutil.copytree(ROOT / name, src / name, ignore=ignore)
        else:
            shutil.copy2(ROOT / name, src / name)
    _check([sys.executable, "-m", "pip", "wheel", "--quiet", "--no-deps", "--no-build-isolation", "--no-index",
            "--wheel-dir", str(base / "dist"), str(src)], base, env)
    (wheel,) = (base / "dist").glob("symdesign-*.whl")

    venv = base / "venv"
    _check([sys.executable, "-m", "venv", "--without-pip", str(venv)], base, env)
    python = venv / "bin" / "python"
    purelib = Path(_check([str(python), "-c", "import sysconfig; print(sysconfig.get_paths()['purelib'])"],
                          base, env).stdout.strip())
    ours = [p for p in site.getsitepackages() if Path(p).is_dir()]
    if site.ENABLE_USER_SITE and Path(site.getusersitepackages()).is_dir():
        ours.append(site.getusersitepackages())
    (purelib / "_test_environment.pth").write_text("".join(f"{p}\n" for p in ours), encoding="utf-8")
    _check([str(python), "-m", "pip", "install", "--quiet", "--no-deps", "--no-index", "--ignore-installed",
            str(wheel)], base, env)
    return Installed(wheel=wheel, python=python, symdesign=venv / "bin" / "symdesign", site_packages=purelib,
                     env=env, base=base)


def _package_files() -> set[str]:
    """Every file the installed package must hold, as wheel paths: sources and data alike."""
    out = set()
    for folder, prefix in ((ROOT / "symdesign", "symdesign"), (ROOT / "codegen", "symdesign/codegen")):
        for path in folder.rglob("*"):
            if path.is_file() and "__pycache__" not in path.parts and path.suffix != ".pyc":
                out.add(f"{prefix}/{path.relative_to(folder).as_posix()}")
    return out


def test_the_wheel_holds_one_top_level_name_and_every_package_file(installed):
    with zipfile.ZipFile(installed.wheel) as whl:
        names = set(whl.namelist())
        (top_level,) = [n for n in names if n.endswith(".dist-info/top_level.txt")]
        assert whl.read(top_level).decode().split() == ["symdesign"]
        (record,) = [n for n in names if n.endswith(".dist-info/RECORD")]
        recorded = {line.split(",")[0] for line in whl.read(record).decode().splitlines() if line}
    assert {n.split("/")[0] for n in names if ".dist-info/" not in n} == {"symdesign"}
    assert recorded == names
    expected = _package_files()
    assert {"symdesign/codegen/python/templates/controller.py.jinja",
            "symdesign/codegen/c/templates/controller.c.jinja", "symdesign/codegen/c/templates/controller.h.jinja",
            "symdesign/studies/templates/report.html.jinja", "symdesign/studies/configs/velocity_settling.toml",
            "symdesign/studies/configs/position_settling.toml"} <= expected
    assert sorted(expected - names) == [], "missing from the wheel (pyproject.toml packages / package-data)"
    assert sorted(n for n in names - expected if ".dist-info/" not in n) == []


def test_symdesign_is_imported_from_the_fresh_environment(installed):
    here = installed.empty_folder("imports")
    code = ("import importlib.util, symdesign, symdesign.codegen.render as r, symdesign.studies.report as s\n"
            "print(symdesign.__file__); print(r.__file__); print(s.TEMPLATES)\n"
            "print(importlib.util.find_spec('codegen'))")
    lines = installed.run(installed.python, "-c", code, cwd=here).stdout.splitlines()
    for line in lines[:3]:
        assert Path(line).resolve().is_relative_to(installed.site_packages.resolve()), line
        assert not Path(line).is_relative_to(ROOT), line
    assert lines[3] == "None"
    own = sorted(p.name for p in installed.site_packages.iterdir()
                 if not p.name.endswith((".dist-info", ".pth")) and p.name != "__pycache__")
    assert own == ["symdesign"]


VELOCITY = (ROOT / "symdesign" / "studies" / "configs" / "velocity_settling.toml").read_text(encoding="utf-8")
POSITION = (ROOT / "symdesign" / "studies" / "configs" / "position_settling.toml").read_text(encoding="utf-8")


def test_design_from_an_empty_folder(installed):
    here = installed.empty_folder("design")
    cache = installed.base / "cold-cache"
    (here / "axis.toml").write_text(VELOCITY, encoding="utf-8")
    # A cache of its own: the SymPy derivation runs in the installed copy and is stored.
    res = installed.run(installed.symdesign, "design", "axis.toml", "--json", cwd=here,
                        SYMDESIGN_CACHE_DIR=str(cache))
    data = json.loads(res.stdout)
    assert data["loop"] == "velocity"
    assert data["N1"] == pytest.approx([2.1360043], rel=1e-7)
    assert data["Dc"] == pytest.approx([1, 0.19159739], rel=1e-7)
    assert data["controllable"] and data["observable"]
    assert any(p.is_file() for p in cache.rglob("*")), "the derivation was not cached"
    text = installed.run(installed.symdesign, "design", "axis.toml", cwd=here,
                         SYMDESIGN_CACHE_DIR=str(cache)).stdout
    assert text.startswith("velocity loop, design model tanh")
    assert sorted(p.name for p in here.iterdir()) == ["axis.toml"]


def test_regenerate_from_an_empty_folder_writes_the_committed_files(installed):
    here = installed.empty_folder("regenerate")
    (here / "velocity_settling.toml").write_text(VELOCITY, encoding="utf-8")
    (here / "position_settling.toml").write_text(POSITION, encoding="utf-8")
    plan = "".join(f"[[controller]]\nname = {name!r}\nconfig = {cfg!r}\nset = {json.dumps(sets)}\n\n"
                   for name, (cfg, sets) in PLAN.items())
    (here / "plan.toml").write_text(plan, encoding="utf-8")
    assert len(tomllib.loads(plan)["controller"]) == len(PLAN)
    (here / "g").mkdir()
    res = installed.run(installed.symdesign, "regenerate", "--out", "g", "--plan", "plan.toml", cwd=here)
    assert res.stdout.strip() == f"regenerated {3 * len(PLAN) + 1} files in g"
    manifest = json.loads((here / "g" / "MANIFEST.json").read_text(encoding="utf-8"))
    assert sorted(manifest["controllers"]) == sorted(PLAN)
    for name in PLAN:
        for suffix in (".py", ".c", ".h"):
            made = (here / "g" / f"{name}{suffix}").read_bytes()
            assert made == (ROOT / "generated" / f"{name}{suffix}").read_bytes(), f"{name}{suffix}"
    # The generated Python controller runs in the fresh environment.
    code = ("import sys; sys.path.insert(0, 'g'); import vel_case4_step as m\n"
            "c = m.Controller(); print(c.outer_step(1.0, 0.0)); print(c.inner_step(2.0, 0.0, 0.0))")
    out = [float(x) for x in installed.run(installed.python, "-c", code, cwd=here).stdout.split()]
    assert len(out) == 2 and all(math.isfinite(x) for x in out) and out[0] == pytest.approx(2.1360043, rel=1e-7)


def test_report_from_an_empty_folder(installed):
    here = installed.empty_folder("report")
    res = installed.run(installed.symdesign, "report", "--out", "r", "--quiet", cwd=here, timeout=1800)
    assert "(12 scenarios, 48 runs)" in res.stdout, res.stdout
    out = here / "r"
    assert sorted(p.name for p in out.iterdir()) == ["figures", "report.html", "report.json"]
    data = json.loads((out / "report.json").read_text(encoding="utf-8"))
    assert len(data["scenarios"]) == 12
    assert sum(len(s["runs"]) for s in data["scenarios"]) == 48
    for scenario in data["scenarios"]:
        for run in scenario["runs"]:
            assert Path(run["config"]).resolve().is_relative_to(installed.site_packages.resolve()), run["config"]
            assert run["metrics"]["iae"] is not None and math.isfinite(run["metrics"]["iae"])
    summary = data["claims_summary"]
    assert summary["total"] > 0 and 0 < summary["reproduced"] <= summary["total"]
    figures = sorted(p.name for p in (out / "figures").iterdir())
    assert figures == sorted([f"{s['key']}.png" for s in data["scenarios"]]
                             + [Path(entry["figure"]).name for entry in data["loci"]])
    assert all((out / "figures" / f).read_bytes().startswith(b"\x89PNG") for f in figures)
    html = (out / "report.html").read_text(encoding="utf-8")
    assert html.count("data:image/png;base64,") >= 12 + 3
    assert data["title"] in html
