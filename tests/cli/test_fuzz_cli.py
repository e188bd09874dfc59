"""Property-based fuzzing of the command line with bad configurations and bad flags.

Every generated input is invalid by construction (a bad value of one key, an unknown key,
a table of the wrong type, a malformed override, or a bad flag).  Whatever the command,
symdesign must answer with exit status 2 and exactly one stderr line starting
``symdesign: error:``, print no traceback, and write nothing.
"""

from __future__ import annotations

import contextlib
import io
import os
import warnings
from pathlib import Path

from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from symdesign.cli import main

GOOD = {
    "plant": {"J": "0.0023", "Fc": "0.28", "Fv": "0.0176"},
    "design": {"loop": '"velocity"', "Pv": "50.975"},
}
HUGE = "1" + "0" * 400

#: (table, key, a TOML value that key must refuse)
BAD_VALUES = st.sampled_from([
    ("plant", "J", "0"), ("plant", "J", "-1e-3"), ("plant", "J", '"heavy"'), ("plant", "J", HUGE),
    ("plant", "J", "nan"), ("plant", "J", "inf"), ("plant", "J", "true"), ("plant", "J", "[1, 2]"),
    ("plant", "Fc", "-0.1"), ("plant", "Fv", "-inf"), ("plant", "Fc", "{a = 1}"),
    ("plant", "model", '"magic"'), ("plant", "Fs", "0.5"), ("plant", "sigma0", "1e5"),
    ("design", "loop", '"torque"'), ("design", "loop", "3"), ("design", "friction", '"viscous"'),
    ("design", "method", '"fast"'), ("design", "controller", '"pid"'),
    ("design", "overshoot", "0"), ("design", "overshoot", "100"), ("design", "overshoot", "-5"),
    ("design", "settling_time", "0"), ("design", "sample_time", "-0.01"), ("design", "lam", "0"),
    ("design", "Pv", "-50"), ("design", "Pv", "0"), ("design", "Pv", f"-{HUGE}"),
    ("design", "inner_sample_time", "0.003"), ("design", "inner_sample_time", "1e-20"),
    ("design", "tracking_degrees", "[1]"), ("design", "tracking_degrees", "[20, 20]"),
    ("design", "feedback_degrees", "[-1, 2]"), ("design", "feedback_degrees", '"min"'),
    ("design", "max_extra_degree", "99"), ("design", "peak_command", "-1"),
    ("reference", "kind", '"square"'), ("reference", "amplitude", "0"), ("reference", "omega", "-2"),
    ("reference", "round_digits", "0"), ("limits", "u_max", "0"), ("limits", "c_max", '"big"'),
    ("compensation", "feedforward", '"always"'), ("compensation", "estimator", '"kalman"'),
    ("compensation", "deadzone", "-1"),
])
UNKNOWN_KEYS = st.tuples(st.sampled_from(["plant", "design", "reference", "limits"]),
                         st.from_regex(r"[a-z][a-z_]{0,8}", fullmatch=True)
                         .filter(lambda k: k not in {"J", "Fc", "Fv", "loop", "Pv", "Pp", "lam", "kind",
                                                     "amplitude", "omega", "model", "Fs", "vs", "sigma0",
                                                     "sigma1", "friction", "method", "controller",
                                                     "deadbeat_model", "settling_time", "sample_time",
                                                     "overshoot", "tracking_degrees", "feedback_degrees",
                                                     "inner_sample_time", "peak_command", "peak_force",
                                                     "max_extra_degree", "round_digits", "u_max",
                                                     "c_max"}))
BAD_OVERRIDES = st.sampled_from(["plant.J", "=3", "plant=3", ".J=1", "plant.=1", "design.loop=",
                                 "nosuch.key=1", f"plant.J={HUGE}", "design.Pv=-1"])
COMMANDS = st.sampled_from(["design", "check", "generate", "simulate", "effort", "validate"])


