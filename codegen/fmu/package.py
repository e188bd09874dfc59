"""Package a generated C controller as an FMI 2.0 co-simulation FMU (``NAME.fmu``).

The FMU is a zip archive of

- ``modelDescription.xml`` (``templates/modelDescription.xml.jinja``): FMI 2.0,
  co-simulation with model identifier ``NAME``, inputs ``r``, ``q``, ``v``, ``y``,
  outputs ``u``, ``c``, default experiment step ``Ti``;
- ``sources/``: the C backend's ``NAME.c`` and ``NAME.h``, the wrapper ``NAME_fmi2.c``
  (``templates/fmi2.c.jinja``) and the FMI 2.0 headers it includes (``include/``);
- ``binaries/linux64/NAME.so``: those sources compiled with the system's ``gcc``.

The archive is deterministic: entries in sorted order, each dated 1980-01-01 00:00, mode
0644, deflated at level 9; the text entries are byte-identical for the same spec.  The
compiled library is what this machine's ``gcc`` makes of them (docs/embedded.md, FMI export).

Examples
--------
>>> [v["name"] for v in VARIABLES], [v["vr"] for v in VARIABLES]
(['r', 'q', 'v', 'y', 'u', 'c'], [0, 1, 2, 3, 4, 5])
"""

from __future__ import annotations

import hashlib
import io
import platform
import shutil
import subprocess
import tempfile
import uuid
import zipfile
from collections.abc import Mapping
from importlib import metadata
from pathlib import Path
from typing import Any

from symdesign.codegen.render import environment, render_files
from symdesign.codegen.spec import spec_hash
from symdesign.errors import ToolError

__all__ = ["VARIABLES", "HEADERS", "PLATFORM", "build_fmu", "fmu_sources", "deterministic_zip",
           "compile_binary", "fmu_guid"]

#: The FMU's variables in value-reference order (``dependencies`` are 1-based indices of
#: the inputs an output depends on directly, as modelDescription.xml states them).
VARIABLES: tuple[dict[str, Any], ...] = (
    {"name": "r", "vr": 0, "causality": "input", "variability": "continuous", "initial": None,
     "start": "0.0", "description": "reference (sampled every T by the outer law)"},
    {"name": "q", "vr": 1, "causality": "input", "variability": "continuous", "initial": None,
     "start": "0.0", "description": "position (sampled every Ti by the inner law)"},
    {"name": "v", "vr": 2, "causality": "input", "variability": "continuous", "initial": None,
     "start": "0.0", "description": "velocity (sampled every Ti by the inner law)"},
    {"name": "y", "vr": 3, "causality": "input", "variability": "continuous", "initial": None,
     "start": "0.0", "description": "the loop's output (v in a velocity loop, q in a position loop), "
                                   "sampled every T by the outer law"},
    {"name": "u", "vr": 4, "causality": "output", "variability": "discrete", "initial": "calculated",
     "start": None, "description": "motor force, the inner law's output, held over Ti",
     "dependencies": "1 2 3 4"},
    {"name": "c", "vr": 5, "causality": "output", "variability": "discrete", "initial": "calculated",
     "start": None, "description": "command, the outer law's output, held over T",
     "dependencies": "1 4"},
)
#: The FMI 2.0 headers the wrapper includes (``include/``), copied into ``sources/``.
HEADERS = ("fmi2Functions.h", "fmi2FunctionTypes.h", "fmi2TypesPlatform.h")
#: The FMI 2.0 platform folder of the binary.
PLATFORM = "linux64"
#: The date every archive entry carries (the zip format's earliest).
_EPOCH = (1980, 1, 1, 0, 0, 0)
_INCLUDE = Path(__file__).parent / "include"
#: How the binary is compiled (in a temporary folder, sources named relative to it).
CFLAGS = ("-std=c99", "-O2", "-fPIC", "-shared", "-Wall", "-Wextra")


