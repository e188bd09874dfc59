"""Cross-compile generated C controllers for a Cortex-M4F and run them on QEMU's mps2-an386.

The tests (``tests/codegen/test_cortex_m4.py``) and the benchmark
(``benchmarks/bench_cortex_m4.py``) use these helpers; docs/embedded.md says how.

- :func:`compile_object` builds ``NAME.o`` with :data:`CFLAGS` (the STM32F4/G4 class:
  ``-mcpu=cortex-m4 -mthumb -mfloat-abi=hard -mfpu=fpv4-sp-d16 -O2``, C99, every
  warning an error; float controllers add ``-Wdouble-promotion -Wfloat-conversion``)
  and ``-fstack-usage``;
- :func:`undefined_symbols`, :func:`code_size`, :func:`stack_usage`,
  :func:`static_instructions` read the object with binutils;
- :func:`driver_source` writes a ``main`` that feeds a recorded input sequence (compiled
  in as bit patterns) through the controller and prints every output's bit pattern in
  hex over semihosting; :func:`build_firmware` links it with ``startup.c`` and
  ``mps2_an386.ld`` (beside this file) and newlib's rdimon; :func:`run` runs it in QEMU
  and returns the outputs, exactly.

The tools come from the Debian packages ``gcc-arm-none-eabi``,
``libnewlib-arm-none-eabi`` and ``qemu-system-arm`` (``make setup-arm-qemu``).

Examples
--------
>>> bits_to_float(float_to_bits(0.1, "double"), "double"), hex(float_to_bits(1.0, "float"))
(0.1, '0x3f800000')
"""

from __future__ import annotations

import re
import shutil
import struct
import subprocess
from collections.abc import Sequence
from pathlib import Path

__all__ = ["CFLAGS", "FLOAT_FLAGS", "TARGET", "tools_missing", "compile_object", "undefined_symbols",
           "code_size", "stack_usage", "static_instructions", "driver_source", "build_firmware",
           "run", "float_to_bits", "bits_to_float", "qemu_command"]

#: This folder: startup.c and the linker script.
TARGET = Path(__file__).parent
#: The Cortex-M4F's flags (the issue's) and the warnings the host build uses.
CFLAGS = ["-mcpu=cortex-m4", "-mthumb", "-mfloat-abi=hard", "-mfpu=fpv4-sp-d16", "-O2",
          "-std=c99", "-Wall", "-Wextra", "-Werror", "-pedantic", "-ffunction-sections"]
#: What float controllers must also compile cleanly with.
FLOAT_FLAGS = ["-Wdouble-promotion", "-Wfloat-conversion"]
GCC, NM, SIZE, OBJDUMP = (f"arm-none-eabi-{t}" for t in ("gcc", "nm", "size", "objdump"))
QEMU = "qemu-system-arm"


def tools_missing() -> list[str]:
    """The cross tools and the emulator that are not on ``PATH``."""
    return [t for t in (GCC, NM, SIZE, OBJDUMP, QEMU) if shutil.which(t) is None]


def _run(cmd: Sequence[str], cwd: Path | None = None, timeout: float = 120) -> str:
    out = subprocess.run(list(cmd), cwd=cwd, capture_output=True, text=True, timeout=timeout,
                         check=False)
    if out.returncode != 0:
        raise RuntimeError(f"{' '.join(map(str, cmd))} failed ({out.returncode}):\n{out.stdout}{out.stderr}")
    return out.stdout


def compile_object(folder: Path, name: str, build: Path, *, precision: str = "double") -> Path:
    """``NAME.c`` of ``folder`` compiled into ``build/NAME.o`` (and ``build/NAME.su``)."""
    folder, build = Path(folder).resolve(), Path(build).resolve()
    build.mkdir(parents=True, exist_ok=True)
    obj = build / f"{name}.o"
    flags = CFLAGS + (FLOAT_FLAGS if precision == "float" else [])
    _run([GCC, *flags, "-fstack-usage", "-I", str(folder), "-c", str(folder / f"{name}.c"),
          "-o", str(obj)], cwd=build)
    return obj


def undefined_symbols(obj: Path) -> list[str]:
    """The symbols ``obj`` needs from elsewhere (``__aeabi_dmul`` for software doubles...)."""
    return sorted(line.split()[-1] for line in _run([NM, "-u", str(obj)]).splitlines() if line.strip())