def _toml(data: dict[str, dict[str, str]], extra: str = "") -> str:
    out = []
    for table, values in data.items():
        out.append(f"[{table}]")
        out += [f"{k} = {v}" for k, v in values.items()]
    return "\n".join(out) + "\n" + extra


@st.composite
def bad_inputs(draw):
    """(config text, extra flags) that symdesign must refuse."""
    data = {t: dict(v) for t, v in GOOD.items()}
    extra, flags = "", []
    kind = draw(st.sampled_from(["value", "unknown key", "table", "override", "flag"]))
    if kind == "value":
        table, key, value = draw(BAD_VALUES)
        if table == "compensation" and key == "deadzone":
            data["compensation"] = {"feedforward": '"measured"', key: value}
        else:
            data.setdefault(table, {})[key] = value
    elif kind == "unknown key":
        table, key = draw(UNKNOWN_KEYS)
        data.setdefault(table, {})[key] = "1.0"
    elif kind == "table":
        table = draw(st.sampled_from(["plant", "design", "limits", "compensation", "nosuch"]))
        form = draw(st.sampled_from(["string", "number", "array", "array of tables"]))
        data.pop(table, None)
        extra = {"string": f'{table}_x = "abc"'.replace(f"{table}_x", table),
                 "number": f"{table} = 1", "array": f"{table} = []",
                 "array of tables": f"[[{table}]]\nJ = 1.0"}[form]
        if table == "nosuch" and form == "array of tables":
            extra = "[[nosuch]]\nx = 1"
        text = _toml({}, extra + "\n") + _toml(data) if form != "array of tables" else _toml(data, extra + "\n")
        return text, flags
    elif kind == "override":
        flags = ["--set", draw(BAD_OVERRIDES)]
    else:
        flags = draw(st.sampled_from([["--duration", "-1"], ["--duration", "0"], ["--duration", "nan"],
                                      ["--duration", "1e9"], ["--tol", "-1"], ["--tol", "inf"],
                                      ["--disturbance", "gust"], ["--inner", "hybrid"], ["--lang", "rust"],
                                      ["--name", "9bad"], ["--name", "vel\n"], ["--true-plant", "-2"],
                                      ["--nosuch"]]))
    return _toml(data, extra), flags


_FLAGS_OF = {
    "design": {"--set"}, "check": {"--set", "--tol"}, "generate": {"--set", "--lang", "--name"},
    "simulate": {"--set", "--duration", "--disturbance", "--inner"}, "effort": {"--set", "--true-plant"},
    "validate": {"--set", "--duration", "--tol"},
}


@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture,
                                                                  HealthCheck.too_slow])
@given(case=bad_inputs(), command=COMMANDS)
def test_bad_input_is_one_line_exit_2_and_writes_nothing(tmp_path_factory, case, command):
    text, flags = case
    if flags and flags[0] not in _FLAGS_OF[command] and flags[0] != "--nosuch":
        flags = ["--nosuch"]                     # a flag the command does not take: a usage error
    work = tmp_path_factory.mktemp("fuzz")
    cfg = work / "cfg.toml"
    cfg.write_text(text)
    argv = [command, str(cfg), *flags]
    if command == "generate":
        argv += ["--out", str(work / "out")]
    before = sorted(p.relative_to(work) for p in work.rglob("*"))
    err, out = io.StringIO(), io.StringIO()
    cwd = os.getcwd()
    try:
        with contextlib.redirect_stderr(err), contextlib.redirect_stdout(out), \
                warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")          # a warning printed besides the error is a fault
            code = main(argv)
    finally:
        os.chdir(cwd)
    message = err.getvalue()
    assert code == 2, (argv, text, code, out.getvalue(), message)
    assert message.count("\n") == 1 and message.startswith("symdesign: error: "), (argv, text, message)
    assert "Traceback" not in message
    assert not caught, (argv, [str(w.message) for w in caught])
    assert sorted(p.relative_to(work) for p in work.rglob("*")) == before, (argv, text)
    assert not Path(cwd, "out").exists() or Path(cwd, "out").is_dir()
