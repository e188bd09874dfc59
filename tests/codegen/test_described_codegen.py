"""Generated controllers for described plants: ``inner_step`` over the design's states.

The designs are built here by hand, with NumPy and SciPy only, as the conventions of a
described plant's design state them (docs/generated-code.md, "Described plants"): the
loop's linear model ``x' = A x + B u`` over the feedback states, ``K`` placing
``eig(A - B K)`` (Ackermann's formula), the hierarchical loops ``u = w - K x``,
``w' = Pv (rv - v)``, ``rv = Pp (r - q)`` (position) or ``rv = r`` (velocity), the ZOH of
``Tf`` at ``T`` and the two deadbeat Diophantine equations as Sylvester systems.  Those
numbers are put into a rigid :class:`~symdesign.designs.closed_form.Design` with
:func:`dataclasses.replace` (``states``, ``K``, ``Tf``, ``Np`` ... ``Dc``), so the
code generator is tested on the design object it will receive, independently of the
symbolic derivation of described plants.

What is shown:

1. the spec carries ``"states"`` and the whole ``K``; a rigid design's spec has no
   ``"states"`` (its files stay as they were: tests/codegen/test_codegen.py compares
   ``generated/``);
2. the generated Python and C (gcc, ctypes) take ``inner_step(c, q, v, q_l, v_l)``
   (two_mass, position loop) and ``inner_step(c, v, i)`` (a current loop under the
   velocity loop), state ``states`` / ``NAME_STATES`` / ``NAME_N_STATES`` and a
   ``NAME_K_i`` for every gain, and compute the numeric twin's law
   (:class:`symdesign.twin.law.TwinLaw` over the same states) to 1e-12 on random inputs,
   with and without limits, in double direct and delta form; the float variants match
   their C bit for bit;
3. rendering is deterministic; ``generate`` takes the ``Design`` object;
4. what the generated code does not do for a described plant (retune, friction
   compensation, the FMU, a state named like the law's own variables) is refused with
   one typed error naming the option and what is valid.
"""

from __future__ import annotations

import ctypes
import dataclasses
import importlib.util
import json
import shutil
import subprocess
import warnings
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy import signal

import symdesign.codegen.generate as cg
from symdesign import design, load_config
from symdesign.codegen.render import render_files
from symdesign.codegen.spec import controller_spec
from symdesign.config import config_from_dict
from symdesign.errors import ConfigError
from symdesign.twin.law import TwinLaw

ROOT = Path(__file__).resolve().parents[2]
GCC = shutil.which("gcc")
GCC_FLAGS = ["-std=c99", "-Wall", "-Wextra", "-Werror", "-pedantic"]
RTOL = 1e-12

#: Motor and load 1:3; the coupling's resonance sqrt(k (1/J + 1/J_l)) = 100 rad/s,
#: five times the position loop's wn = 20 rad/s.
TWO_MASS = {"J": 0.0023, "Fc": 0.28, "Fv": 0.0176, "structure": "two_mass", "J_l": 0.0069,
            "k": 100.0 ** 2 / (1 / 0.0023 + 1 / 0.0069), "c": 0.01, "Fv_l": 0.0}
CURRENT = {"J": 0.0023, "Fc": 0.28, "Fv": 0.0176, "structure": "rigid_current", "L": 0.002,
           "R": 1.2, "Kt": 0.05, "Ke": 0.05}


# ================================================================ the hand-built designs
def _ackermann(A: np.ndarray, B: np.ndarray, poly: np.ndarray) -> np.ndarray:
    """``K`` with ``det(s I - (A - B K)) = poly`` (monic, descending), single input."""
    n = A.shape[0]
    ctrb = np.hstack([np.linalg.matrix_power(A, i) @ B for i in range(n)])
    pA = sum(c * np.linalg.matrix_power(A, n - i) for i, c in enumerate(poly))
    return (np.linalg.solve(ctrb.T, np.eye(n)[:, -1]) @ pA).ravel()


