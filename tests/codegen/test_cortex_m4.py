"""The generated C on an emulated Cortex-M4F (QEMU's mps2-an386, docs/embedded.md).

Every controller of ``generated/`` and float/delta variants of the thesis's position and
velocity laws (and of a 1 kHz position loop) are cross-compiled once per session with
``arm-none-eabi-gcc -mcpu=cortex-m4 -mthumb -mfloat-abi=hard -mfpu=fpv4-sp-d16 -O2`` (plus
C99 and every warning an error; ``-Wdouble-promotion -Wfloat-conversion`` for float), linked
with a driver that feeds a recorded input sequence, and run on QEMU with semihosting.  The
outputs, printed as bit patterns, are compared with

- the generated Python controller of the same precision: bit for bit for float (the same
  operations in the same order, each rounded to binary32); for double, whose Python and C
  terms are printed by SymPy in different orders, within 1e-12 normwise (relative) — the
  host's C and Python agree to that too (tests/codegen/test_codegen.py);
- the numeric twin's law (symdesign.twin.law) on the same inputs: 1e-9 normwise for double,
  1e-4 for float (binary32's 6e-8 relative rounding, amplified by the position loop's
  inner law, which cancels ``w`` against ``K2 q``).

The tools are installed by ``make setup`` (``setup-arm-qemu``); these tests are not
skipped when they are missing: they fail, naming the command that installs them.
"""

from __future__ import annotations

import random
import shutil
import warnings
from pathlib import Path

import numpy as np
import pytest

import symdesign.codegen.generate as cg
from symdesign.codegen.c.target import cortex_m4 as m4
from symdesign.config import load_config
from symdesign.designs.evaluate import design
from symdesign.sim.loader import load_module
from symdesign.twin.design import numeric_design
from symdesign.twin.law import twin_law

ROOT = Path(__file__).resolve().parents[2]
GENERATED = ROOT / "generated"
N_OUTER = 30

#: The variants besides generated/: name -> (config, overrides).
VARIANTS = {
    f"{base}_{p}_{r}": (cfg, sets + [f"codegen.precision={p}", f"codegen.realization={r}"])
    for base, (cfg, sets) in {
        "pos3": ("position_settling.toml", ["design.friction=omit"]),
        "pos4_umax": ("position_settling.toml", ["limits.u_max=3.0"]),
        "vel4": ("velocity_settling.toml", []),
        "vel_pp": ("velocity_settling.toml", ["design.controller=pole_placement"]),
        "pos_1khz": ("position_settling.toml", ["design.friction=omit", "design.sample_time=0.001",
                                                "design.settling_time=0.1"]),
    }.items()
    for p, r in (("float", "direct"), ("float", "delta"), ("double", "delta"))
}


def _committed() -> dict[str, tuple[str, list[str]]]:
    return {item["name"]: (item["config"], item["set"]) for item in cg.plan()}


CONTROLLERS = {**_committed(), **VARIANTS}


@pytest.fixture(scope="session")
def target(tmp_path_factory):
    """Every controller generated (variants) or taken from generated/, cross-compiled, and
    all of them run in one firmware on QEMU, once: name -> facts."""
    missing = m4.tools_missing()
    if missing:
        pytest.fail(f"{', '.join(missing)} missing: run `make setup-arm-qemu` (as root) or "
                    "apt-get install gcc-arm-none-eabi libnewlib-arm-none-eabi qemu-system-arm",
                    pytrace=False)
    root = tmp_path_factory.mktemp("cortex_m4")
    src = root / "src"
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", cg.QuantizationWarning)
        for name, (config, sets) in VARIANTS.items():
            cg.generate(load_config(ROOT / "examples" / config, sets), name=name, out_dir=src)
    out, runs = {}, []
    for name, (config, sets) in CONTROLLERS.items():
        cfg = load_config(ROOT / "examples" / config, sets)
        folder = src if name in VARIANTS else GENERATED
        prec = cfg.codegen.precision
        obj = m4.compile_object(folder, name, root / "obj", precision=prec)
        ratio = cfg.design.inner_ratio
        inp = _inputs(name, ratio)
        runs.append({"name": name, "precision": prec, "inner_ratio": ratio, **inp})
        out[name] = {"cfg": cfg, "folder": folder, "obj": obj, "inputs": inp, "ratio": ratio,
                     "precision": prec}
    elf = m4.build_firmware([t["obj"] for t in out.values()], [src, GENERATED], root / "fw",
                            m4.driver_source(runs))
    got = m4.run(elf, {name: t["precision"] for name, t in out.items()})
    for name, t in out.items():
        t["got"] = got[name]
    return out