def fmu_guid(sources: Mapping[str, str]) -> str:
    """The FMU's GUID: a UUID drawn from the SHA-256 of its sources and templates, so it
    changes whenever the model (or its description) does and never otherwise.

    >>> fmu_guid({"a.c": "int x;"}) == fmu_guid({"a.c": "int x;"}), fmu_guid({"a.c": "int y;"})[0]
    (True, '{')
    """
    h = hashlib.sha256()
    for template in ("modelDescription.xml.jinja", "fmi2.c.jinja"):
        h.update((Path(__file__).parent / "templates" / template).read_bytes())
    for fname in sorted(sources):
        h.update(fname.encode() + b"\0" + sources[fname].encode() + b"\0")
    return "{" + str(uuid.UUID(bytes=h.digest()[:16], version=4)) + "}"


def _tool() -> str:
    try:
        return f"symdesign {metadata.version('symdesign')}"
    except metadata.PackageNotFoundError:
        return "symdesign"


def fmu_sources(spec: dict[str, Any], c_files: Mapping[str, str] | None = None) -> dict[str, str]:
    """Archive path -> text of every entry but the binary: the model description and ``sources/``.

    ``c_files`` are the C backend's ``NAME.c`` and ``NAME.h`` when already rendered.

    Examples
    --------
    >>> from symdesign.config import load_config
    >>> from symdesign.designs.evaluate import design
    >>> from symdesign.codegen.spec import controller_spec
    >>> spec = controller_spec(design(load_config("examples/velocity_settling.toml")), name="vel")
    >>> sorted(fmu_sources(spec))[:3]
    ['modelDescription.xml', 'sources/fmi2FunctionTypes.h', 'sources/fmi2Functions.h']
    """
    name = spec["name"]
    c = dict(c_files) if c_files is not None else render_files(spec, languages=("c",))
    real = "float" if spec.get("precision", "double") == "float" else "double"
    ctx = {"spec": spec, "name": name, "NAME": name.upper(), "T": repr(float(spec["T"])),
           "Ti": repr(float(spec["Ti"])), "real": real, "zero": "0.0f" if real == "float" else "0.0",
           "variables": VARIABLES, "spec_hash": spec_hash(spec), "tool": _tool(),
           "sources": [f"{name}.c", f"{name}_fmi2.c"]}
    ctx["guid"] = fmu_guid({f"{name}.c": c[f"{name}.c"], f"{name}.h": c[f"{name}.h"]})
    outputs = [{"index": i + 1, "dependencies": v["dependencies"]}
               for i, v in enumerate(VARIABLES) if v["causality"] == "output"]
    env = environment()
    files = {
        "modelDescription.xml": env.get_template("fmu/templates/modelDescription.xml.jinja").render(
            **ctx, outputs=outputs),
        f"sources/{name}.c": c[f"{name}.c"],
        f"sources/{name}.h": c[f"{name}.h"],
        f"sources/{name}_fmi2.c": env.get_template("fmu/templates/fmi2.c.jinja").render(**ctx),
    }
    for header in HEADERS:
        files[f"sources/{header}"] = (_INCLUDE / header).read_text(encoding="utf-8")
    return dict(sorted(files.items()))


