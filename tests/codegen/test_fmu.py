"""``symdesign generate --lang fmu``: the FMI 2.0 co-simulation FMU, loaded by a real FMI
importer (FMPy), stepped against a recorded input sequence and compared with the generated
Python controller; its model description; the determinism of its archive (docs/embedded.md,
FMI export)."""

from __future__ import annotations

import copy
import importlib.util
import shutil
import subprocess
import zipfile
from pathlib import Path

import fmpy
import numpy as np
import pytest
from fmpy.fmi2 import FMU2Slave
from fmpy.validation import validate_fmu

from symdesign.cli import main
from symdesign.codegen.fmu.package import HEADERS, VARIABLES

ROOT = Path(__file__).resolve().parents[2]
POS = ROOT / "examples" / "position_settling.toml"
VEL = ROOT / "examples" / "velocity_settling.toml"
VR = {v["name"]: v["vr"] for v in VARIABLES}
#: Each FMU: (config, overrides) -- a double position loop with a force limit (its
#: anti-windup branch runs) and a float velocity loop (bit for bit with its Python module).
BUILDS = {"pos_fmu": (POS, ["limits.u_max=3.0"]), "vel_fmu": (VEL, ["codegen.precision=float"])}


def _generate(out: Path, name: str) -> Path:
    config, sets = BUILDS[name]
    args = ["generate", str(config), "--lang", "python,fmu", "--out", str(out), "--name", name]
    for s in sets:
        args += ["--set", s]
    assert main(args) == 0
    return out / f"{name}.fmu"


@pytest.fixture(scope="session")
def built(tmp_path_factory) -> dict[str, Path]:
    """One build of each FMU (and its Python module beside it)."""
    out = tmp_path_factory.mktemp("fmu")
    return {name: _generate(out, name) for name in BUILDS}


def _module(path: Path):
    spec = importlib.util.spec_from_file_location(f"_fmu_{path.stem}", path)
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def _inputs(loop: str, n: int) -> dict[str, np.ndarray]:
    """A recorded input sequence: a reference stepping up and down, a moving axis with noise."""
    rng = np.random.default_rng(13)
    t = np.arange(n) * 0.0005
    r = np.where(t < 0.02, 1.0, -0.5) + 0.1 * np.sin(40 * t)
    q = 0.8 * (1 - np.exp(-t / 0.01)) + 1e-3 * rng.standard_normal(n)
    v = 80 * np.exp(-t / 0.01) + 1e-2 * rng.standard_normal(n)
    return {"r": r, "q": q, "v": v, "y": q if loop == "position" else v}


def _reference(ctl, x: dict[str, np.ndarray]) -> tuple[np.ndarray, np.ndarray]:
    """``u`` and ``c`` of the Python controller stepped as the simulator steps it."""
    ctl.reset()
    us, cs = [], []
    c = 0.0
    for k in range(len(x["r"])):
        if k % ctl.inner_ratio == 0:
            c = ctl.outer_step(x["r"][k], x["y"][k])
        us.append(ctl.inner_step(c, x["q"][k], x["v"][k]))
        cs.append(c)
    return np.array(us), np.array(cs)


def _slave(path: Path, tmp: Path) -> tuple[FMU2Slave, object]:
    md = fmpy.read_model_description(str(path))
    unzipped = fmpy.extract(str(path), unzipdir=str(tmp))
    fmu = FMU2Slave(guid=md.guid, unzipDirectory=unzipped, modelIdentifier=md.coSimulation.modelIdentifier,
                    instanceName="ctl")
    fmu.instantiate()
    return fmu, md


def _run(fmu: FMU2Slave, x: dict[str, np.ndarray], Ti: float) -> tuple[np.ndarray, np.ndarray]:
    """Set the inputs, read the outputs, step: a master resolving the direct feedthrough."""
    fmu.setupExperiment(startTime=0.0)
    fmu.enterInitializationMode()
    fmu.exitInitializationMode()
    us, cs = [], []
    for k in range(len(x["r"])):
        fmu.setReal([VR[n] for n in "rqvy"], [float(x[n][k]) for n in "rqvy"])
        u, c = fmu.getReal([VR["u"], VR["c"]])
        us.append(u)
        cs.append(c)
        fmu.doStep(currentCommunicationPoint=k * Ti, communicationStepSize=Ti)
    return np.array(us), np.array(cs)


def _close(have: np.ndarray, want: np.ndarray, tol: float) -> None:
    scale = max(1.0, float(np.max(np.abs(want))))
    assert np.max(np.abs(have - want)) <= tol * scale, (np.max(np.abs(have - want)), scale)


@pytest.mark.parametrize("name", sorted(BUILDS))
def test_fmu_steps_as_the_python_controller(built, tmp_path, name):
    path = built[name]
    ctl = _module(path.with_suffix(".py")).Controller()
    x = _inputs(ctl.loop, 6 * ctl.inner_ratio + 7)
    u_py, c_py = _reference(ctl, x)
    fmu, md = _slave(path, tmp_path)
    Ti = float(md.defaultExperiment.stepSize)
    assert Ti == pytest.approx(ctl.T / ctl.inner_ratio, rel=1e-15)
    u, c = _run(fmu, x, Ti)
    assert np.ptp(c_py) > 0.1 and np.ptp(u_py) > 0.1            # the sequence moves both laws
    if name == "vel_fmu":                                        # float: the same binary32 operations
        np.testing.assert_array_equal(u, u_py)
        np.testing.assert_array_equal(c, c_py)
    else:
        _close(u, u_py, 1e-12)
        _close(c, c_py, 1e-12)
    # fmi2Reset starts over: the same run gives the same outputs.
    fmu.reset()
    u2, c2 = _run(fmu, x, Ti)
    np.testing.assert_array_equal(u2, u)
    np.testing.assert_array_equal(c2, c)
    # A communication step other than Ti is refused (fmi2Error).
    with pytest.raises(fmpy.fmi1.FMICallException):
        fmu.doStep(currentCommunicationPoint=0.0, communicationStepSize=2 * Ti)
    fmu.terminate()
    fmu.freeInstance()