def _inputs(name: str, ratio: int) -> dict[str, list[float]]:
    rnd = random.Random(name)
    n_inner = N_OUTER * ratio
    return {"r": [rnd.choice([0.0, 1.0, -0.5]) + rnd.uniform(-0.05, 0.05) for _ in range(N_OUTER)],
            "y": [rnd.uniform(-1.2, 1.2) for _ in range(N_OUTER)],
            "q": [rnd.uniform(-1.2, 1.2) for _ in range(n_inner)],
            "v": [rnd.uniform(-10.0, 10.0) for _ in range(n_inner)]}


def _drive(ctrl, inp, ratio: int) -> dict[str, np.ndarray]:
    cs, us = [], []
    for k in range(N_OUTER):
        c = ctrl.outer_step(inp["r"][k], inp["y"][k])
        cs.append(c)
        for j in range(ratio):
            us.append(ctrl.inner_step(c, inp["q"][k * ratio + j], inp["v"][k * ratio + j]))
    return {"c": np.array(cs), "u": np.array(us)}


def _normwise(a: np.ndarray, b: np.ndarray) -> float:
    return float(np.linalg.norm(a - b) / np.linalg.norm(b))


@pytest.mark.parametrize("name", sorted(CONTROLLERS))
def test_cross_compiled_float_code_has_no_double_helpers(name, target):
    t = target[name]
    helpers = [s for s in m4.undefined_symbols(t["obj"]) if s.startswith("__aeabi_d")]
    if t["precision"] == "float":
        assert helpers == [], f"{name}: the float object calls {helpers}"
    else:
        assert "__aeabi_dmul" in helpers       # double is emulated in software on this FPU


@pytest.mark.parametrize("name", sorted(CONTROLLERS))
def test_target_runs_as_the_python_controller_and_the_twin(name, target):
    t = target[name]
    got = {k: np.array(v) for k, v in t["got"].items()}
    assert len(got["c"]) == N_OUTER and len(got["u"]) == N_OUTER * t["ratio"], "the run is complete"
    py = load_module(t["folder"] / f"{name}.py", name=f"_m4_{name}").Controller()
    want = _drive(py, t["inputs"], t["ratio"])
    for key in ("c", "u"):
        if t["precision"] == "float":
            np.testing.assert_array_equal(got[key], want[key], err_msg=f"{name} {key}: target vs Python")
        else:
            assert _normwise(got[key], want[key]) <= 1e-12, (name, key)
    cfg = t["cfg"]
    d = design(cfg)
    twin = _drive(twin_law(cfg, numeric_design(cfg.with_gains(Pv=d.Pv, Pp=d.Pp))), t["inputs"], t["ratio"])
    tol = 1e-4 if t["precision"] == "float" else 1e-9
    for key in ("c", "u"):
        assert _normwise(got[key], twin[key]) <= tol, (name, key, _normwise(got[key], twin[key]))


def test_the_tools_are_the_projects_own_setup():
    """The Makefile installs the target's tools (CI runs as root on a clean machine)."""
    text = (ROOT / "Makefile").read_text()
    assert "setup: $(BIN)/.installed setup-arm-qemu" in text
    for pkg in ("gcc-arm-none-eabi", "libnewlib-arm-none-eabi", "qemu-system-arm"):
        assert pkg in text
    assert shutil.which("qemu-system-arm") and shutil.which("arm-none-eabi-gcc")