def code_size(obj: Path) -> dict[str, int]:
    """``{"text", "data", "bss"}`` bytes of ``obj`` (``arm-none-eabi-size``)."""
    line = _run([SIZE, str(obj)]).splitlines()[1].split()
    return {"text": int(line[0]), "data": int(line[1]), "bss": int(line[2])}


def stack_usage(build: Path, name: str) -> dict[str, int]:
    """Bytes of stack each function of ``NAME.c`` uses (GCC's ``-fstack-usage`` file)."""
    out = {}
    for line in (build / f"{name}.su").read_text().splitlines():
        where, size, _kind = line.split("\t")
        out[where.rsplit(":", 1)[-1]] = int(size)
    return out


_INSN = re.compile(r"^\s*[0-9a-f]+:\s+(?:[0-9a-f]{4}\s?){1,2}\s+(\S+)")


def static_instructions(obj: Path, function: str) -> dict[str, int | bool]:
    """Instructions in ``function``'s code (from the disassembly) and whether it branches.

    ``{"instructions": n, "branches": k}``: ``k`` counts conditional and unconditional
    branches other than the return; with ``k = 0`` the function is straight-line code
    and ``n`` is exactly the instructions one call executes (the return included).
    """
    text = _run([OBJDUMP, "-d", "--no-show-raw-insn", f"--disassemble={function}", str(obj)])
    count = branches = 0
    inside = False
    for line in text.splitlines():
        if re.match(rf"^[0-9a-f]+ <{re.escape(function)}>:", line):
            inside = True
            continue
        if inside:
            m = re.match(r"^\s*[0-9a-f]+:\s+(\S+)", line)
            if not m:
                if line.strip() == "" and count:
                    break
                continue
            mnem = m.group(1)
            if mnem.startswith(".word") or mnem.startswith(".short"):
                continue                     # literal pool
            count += 1
            if re.fullmatch(r"(b|bl|blx|cbz|cbnz|b\w\w)(\.[nw])?", mnem) or mnem.startswith("it"):
                branches += 1
    return {"instructions": count, "branches": branches}


def float_to_bits(x: float, precision: str) -> int:
    """The IEEE bit pattern of ``x`` in binary32 (``"float"``) or binary64 (``"double"``)."""
    if precision == "float":
        return struct.unpack("<I", struct.pack("<f", x))[0]
    return struct.unpack("<Q", struct.pack("<d", x))[0]


def bits_to_float(bits: int, precision: str) -> float:
    """The value of a binary32 or binary64 bit pattern."""
    if precision == "float":
        return struct.unpack("<f", struct.pack("<I", bits))[0]
    return struct.unpack("<d", struct.pack("<Q", bits))[0]