def _diophantine(a: np.ndarray, b: np.ndarray, nx: int, ny: int) -> tuple[np.ndarray, np.ndarray]:
    """``X, Y`` (ascending in ``q``) with ``a X + b Y = 1``, ``deg X = nx``, ``deg Y = ny``:
    the Sylvester system, one row per power of ``q``."""
    rows = nx + 1 + ny + 1
    M = np.zeros((rows, rows))
    for j in range(nx + 1):
        M[j:j + len(a), j] = a
    for j in range(ny + 1):
        M[j:j + len(b), nx + 1 + j] = b
    rhs = np.zeros(rows)
    rhs[0] = 1.0
    sol = np.linalg.solve(M, rhs)
    return sol[:nx + 1], sol[nx + 1:]


def _hand_design(plant: dict, A, B, states: tuple[str, ...], loop: str, *, wn: float,
                 ratio: float = 3.0, sets: tuple[str, ...] = ()):
    """A described plant's design, by NumPy and SciPy, in a rigid ``Design`` of ``loop``."""
    A, B = np.asarray(A, float), np.asarray(B, float).reshape(-1, 1)
    n = A.shape[0]
    # The rigid case-3 design of the loop (its closed forms are derived once per session
    # for generated/ anyway) lends the object, the rates and Pv, Pp.
    example = "position_settling.toml" if loop == "position" else "velocity_settling.toml"
    rigid = design(load_config(ROOT / "examples" / example, ["design.friction=omit", *sets]))
    data = rigid.config.to_dict()
    data["plant"] = dict(plant)
    # What a described plant's design takes (docs/plants.md): the exact settling rule.
    data["design"].update(settling_rule="exact", settling_time=0.3)
    cfg = config_from_dict(data)
    assert not cfg.plant.is_rigid
    poles = [-wn] + [-ratio * wn] * (n - 1)           # the settling target, repeated poles
    target = np.real(np.poly(poles))
    K = _ackermann(A, B, target)
    iq = states.index("q") if "q" in states else None
    iv = states.index("v")
    Pv, Pp = rigid.Pv, rigid.Pp
    # The closed loop over (x, w): x' = (A - B K) x + B w, w' = Pv (rv - v).
    Acl = np.zeros((n + 1, n + 1))
    Acl[:n, :n] = A - B @ K[None, :]
    Acl[:n, n] = B[:, 0]
    Acl[n, iv] -= Pv
    Bcl = np.zeros((n + 1, 1))
    Ccl = np.zeros((1, n + 1))
    if loop == "position":
        Acl[n, iq] -= Pv * Pp
        Bcl[n, 0] = Pv * Pp
        Ccl[0, iq] = 1.0
    else:
        Bcl[n, 0] = Pv
        Ccl[0, iv] = 1.0
    num, den = signal.ss2tf(Acl, Bcl, Ccl, np.zeros((1, 1)))
    num = np.where(np.abs(num) < 1e-9 * np.abs(num).max(), 0.0, num)   # the relative degree's zeros
    T = cfg.design.sample_time
    dA, dB, dC, dD, _ = signal.cont2discrete((Acl, Bcl, Ccl, np.zeros((1, 1))), T, method="zoh")
    dnum, dden = signal.ss2tf(dA, dB, dC, dD)       # G(z) = b(z)/a(z), both of degree m = n + 1
    # In q = 1/z, ascending: the k-th coefficient is that of z^(m - k); Np(0) = 0, Dp(0) = 1.
    Np, Dp = dnum[0] / dden[0], dden / dden[0]
    Np[0] = 0.0
    m = n + 1
    N2, Dc = _diophantine(Np, Dp, m - 1, m - 1)
    Dc[0] = 1.0                                     # exactly: the q^0 row is Dp(0) Dc(0) = 1
    Dr = np.array([1.0, -1.0])                      # a step's internal model
    N1, Q1 = _diophantine(Np, Dr, 0, m - 1)
    mat = lambda M: [list(map(float, row)) for row in np.atleast_2d(M)]  # noqa: E731
    return dataclasses.replace(
        rigid, config=cfg, states=tuple(states), K=K.tolist(), wn=wn, zeta=None,
        target=target.tolist(), Tf_num=np.trim_zeros(num[0], "f").tolist(), Tf_den=den.tolist(),
        Np=Np.tolist(), Dp=Dp.tolist(), Nr=[1.0], Dr=Dr.tolist(), N1=N1.tolist(), Q1=Q1.tolist(),
        N2=N2.tolist(), Dc=Dc.tolist(), A=mat(A), B=mat(B), C=mat(np.eye(n)[[iq if iq is not None else iv]]),
        D=[[0.0]], _derivation=None)