def test_simulate_fmu_records_what_the_controller_outputs(built):
    """fmpy.simulate_fmu with an input signal: FMPy sets the inputs at t_k, steps, and
    records at t_(k+1) before it sets the next inputs, so the row at t_(k+1) is sample
    k+1 computed from the inputs of t_k (row 0: sample 0 from the inputs of t_0)."""
    path = built["pos_fmu"]
    ctl = _module(path.with_suffix(".py")).Controller()
    n = 4 * ctl.inner_ratio + 3
    x = _inputs(ctl.loop, n)
    Ti = ctl.T / ctl.inner_ratio
    signal = np.array([(k * Ti, *(x[c][k] for c in "rqvy")) for k in range(n)],
                      dtype=[("time", np.float64)] + [(c, np.float64) for c in "rqvy"])
    res = fmpy.simulate_fmu(str(path), stop_time=(n - 1) * Ti, output_interval=Ti, input=signal,
                            output=["u", "c"])
    assert len(res) == n
    ctl.reset()
    want_u, want_c = [], []
    c = 0.0
    for k in range(n):
        j = max(k - 1, 0)                                     # the inputs FMPy has set
        preview = copy.deepcopy(ctl)
        ck = preview.outer_step(x["r"][j], x["y"][j]) if k % ctl.inner_ratio == 0 else c
        want_u.append(preview.inner_step(ck, x["q"][j], x["v"][j]))
        want_c.append(ck)
        if k % ctl.inner_ratio == 0:                          # commit sample k with its own inputs
            c = ctl.outer_step(x["r"][k], x["y"][k])
        ctl.inner_step(c, x["q"][k], x["v"][k])
    _close(res["u"], np.array(want_u), 1e-12)
    _close(res["c"], np.array(want_c), 1e-12)


def test_model_description_and_validation(built):
    path = built["pos_fmu"]
    assert validate_fmu(str(path)) == []
    md = fmpy.read_model_description(str(path), validate=True)
    ctl = _module(path.with_suffix(".py")).Controller()
    assert md.fmiVersion == "2.0"
    assert md.coSimulation is not None and md.modelExchange is None
    assert md.coSimulation.modelIdentifier == "pos_fmu"
    assert float(md.defaultExperiment.stepSize) == pytest.approx(ctl.T / ctl.inner_ratio, rel=1e-15)
    got = {(v.name, v.causality, v.valueReference) for v in md.modelVariables}
    assert got == {(n, "input", VR[n]) for n in "rqvy"} | {(n, "output", VR[n]) for n in "uc"}
    with zipfile.ZipFile(path) as zf:
        names = zf.namelist()
    assert names == sorted(names)
    assert set(names) == {"modelDescription.xml", "binaries/linux64/pos_fmu.so", "sources/pos_fmu.c",
                          "sources/pos_fmu.h", "sources/pos_fmu_fmi2.c",
                          *(f"sources/{h}" for h in HEADERS)}


def test_the_sources_compile_warning_free(built, tmp_path):
    gcc = shutil.which("gcc")
    assert gcc is not None, "gcc is needed for --lang fmu (Debian: apt-get install gcc)"
    for path in built.values():
        with zipfile.ZipFile(path) as zf:
            zf.extractall(tmp_path / path.stem)
        src = tmp_path / path.stem / "sources"
        res = subprocess.run([gcc, "-std=c99", "-Wall", "-Wextra", "-Werror", "-pedantic", "-fsyntax-only",
                              *sorted(str(p) for p in src.glob("*.c"))], capture_output=True, text=True,
                             check=False)
        assert res.returncode == 0, res.stderr


def test_regeneration_is_byte_identical_but_for_the_binary(built, tmp_path):
    again = _generate(tmp_path, "pos_fmu")
    with zipfile.ZipFile(built["pos_fmu"]) as a, zipfile.ZipFile(again) as b:
        assert a.namelist() == b.namelist()
        for info in a.infolist():
            assert info.date_time == (1980, 1, 1, 0, 0, 0)
            if not info.filename.startswith("binaries/"):
                assert a.read(info) == b.read(info), info.filename
    # The binary too, with the same gcc: nothing of the temporary build folder gets into it.
    assert again.read_bytes() == built["pos_fmu"].read_bytes()


def test_a_missing_compiler_is_one_line_and_writes_nothing(tmp_path, monkeypatch, capsys):
    empty = tmp_path / "bin"
    empty.mkdir()
    monkeypatch.setenv("PATH", str(empty))
    out = tmp_path / "out"
    status = main(["generate", str(VEL), "--lang", "python,fmu", "--out", str(out), "--name", "nocc"])
    err = capsys.readouterr().err
    assert status == 2
    assert len(err.strip().splitlines()) == 1 and "gcc" in err, err
    assert not out.exists() or not any(out.iterdir())


def test_the_language_list_names_fmu(capsys):
    assert main(["generate", str(VEL), "--lang", "fortran"]) == 2
    assert "fmu" in capsys.readouterr().err
