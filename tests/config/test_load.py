"""Reading a configuration: every malformed input is one typed error naming the value.

Each case is also run through the command line, where it must be one stderr line
``symdesign: error: ...`` and exit status 2, with no traceback.
"""

from __future__ import annotations

import os
import threading

import pytest

import symdesign
from symdesign.cli import main
from symdesign.config import config_from_dict, load_config
from symdesign.errors import ConfigError, ParameterError

GOOD = """[plant]
J = 0.0023
Fc = 0.28
Fv = 0.0176

[design]
loop = "velocity"
Pv = 50.975
"""
HUGE = "1" + "0" * 400


def one_line_exit_2(capsys, *argv):
    code = main(list(argv))
    out, err = capsys.readouterr()
    assert code == 2, (code, out, err)
    assert err.count("\n") == 1 and err.startswith("symdesign: error: "), err
    assert "Traceback" not in err
    return err


@pytest.mark.parametrize("text, words", [
    (GOOD.replace("J = 0.0023", f"J = {HUGE}"), ["plant.J", "too large for a float"]),
    (GOOD.replace("Pv = 50.975", f"Pv = -{HUGE}"), ["design.Pv", "too large for a float"]),
    ('plant = "abc"\n' + GOOD.split("[design]")[1].join(["[design]", ""]), ["[plant] must be a table", "str"]),
    ("[[plant]]\nJ = 1.0\n" + "[design]" + GOOD.split("[design]")[1], ["[plant] must be a table",
                                                                      "array of tables"]),
    (GOOD + "[[limits]]\nu_max = 1.0\n", ["[limits] must be a table"]),
    ("limits = 1\n" + GOOD, ["[limits] must be a table", "int"]),
    ("compensation = []\n" + GOOD, ["[compensation] must be a table"]),
    (GOOD.split("[design]")[0] + '[[design]]\nloop = "velocity"\nPv = 50.0\n', ["[design] must be a table",
                                                                             "array of tables"]),
])
def test_malformed_file_is_one_typed_error(tmp_path, capsys, text, words):
    path = tmp_path / "cfg.toml"
    path.write_text(text)
    with pytest.raises(ConfigError) as info:
        load_config(path)
    for w in words:
        assert w in str(info.value), (w, str(info.value))
    err = one_line_exit_2(capsys, "design", str(path))
    for w in words:
        assert w in err


@pytest.mark.parametrize("override, words", [
    (f"plant.J={HUGE}", ["plant.J", "401 digits", "too large"]),
    (f"design.sample_time={HUGE}", ["design.sample_time", "too large"]),
    ("plant=3", ["not of the form table.key=value"]),
    (".J=3", ["not of the form table.key=value"]),
])
def test_malformed_override_is_one_typed_error(tmp_path, capsys, override, words):
    path = tmp_path / "cfg.toml"
    path.write_text(GOOD)
    with pytest.raises(ConfigError) as info:
        load_config(path, [override])
    for w in words:
        assert w in str(info.value)
    one_line_exit_2(capsys, "design", str(path), "--set", override)


def _fifo_path(tmp_path):
    fifo = tmp_path / "pipe.toml"
    os.mkfifo(fifo)
    return fifo


def _under_a_file(tmp_path):
    (tmp_path / "V").write_text("x")
    return tmp_path / "V" / "x.toml"


def _symlink_loop(tmp_path):
    (tmp_path / "loop").symlink_to(tmp_path / "loop")
    return tmp_path / "loop"


def _written(name, data):
    def make(tmp_path):
        (tmp_path / name).write_bytes(data)
        return tmp_path / name
    return make


@pytest.mark.parametrize("make, words", [
    (lambda t: t / "missing.toml", ["does not exist"]),
    (lambda t: t, ["is a folder"]),
    (_under_a_file, ["cannot read", "Not a directory"]),
    (_symlink_loop, ["cannot read"]),
    (lambda t: t / ("n" * 300 + ".toml"), ["cannot read", "too long"]),
    (_written("bin.toml", b"\xff\xfe[plant]\n"), ["not UTF-8"]),
    (_written("big.toml", b"#" * (2 << 20)), ["bytes, more than"]),
    (lambda t: "/proc/self/mem", ["cannot read"]),
    (lambda t: "/dev/zero", ["not a regular file"]),
    (_fifo_path, ["not a regular file"]),
])
def test_a_path_that_is_not_a_readable_config_file_is_one_line(tmp_path, capsys, make, words):
    path = make(tmp_path)
    done = threading.Event()

    def read():                      # a FIFO must be refused, not opened (opening blocks)
        with pytest.raises(ConfigError) as info:
            load_config(path)
        read.message = str(info.value)
        done.set()
    worker = threading.Thread(target=read, daemon=True)
    worker.start()
    assert done.wait(10), f"load_config({str(path)[:60]!r}) did not return within 10 s"
    for w in words:
        assert w in read.message, (w, read.message)
    err = one_line_exit_2(capsys, "design", str(path))
    for w in words:
        assert w in err


@pytest.mark.parametrize("call, words", [
    (lambda: load_config(None), ["must be a str or os.PathLike"]),
    (lambda: load_config(3.5), ["must be a str or os.PathLike"]),
    (lambda: load_config(""), ["empty"]),
    (lambda: load_config("examples/velocity_settling.toml", "design.Pv=1"), ["must be a list"]),
    (lambda: load_config("examples/velocity_settling.toml", [3]), ["is not a string"]),
    (lambda: config_from_dict(None), ["must be a mapping"]),
    (lambda: config_from_dict([("plant", {})]), ["must be a mapping"]),
])
def test_wrong_argument_types_raise_config_error(call, words):
    with pytest.raises(ConfigError) as info:
        call()
    for w in words:
        assert w in str(info.value)


def test_with_gains_validates_like_a_file():
    cfg = load_config("examples/velocity_settling.toml")
    with pytest.raises(ParameterError, match=r"design.Pv = -50 must be > 0"):
        cfg.with_gains(Pv=-50)
    with pytest.raises(ParameterError, match=r"design.Pp = nan is not finite"):
        cfg.with_gains(Pp=float("nan"))
    with pytest.raises(ConfigError, match=r"design.Pv = '60' is not a number"):
        cfg.with_gains(Pv="60")
    assert cfg.with_gains(Pv=60).design.Pv == 60.0
    assert symdesign.design(cfg.with_gains(Pv=60)).Pv == 60.0


@pytest.mark.parametrize("override, words", [
    ("design.tracking_degrees=[20, 20]", ["design.tracking_degrees = [20, 20]", "at most 3"]),
    ("design.feedback_degrees=[8, 8]", ["design.feedback_degrees = [8, 8]", "at most 3"]),
    ("design.inner_sample_time=1e-20", ["design.inner_sample_time = 1e-20", "at most 10000"]),
])
def test_work_a_configuration_implies_is_bounded(capsys, override, words):
    """Degrees and inner rates that would take minutes (or forever) are refused at once."""
    with pytest.raises(ParameterError) as info:
        load_config("examples/position_settling.toml", [override])
    for w in words:
        assert w in str(info.value)
    one_line_exit_2(capsys, "design", "examples/position_settling.toml", "--set", override)