def _two_mass_design(*sets: str, plant: dict | None = None, wn: float = 20.0):
    p = TWO_MASS if plant is None else plant
    A = [[0, 1, 0, 0],
         [-p["k"] / p["J"], -(p["c"] + p["Fv"]) / p["J"], p["k"] / p["J"], p["c"] / p["J"]],
         [0, 0, 0, 1],
         [p["k"] / p["J_l"], p["c"] / p["J_l"], -p["k"] / p["J_l"], -(p["c"] + p["Fv_l"]) / p["J_l"]]]
    B = [0.0, 1.0 / p["J"], 0.0, 0.0]
    return _hand_design(p, A, B, ("q", "v", "q_l", "v_l"), "position", wn=wn, sets=sets)


def _current_design(*sets: str):
    """The velocity loop of ``rigid_current``: its reduced model's states ``v, i``."""
    p = CURRENT
    A = [[-p["Fv"] / p["J"], p["Kt"] / p["J"]], [-p["Ke"] / p["L"], -p["R"] / p["L"]]]
    B = [0.0, 1.0 / p["L"]]
    return _hand_design(p, A, B, ("v", "i"), "velocity", wn=40.0, sets=sets)


DESIGNS = {
    "tm_pos": lambda: _two_mass_design(),
    "tm_pos_lim": lambda: _two_mass_design("limits.u_max=0.5", "limits.c_max=0.8"),
    "tm_pos_delta": lambda: _two_mass_design("codegen.realization=delta"),
    "tm_pos_float": lambda: _two_mass_design("codegen.precision=float"),
    "cur_vel": lambda: _current_design(),
    "cur_vel_lim": lambda: _current_design("limits.u_max=2.0"),
    "cur_vel_float_delta": lambda: _current_design("codegen.precision=float", "codegen.realization=delta"),
}


@pytest.fixture(scope="module")
def designs() -> dict:
    return {name: make() for name, make in DESIGNS.items()}


@pytest.fixture(scope="module")
def out_dir(tmp_path_factory, designs) -> Path:
    """Every design generated by ``symdesign.codegen.generate.generate`` from the object."""
    out = tmp_path_factory.mktemp("described")
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", cg.QuantizationWarning)
        for name, d in designs.items():
            cg.generate(d, name=name, out_dir=out)
    return out


def test_the_hand_built_designs_are_deadbeat_designs_of_the_stated_degrees(designs):
    """The numbers the generator receives are a design: ``K`` places ``eig(A - B K)``, both
    Diophantine equations hold, ``Np, Dp`` have degree n + 1 (5 for two_mass)."""
    for name, d in designs.items():
        n = len(d.states)
        A, B = np.array(d.A), np.array(d.B).reshape(-1, 1)
        # The characteristic polynomials (repeated poles are ill-conditioned eigenvalues).
        got = np.poly(A - B @ np.array(d.K)[None, :])
        scale = np.abs(d.target)
        assert np.all(np.abs(got - d.target) <= 1e-8 * scale + 1e-12 * scale.max()), name
        assert len(d.Np) == len(d.Dp) == n + 2 and len(d.N2) == len(d.Dc) == n + 1, name
        fb = np.polyadd(np.convolve(d.Np, d.N2)[::-1], np.convolve(d.Dp, d.Dc)[::-1])[::-1]
        tr = np.polyadd(np.convolve(d.Np, d.N1)[::-1], np.convolve(d.Dr, d.Q1)[::-1])[::-1]
        for poly in (fb, tr):
            assert abs(poly[0] - 1.0) < 1e-9 and np.max(np.abs(poly[1:])) < 1e-9, name