def driver_source(runs: Sequence[dict]) -> str:
    """A ``main`` that runs each controller of ``runs`` on its recorded inputs, printing outputs.

    Each run is ``{"name", "precision", "inner_ratio", "r", "y", "q", "v"}``.  Outer
    sample ``k`` gets ``r[k], y[k]`` and prints ``c``; each of its inner samples ``j``
    gets that ``c`` and ``q[k R + j], v[k R + j]`` and prints ``u``: one line per output,
    ``NAME c HEX`` / ``NAME u HEX``, the bit pattern of the value.  The controllers'
    names are prefixes of all their symbols, so any number of them link into one program.
    """
    lines = ["/* Driver generated by symdesign.codegen.c.target.cortex_m4: recorded inputs in, "
             "outputs out. */", "#include <stdint.h>", "#include <string.h>", "#include <unistd.h>"]
    lines += [f'#include "{run["name"]}.h"' for run in runs]
    lines += ["", "#define UNUSED __attribute__((unused))",
              "static void put(const char *name, char tag, uint64_t b, int digits)",
              "{",
              "    char line[64]; int n = 0, i;",
              "    while (name[n] != '\\0' && n < 40) { line[n] = name[n]; n++; }",
              "    line[n++] = ' '; line[n++] = tag; line[n++] = ' ';",
              "    for (i = digits - 1; i >= 0; i--) {",
              "        unsigned d = (unsigned)((b >> (4 * i)) & 0xFu);",
              "        line[n++] = (char)(d < 10 ? '0' + d : 'a' + d - 10);",
              "    }",
              "    line[n++] = '\\n';",
              "    (void)write(1, line, (size_t)n);",
              "}",
              "UNUSED static float f_of(uint32_t b) { float x; memcpy(&x, &b, sizeof x); return x; }",
              "UNUSED static double d_of(uint64_t b) { double x; memcpy(&x, &b, sizeof x); return x; }",
              "UNUSED static void put_f(const char *name, char tag, float x)"
              " { uint32_t b; memcpy(&b, &x, sizeof b);"
              " put(name, tag, b, 8); }",
              "UNUSED static void put_d(const char *name, char tag, double x)"
              " { uint64_t b; memcpy(&b, &x, sizeof b);"
              " put(name, tag, b, 16); }", ""]
    for run in runs:
        name, prec, ratio = run["name"], run["precision"], run["inner_ratio"]
        real, word, digits, suffix = (("float", "uint32_t", 8, "f") if prec == "float"
                                      else ("double", "uint64_t", 16, "d"))
        for label in ("r", "y", "q", "v"):
            items = ", ".join(f"0x{float_to_bits(x, prec):0{digits}x}u" for x in run[label])
            lines.append(f"static const {word} {name}_{label.upper()}[{len(run[label])}] = {{{items}}};")
        lines += [f"static void run_{name}(void)", "{",
                  f"    {name}_state s;", "    unsigned k, j;", f"    {name}_init(&s);",
                  f"    for (k = 0; k < {len(run['r'])}u; k++) {{",
                  f"        const {real} c = {name}_outer_step(&s, {suffix}_of({name}_R[k]), "
                  f"{suffix}_of({name}_Y[k]));",
                  f'        put_{suffix}("{name}", \'c\', c);',
                  f"        for (j = 0; j < {ratio}u; j++) {{",
                  f'            put_{suffix}("{name}", \'u\', {name}_inner_step(&s, c, '
                  f"{suffix}_of({name}_Q[k * {ratio}u + j]), {suffix}_of({name}_V[k * {ratio}u + j])));",
                  "        }", "    }", "}", ""]
    lines += ["int main(void)", "{"] + [f"    run_{run['name']}();" for run in runs] + ["    return 0;", "}", ""]
    return "\n".join(lines)


def build_firmware(objects: Sequence[Path], include: Sequence[Path], build: Path, driver: str) -> Path:
    """The ELF of ``driver`` + the controllers' ``objects`` + the start-up, for mps2-an386.

    ``include``: the folders of the controllers' headers.
    """
    build = Path(build).resolve()
    build.mkdir(parents=True, exist_ok=True)
    (build / "driver.c").write_text(driver)
    elf = build / "firmware.elf"
    incs = [x for folder in dict.fromkeys(Path(f).resolve() for f in include) for x in ("-I", str(folder))]
    _run([GCC, *CFLAGS, *FLOAT_FLAGS, "--specs=rdimon.specs", *incs, "-T", str(TARGET / "mps2_an386.ld"),
          "-Wl,--gc-sections", "-o", str(elf), str(TARGET / "startup.c"), str(build / "driver.c"),
          *[str(Path(o).resolve()) for o in objects], "-lm"], cwd=build)
    return elf


def qemu_command(elf: Path) -> list[str]:
    """QEMU on the mps2-an386 board with semihosting output on its standard output."""
    return [QEMU, "-M", "mps2-an386", "-nographic", "-monitor", "none", "-serial", "null",
            "-semihosting-config", "enable=on,target=native", "-kernel", str(elf)]


def run(elf: Path, precisions: dict[str, str], *, timeout: float = 120) -> dict[str, dict[str, list[float]]]:
    """Run ``elf`` in QEMU: ``{name: {"c": [...], "u": [...]}}``, each value exactly as printed.

    ``precisions``: each controller's number type, to read its bit patterns.
    """
    out = _run(qemu_command(elf), timeout=timeout)
    got: dict[str, dict[str, list[float]]] = {name: {"c": [], "u": []} for name in precisions}
    for line in out.splitlines():
        parts = line.split(" ")
        if len(parts) == 3 and parts[0] in got and parts[1] in ("c", "u"):
            got[parts[0]][parts[1]].append(bits_to_float(int(parts[2], 16), precisions[parts[0]]))
    return got