def compile_binary(name: str, sources: Mapping[str, str]) -> bytes:
    """``binaries/linux64/NAME.so``: ``sources`` (archive paths ``sources/...``) compiled
    with ``gcc`` (:data:`CFLAGS`) in a temporary folder.

    Raises
    ------
    ToolError
        Not a 64-bit Linux, no ``gcc`` on ``PATH``, or the compilation failed (one line).

    Examples
    --------
    >>> compile_binary("x", {"sources/x.c": "int x_one(void) { return 1; }"})[1:4]
    b'ELF'
    >>> compile_binary("x", {"sources/x.c": "int x_one(void) { return }"})  # doctest: +ELLIPSIS
    Traceback (most recent call last):
    ...
    symdesign.errors.ToolError: gcc failed (1) building x.so for the FMU: x.c:1:...: error: expected expression...
    """
    if platform.system() != "Linux" or platform.architecture()[0] != "64bit":
        raise ToolError(f"--lang fmu builds a binary for {PLATFORM} (64-bit Linux) only, and this is "
                        f"{platform.system()} {platform.architecture()[0]}; generate the C (--lang c) "
                        "and build the FMU with its sources there")
    gcc = shutil.which("gcc")
    if gcc is None:
        raise ToolError("--lang fmu compiles the FMU's binary with gcc, which is not on PATH; install "
                        "it (Debian: apt-get install gcc) or leave fmu out of --lang")
    with tempfile.TemporaryDirectory(prefix="symdesign-fmu-") as tmp:
        c_names = []
        for path, text in sources.items():
            fname = path.split("/", 1)[1]
            Path(tmp, fname).write_text(text, encoding="utf-8")
            if fname.endswith(".c"):
                c_names.append(fname)
        cmd = [gcc, *CFLAGS, "-o", f"{name}.so", *sorted(c_names), "-lm"]
        try:
            out = subprocess.run(cmd, cwd=tmp, capture_output=True, text=True, check=False)
        except OSError as exc:
            raise ToolError(f"cannot run {gcc!r} to build the FMU's binary: {exc.strerror or exc}") from None
        if out.returncode != 0:
            first = next((ln for ln in out.stderr.splitlines() if "error" in ln), out.stderr.strip()[:200])
            raise ToolError(f"gcc failed ({out.returncode}) building {name}.so for the FMU: {first}")
        return Path(tmp, f"{name}.so").read_bytes()


def deterministic_zip(entries: Mapping[str, str | bytes]) -> bytes:
    """A zip archive of ``entries`` (path -> content) that depends on nothing else.

    Sorted entries, each dated 1980-01-01 00:00, Unix mode 0644, deflated at level 9.

    >>> deterministic_zip({"b": "2", "a": b"1"}) == deterministic_zip({"a": b"1", "b": "2"})
    True
    >>> zipfile.ZipFile(io.BytesIO(deterministic_zip({"b": "2", "a": b"1"}))).namelist()
    ['a', 'b']
    """
    buf = io.BytesIO()
    with zipfile.ZipFile(buf, "w") as zf:
        for path in sorted(entries):
            data = entries[path]
            info = zipfile.ZipInfo(path, date_time=_EPOCH)
            info.compress_type = zipfile.ZIP_DEFLATED
            info.create_system = 3                       # Unix, whatever the host
            info.external_attr = 0o100644 << 16
            zf.writestr(info, data.encode("utf-8") if isinstance(data, str) else data,
                        compress_type=zipfile.ZIP_DEFLATED, compresslevel=9)
    return buf.getvalue()


def build_fmu(spec: dict[str, Any], c_files: Mapping[str, str] | None = None) -> bytes:
    """The bytes of ``NAME.fmu`` for the controller ``spec`` (see the module's docstring).

    Raises :class:`~symdesign.errors.ToolError` when the binary cannot be built
    (:func:`compile_binary`); nothing is written either way.

    Examples
    --------
    >>> from symdesign.config import load_config
    >>> from symdesign.designs.evaluate import design
    >>> from symdesign.codegen.spec import controller_spec
    >>> spec = controller_spec(design(load_config("examples/velocity_settling.toml")), name="vel")
    >>> zipfile.ZipFile(io.BytesIO(build_fmu(spec))).namelist()[:2]
    ['binaries/linux64/vel.so', 'modelDescription.xml']
    """
    sources = fmu_sources(spec, c_files)
    binary = compile_binary(spec["name"], {p: t for p, t in sources.items() if p.startswith("sources/")})
    return deterministic_zip({**sources, f"binaries/{PLATFORM}/{spec['name']}.so": binary})