# ======================================================================= 1. the spec
def test_the_spec_carries_the_states_and_every_gain(designs):
    d = designs["tm_pos"]
    spec = controller_spec(d, name="tm")
    assert spec["states"] == ["q", "v", "q_l", "v_l"]
    assert spec["K"] == d.K and len(spec["K"]) == 4
    assert len(spec["N2"]) == len(spec["Dc"]) == 5
    assert json.loads(json.dumps(spec, sort_keys=True)) == spec
    rigid = design(load_config(ROOT / "examples" / "position_settling.toml"))
    assert rigid.states == ()
    assert "states" not in controller_spec(rigid, name="pos")


# ============================================================ 2. the generated interface
def _module(path: Path):
    spec = importlib.util.spec_from_file_location(f"_described_{path.stem}", path)
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def test_the_python_controller_takes_the_states_and_states_them(designs, out_dir):
    import inspect
    import typing
    for name, d in designs.items():
        ctl = _module(out_dir / f"{name}.py").Controller
        assert ctl.states == d.states, name
        assert list(inspect.signature(ctl.inner_step).parameters) == ["self", "c", *d.states], name
        hints = typing.get_type_hints(ctl.inner_step)
        assert hints == {"c": float, **{x: float for x in d.states}, "return": float}, name
        assert ctl.K == tuple(d.K) or ctl.K == tuple(np.float32(k).item() for k in d.K), name


def test_the_c_header_states_the_states_and_every_gain(designs, out_dir):
    for name, d in designs.items():
        h = (out_dir / f"{name}.h").read_text()
        N = name.upper()
        real = "float" if "float" in name else "double"
        assert f'#define {N}_STATES "{",".join(d.states)}"' in h
        assert f"#define {N}_N_STATES {len(d.states)}" in h
        for i in range(len(d.K)):
            assert f"#define {N}_K_{i} " in h
        args = "".join(f", {real} {x}" for x in d.states)
        assert f"{real} {name}_inner_step({name}_state *s, {real} c{args});" in h
        c_text = (out_dir / f"{name}.c").read_text()
        assert "(void)q;" not in c_text            # every argument is read


def test_a_rigid_design_on_the_same_path_keeps_inner_step_c_q_v(tmp_path):
    """The rigid axis through the same templates: ``inner_step(c, q, v)``, no ``states``."""
    d = design(load_config(ROOT / "examples" / "velocity_settling.toml"))
    files = render_files(controller_spec(d, name="rig"))
    assert "def inner_step(self, c: float, q: float, v: float) -> float:" in files["rig.py"]
    assert "states" not in files["rig.py"].split("class Controller")[1].split("def ")[0]
    assert "RIG_STATES" not in files["rig.h"]
    assert "double rig_inner_step(rig_state *s, double c, double q, double v)" in files["rig.c"]


# ================================================================ 3. against the twin law
def _twin(d) -> TwinLaw:
    cfg = d.config
    return TwinLaw(N1=d.N1, N2=d.N2, Dc=d.Dc, K=d.K, Pv=d.Pv, Pp=d.Pp, Ti=cfg.design.inner_period,
                   u_max=cfg.limits.u_max, c_max=cfg.limits.c_max, T=cfg.design.sample_time,
                   inner_ratio=cfg.design.inner_ratio, states=d.states)


class _C:
    """A generated C controller through ctypes, ``inner_step`` over ``n`` states."""

    def __init__(self, lib: ctypes.CDLL, name: str, n: int, real=ctypes.c_double, size: int = 64):
        self.buf = (real * size)()
        self._outer = getattr(lib, f"{name}_outer_step")
        self._outer.restype, self._outer.argtypes = real, [ctypes.POINTER(real), real, real]
        self._inner = getattr(lib, f"{name}_inner_step")
        self._inner.restype, self._inner.argtypes = real, [ctypes.POINTER(real), real] + [real] * n
        self._reset = getattr(lib, f"{name}_init")
        self._reset.restype, self._reset.argtypes = None, [ctypes.POINTER(real)]
        self.reset()

    def reset(self) -> None:
        self._reset(self.buf)

    def outer_step(self, r, y):
        return self._outer(self.buf, r, y)

    def inner_step(self, c, *x):
        return self._inner(self.buf, c, *x)


_LIBS: dict[str, ctypes.CDLL] = {}


def _c_lib(out_dir: Path, name: str, float_: bool = False) -> ctypes.CDLL:
    if name not in _LIBS:
        lib = out_dir / f"lib{name}.so"
        flags = GCC_FLAGS + (["-Wdouble-promotion", "-Wfloat-conversion"] if float_ else [])
        res = subprocess.run([GCC, *flags, "-O2", "-shared", "-fPIC", "-I", str(out_dir), "-o", str(lib),
                              str(out_dir / f"{name}.c"), "-lm"], capture_output=True, text=True, check=False)
        assert res.returncode == 0, res.stderr
        _LIBS[name] = ctypes.CDLL(str(lib))
    return _LIBS[name]


def _inputs(seed: int, n_outer: int, ratio: int, n_states: int) -> dict:
    """Random r, y per outer sample and the states per inner sample, each outer sample's
    amplitude log-uniform over 1e-4..3 (so limited controllers saturate sometimes)."""
    rng = np.random.default_rng(seed)
    scale = 10.0 ** rng.uniform(-4.0, 0.5, size=n_outer)
    return {"r": (rng.uniform(-1, 1, n_outer) * scale).tolist(),
            "y": (rng.uniform(-1, 1, n_outer) * scale).tolist(),
            "x": (rng.uniform(-1, 1, (n_outer, ratio, n_states)) * scale[:, None, None]).tolist()}


def _drive(ctrl, inp: dict, c_inner=None) -> dict:
    cs, us = [], []
    for k in range(len(inp["r"])):
        c = ctrl.outer_step(inp["r"][k], inp["y"][k])
        cs.append(c)
        for x in inp["x"][k]:
            us.append(ctrl.inner_step(c if c_inner is None else c_inner[k], *x))
    return {"c": np.array(cs), "u": np.array(us)}


def _close(label: str, got: np.ndarray, ref: np.ndarray, rtol: float = RTOL) -> None:
    err = np.abs(got - ref)
    bad = np.flatnonzero(~(err <= rtol * np.maximum(1.0, np.abs(ref))))
    assert not bad.size, (f"{label}: {bad.size} of {ref.size} samples differ; first at {bad[0]}: "
                          f"{got[bad[0]]!r} vs the twin's {ref[bad[0]]!r}")


@pytest.mark.parametrize("name", [n for n in DESIGNS if "float" not in n])
def test_python_and_c_compute_the_twin_law_on_random_inputs(name, designs, out_dir):
    d = designs[name]
    ratio = d.config.design.inner_ratio
    inp = _inputs(sum(map(ord, name)), 200, ratio, len(d.states))
    twin = _twin(d)
    ref = _drive(twin, inp)
    impls = {"python": _module(out_dir / f"{name}.py").Controller()}
    if GCC is not None:
        impls["C"] = _C(_c_lib(out_dir, name), name, len(d.states))
    lim = d.config.limits.u_max
    if lim is not None:
        assert 0 < np.mean(np.abs(ref["u"]) == lim) < 1, "the limit is hit sometimes, not always"
    for lang, ctrl in impls.items():
        # Each loop on identical inputs: the inner loop gets the twin's command sequence.
        got = _drive(ctrl, inp, c_inner=ref["c"].tolist())
        _close(f"{name} [{lang}] c", got["c"], ref["c"])
        _close(f"{name} [{lang}] u", got["u"], ref["u"])
        ctrl.reset()
        again = _drive(ctrl, inp, c_inner=ref["c"].tolist())
        np.testing.assert_array_equal(again["u"], got["u"])


@pytest.mark.skipif(GCC is None, reason="gcc is not installed")
@pytest.mark.parametrize("name", ["tm_pos_float", "cur_vel_float_delta"])
def test_the_float_controller_matches_its_c_bit_for_bit_and_the_twin_to_float_rounding(name, designs, out_dir):
    d = designs[name]
    ratio = d.config.design.inner_ratio
    # 15 outer samples: driven open loop by random y, this design's compensator 1/Dc is
    # unstable (its files say so), so c grows by ~30 per sample.
    inp = _inputs(5, 15, ratio, len(d.states))
    py = _drive(_module(out_dir / f"{name}.py").Controller(), inp)
    c = _drive(_C(_c_lib(out_dir, name, float_=True), name, len(d.states), real=ctypes.c_float), inp)
    np.testing.assert_array_equal(py["c"], c["c"])
    np.testing.assert_array_equal(py["u"], c["u"])
    twin = _drive(_twin(d), inp, c_inner=py["c"].tolist())
    for key in ("c", "u"):
        assert np.linalg.norm(py[key] - twin[key]) <= 1e-4 * np.linalg.norm(twin[key]), key


@settings(max_examples=max(5, settings().max_examples // 10), deadline=None)
@given(inertia_ratio=st.floats(0.2, 5.0), resonance=st.floats(2.0, 10.0), c=st.floats(0.0, 0.05),
       Fv_l=st.floats(0.0, 0.02), wn=st.floats(5.0, 40.0), seed=st.integers(0, 2**31))
def test_random_two_mass_parameters_give_the_twin_law(inertia_ratio, resonance, c, Fv_l, wn, seed,
                                                      tmp_path_factory):
    """Random inertias, stiffness (the resonance a multiple of wn), damping and gains, with
    the settling target's repeated poles: the generated Python computes the twin's law."""
    J = TWO_MASS["J"]
    plant = {**TWO_MASS, "J_l": J * inertia_ratio, "c": c, "Fv_l": Fv_l,
             "k": (resonance * wn) ** 2 / (1 / J + 1 / (J * inertia_ratio))}
    d = _two_mass_design(plant=plant, wn=wn)
    name = f"tm_rand_{seed}"
    folder = tmp_path_factory.mktemp("random")
    files = render_files(controller_spec(d, name=name), languages=("python",))
    (folder / f"{name}.py").write_text(files[f"{name}.py"])
    ratio = d.config.design.inner_ratio
    inp = _inputs(seed, 12, ratio, 4)
    ref = _drive(_twin(d), inp)
    got = _drive(_module(folder / f"{name}.py").Controller(), inp, c_inner=ref["c"].tolist())
    _close(f"{name} c", got["c"], ref["c"])
    _close(f"{name} u", got["u"], ref["u"])


# ============================================================== 4. determinism, the API
def test_rendering_is_deterministic_and_generate_rewrites_nothing(designs, out_dir, tmp_path):
    d = designs["tm_pos"]
    first = render_files(controller_spec(d, name="tm_pos"))
    assert first == render_files(controller_spec(_two_mass_design(), name="tm_pos"))
    for fname, text in first.items():
        assert (out_dir / fname).read_text() == text
    paths = cg.generate(d, name="tm_pos", out_dir=tmp_path)
    stamp = {p.name: p.stat().st_mtime_ns for p in tmp_path.iterdir()}
    cg.generate(d, name="tm_pos", out_dir=tmp_path)
    assert {p.name: p.stat().st_mtime_ns for p in tmp_path.iterdir()} == stamp
    assert sorted(p.name for p in paths) == ["tm_pos.c", "tm_pos.h", "tm_pos.py"]
    entry = json.loads((tmp_path / cg.MANIFEST).read_text())["controllers"]["tm_pos"]
    assert entry["source"]["config"]["plant"]["structure"] == "two_mass"
    assert entry["quantization"]["stable"] is True


def test_generate_from_a_rigid_design_object_writes_what_its_config_writes(tmp_path):
    cfg = load_config(ROOT / "examples" / "velocity_settling.toml")
    a = cg.generate(cfg, name="vel", out_dir=tmp_path / "a")
    b = cg.generate(design(cfg), name="vel", out_dir=tmp_path / "b")
    assert [p.name for p in a] == [p.name for p in b]
    for pa, pb in zip(a, b):
        assert pa.read_bytes() == pb.read_bytes(), pa.name
    ma, mb = (json.loads((tmp_path / x / cg.MANIFEST).read_text()) for x in "ab")
    assert ma == mb


def test_the_generated_python_passes_ruff(out_dir):
    ruff = Path(__import__("sys").executable).with_name("ruff")
    res = subprocess.run([str(ruff), "check", "--isolated", "--no-cache", *map(str, sorted(out_dir.glob("*.py")))],
                         capture_output=True, text=True, check=False)
    assert res.returncode == 0, res.stdout + res.stderr


# ================================================================== 5. what is refused
@pytest.mark.parametrize("sets, words", [
    (("codegen.retune=true",), ["codegen.retune", "rigid axis", "two_mass"]),
    (("compensation.feedforward=reference",), ["[compensation]", "rigid axis", "feedforward = 'none'"]),
])
def test_what_the_generated_code_does_not_do_is_one_typed_error(sets, words, tmp_path):
    d = _two_mass_design(*sets)
    with pytest.raises(ConfigError) as exc:
        cg.generate(d, name="tm", out_dir=tmp_path / "out")
    msg = str(exc.value)
    assert "\n" not in msg and all(w in msg for w in words), msg
    assert not (tmp_path / "out").exists()


def test_the_fmu_and_clashing_state_names_are_refused(designs, tmp_path):
    with pytest.raises(ConfigError, match="lang fmu.*choose from python, c"):
        cg.generate(designs["tm_pos"], name="tm", out_dir=tmp_path, languages=("python", "fmu"))
    bad = dataclasses.replace(designs["cur_vel"], states=("v", "u"))
    with pytest.raises(ConfigError, match="state 'u' cannot be an argument"):
        controller_spec(bad, name="cur")
    with pytest.raises(ConfigError, match="gains K for the 3 states"):
        controller_spec(dataclasses.replace(designs["cur_vel"], states=("v", "i", "z")), name="cur")
    with pytest.raises(ConfigError, match="cannot generate a controller from a dict"):
        cg.generate({"plant": {}}, name="x", out_dir=tmp_path)
    assert not list(tmp_path.iterdir())


def test_the_cli_refuses_an_ill_conditioned_described_design_and_writes_nothing(tmp_path, one_line_error):
    # The two-mass plant with the default 10 ms sample time against its default settling
    # time: Np and Dp are numerically not coprime, so there is no reliable deadbeat law
    # (tests/cli/test_plant_cli.py generates a well-posed described plant's controller).
    from symdesign.cli import main
    cfg = tmp_path / "tm.toml"
    lines = ["[plant]"] + [f"{k} = {json.dumps(v)}" for k, v in TWO_MASS.items()]
    cfg.write_text("\n".join(lines + ["", "[design]", 'loop = "position"', ""]))
    status = main(["generate", str(cfg), "--out", str(tmp_path / "out")])
    one_line_error(status, "numerically not coprime", "Np N2 + Dp Dc = 1")
    assert not (tmp_path / "out").exists()
