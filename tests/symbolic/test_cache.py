"""The derivation cache's safety: every entry is checked before use, a bad one is
discarded with a one-line warning and rebuilt, and is never executed.

The rebuilds here reuse one real SymPy payload (``derivation.payload`` is replaced by
a counter that returns it), so each case costs no derivation; the last test runs a
real one end to end in a fresh process.
"""

from __future__ import annotations

import builtins
import json
import logging
import os
import subprocess
import sys
from pathlib import Path

import pytest

from symdesign.config import Structure
from symdesign.symbolic import cache, derivation

ST = Structure("velocity", "omit", "settling", "deadbeat", "design", "step")
NUMBERS = {"J": 0.0023, "Fc": 0.28, "Fv": 0.0176, "lam": 2.0, "T": 0.01, "Ts": 0.01, "PO": 0.05,
           "Pv": 50.975}
#: Set by an evaluator that must never run.
EXECUTED = "symdesign_test_cache_executed"


@pytest.fixture(scope="module")
def good_payload(symdesign_cache_dir):
    return derivation.payload(ST)


@pytest.fixture
def fresh(tmp_path, monkeypatch, good_payload):
    """An empty cache folder, and ``payload`` counted and cheap; yields the entry's path."""
    monkeypatch.setenv("SYMDESIGN_CACHE_DIR", str(tmp_path))
    cache.clear_memory_cache()
    calls = []

    def payload(structure):
        calls.append(structure)
        return json.loads(json.dumps(good_payload))

    monkeypatch.setattr(derivation, "payload", payload)
    path = tmp_path / f"{ST.key()}-{cache.source_hash()}.json"
    yield path, calls
    cache.clear_memory_cache()
    builtins.__dict__.pop(EXECUTED, None)


def _entry(path: Path) -> dict:
    return json.loads(path.read_text(encoding="utf-8"))


def _assert_good(d, path: Path) -> None:
    out = d.evaluate(NUMBERS)
    assert [round(float(x), 5) for x in out["Dp"]] == [1.0, -0.55015, 0.01832]
    data = _entry(path)
    assert data["format"] == cache.FORMAT
    assert data["digest"] == cache.entry_digest(data["payload"], cache.source_hash())


def _evil_evaluator(text: str) -> str:
    """The stored evaluator with a first statement in ``loop`` that records that it ran."""
    head, body = text.split("\n", 1)
    return f"{head}\n    import builtins; builtins.{EXECUTED} = True\n{body}"


def _envelope(path: Path, **change) -> str:
    data = _entry(path)
    data.update(change)
    return json.dumps(data)


def _bad_texts(path: Path) -> dict[str, str]:
    """Each bad entry, written over a valid one at ``path``."""
    data = _entry(path)
    edited = dict(data["payload"], evaluator=_evil_evaluator(data["payload"]["evaluator"]))
    empty_digest = cache.entry_digest({}, cache.source_hash())
    return {
        "list": "[]",
        "null": "null",
        "string": '"x"',
        "empty object": "{}",
        "empty file": "",
        "not json": "{not json",
        "nested too deeply": "[" * 100_000 + "]" * 100_000,
        "long key": _envelope(path, key="k" * 10_000),
        "empty payload": _envelope(path, payload={}, digest=empty_digest),
        "edited evaluator, old digest": _envelope(path, payload=edited),
        "wrong key": _envelope(path, key="velocity_other-0000000000000000"),
        "old format": _envelope(path, format=1),
        "no digest": _envelope(path, digest=None),
        "digest of other source": _envelope(path, digest=cache.entry_digest(data["payload"], "x" * 16)),
        "payload with a number": _envelope(
            path, payload=dict(data["payload"], evaluator=1),
            digest=cache.entry_digest(dict(data["payload"], evaluator=1), cache.source_hash())),
    }


BAD_CASES = ["list", "null", "string", "empty object", "empty file", "not json", "nested too deeply",
             "long key", "empty payload",
             "edited evaluator, old digest", "wrong key", "old format", "no digest",
             "digest of other source", "payload with a number"]


def test_a_written_entry_is_read_back_without_a_derivation(fresh):
    path, calls = fresh
    cache.derive(ST)
    assert len(calls) == 1 and path.is_file()
    cache.clear_memory_cache()
    _assert_good(cache.derive(ST), path)
    assert len(calls) == 1


@pytest.mark.parametrize("case", BAD_CASES)
def test_a_bad_entry_is_discarded_with_one_warning_and_rebuilt(fresh, case, caplog):
    path, calls = fresh
    cache.derive(ST)
    path.write_text(_bad_texts(path)[case], encoding="utf-8")
    cache.clear_memory_cache()
    before = cache.DERIVATIONS_RUN["count"]
    with caplog.at_level(logging.WARNING, logger="symdesign.symbolic.cache"):
        d = cache.derive(ST)
    warnings = [r.getMessage() for r in caplog.records if r.name == "symdesign.symbolic.cache"]
    assert len(warnings) == 1, warnings
    assert str(path) in warnings[0] and "\n" not in warnings[0] and len(warnings[0]) < 400
    assert len(calls) == 2 and cache.DERIVATIONS_RUN["count"] == before + 1
    _assert_good(d, path)                          # rebuilt whole, over the bad file
    assert not hasattr(builtins, EXECUTED), "a bad entry's evaluator ran"
    cache.clear_memory_cache()                     # and the rebuilt entry is used as is
    caplog.clear()
    with caplog.at_level(logging.WARNING, logger="symdesign.symbolic.cache"):
        cache.derive(ST)
    assert len(calls) == 2 and not caplog.records


def test_an_edited_evaluator_with_a_fresh_digest_is_what_the_digest_admits(fresh):
    """The digest is a check against corruption and stale entries, not a signature: an
    entry rewritten with a matching digest is trusted (the cache folder must be)."""
    path, calls = fresh
    cache.derive(ST)
    data = _entry(path)
    data["payload"]["evaluator"] = _evil_evaluator(data["payload"]["evaluator"])
    data["digest"] = cache.entry_digest(data["payload"], cache.source_hash())
    path.write_text(json.dumps(data), encoding="utf-8")
    cache.clear_memory_cache()
    cache.derive(ST).evaluate(NUMBERS)
    assert getattr(builtins, EXECUTED) is True and len(calls) == 1


def test_a_folder_in_place_of_the_entry_leaves_no_temporary_files(fresh, caplog):
    path, calls = fresh
    path.mkdir(parents=True)
    for _run in range(3):
        cache.clear_memory_cache()
        caplog.clear()
        with caplog.at_level(logging.WARNING, logger="symdesign.symbolic.cache"):
            d = cache.derive(ST)
        assert [round(float(x), 5) for x in d.evaluate(NUMBERS)["Dp"]] == [1.0, -0.55015, 0.01832]
        warnings = [r.getMessage() for r in caplog.records]
        assert len(warnings) == 1 and str(path) in warnings[0], warnings
    assert len(calls) == 3 and path.is_dir()
    assert sorted(p.name for p in path.parent.iterdir()) == [path.name], "temporary files left"


def test_an_unwritable_cache_folder_is_a_warning_not_an_error(tmp_path, monkeypatch, fresh, caplog):
    path, calls = fresh
    blocker = tmp_path / "file"
    blocker.write_text("")
    monkeypatch.setenv("SYMDESIGN_CACHE_DIR", str(blocker / "cache"))   # a folder inside a file
    with caplog.at_level(logging.WARNING, logger="symdesign.symbolic.cache"):
        d = cache.derive(ST)
    assert d.evaluate(NUMBERS)["Dp"] is not None and len(calls) == 1
    assert len(caplog.records) == 1 and "cannot be written" in caplog.records[0].getMessage()


def test_read_entry_checks_the_payload_schema(tmp_path):
    path = tmp_path / "k.json"
    assert cache.write_entry(path, key="k", source="s", payload={"n": 1})
    assert cache.read_entry(path, key="k", source="s", check=lambda p: None) == {"n": 1}
    assert cache.read_entry(path, key="k", source="s", check=lambda p: "is wrong") is None
    assert cache.read_entry(path, key="k", source="t", check=lambda p: None) is None
    assert cache.read_entry(tmp_path / "none.json", key="k", source="s", check=lambda p: None) is None


def test_the_warning_is_one_line_on_stderr(tmp_path):
    """Without logging configured (the command line), one line on stderr naming the file."""
    path = tmp_path / "entry.json"
    path.write_text("null", encoding="utf-8")
    code = ("from pathlib import Path; from symdesign.symbolic.cache import read_entry; "
            f"assert read_entry(Path({str(path)!r}), key='k', source='s', check=lambda p: None) is None")
    res = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert res.stdout == ""
    assert res.stderr.count("\n") == 1 and str(path) in res.stderr, res.stderr
    assert res.stderr.startswith("symdesign: warning: cache entry "), res.stderr


def test_evaluator_arguments_are_the_primary_symbols():
    from symdesign.symbolic.symbols import PRIMARY
    assert cache.ARGUMENTS == tuple(PRIMARY)


def test_the_pipeline_and_the_cache_share_their_vocabulary_not_each_other():
    """The cache runs the pipeline on a miss; the pipeline never imports the cache back
    (both read QUANTITIES and ARGUMENTS from symdesign.symbolic.expressions)."""
    from symdesign.symbolic import expressions
    assert cache.QUANTITIES is expressions.QUANTITIES and cache.ARGUMENTS is expressions.ARGUMENTS
    assert not hasattr(derivation, "cache") and not hasattr(derivation, "derive")


def test_a_bad_entry_in_a_fresh_process_is_rebuilt_by_sympy(tmp_path):
    """End to end: a real derivation rebuilds the entry (the command line's warm path)."""
    code = ("import json; from symdesign.config import Structure; "
            "from symdesign.symbolic import cache; "
            "st = Structure('velocity', 'omit', 'settling', 'deadbeat', 'design', 'step'); "
            "d = cache.derive(st); "
            "print(json.dumps([cache.DERIVATIONS_RUN['count'], [float(x) for x in "
            f"d.evaluate({NUMBERS!r})['Dp']]]))")
    env = dict(os.environ, SYMDESIGN_CACHE_DIR=str(tmp_path))
    first = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True, check=True)
    (path,) = tmp_path.glob("*.json")
    path.write_text("[]", encoding="utf-8")
    again = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True, check=True)
    assert json.loads(again.stdout) == json.loads(first.stdout)
    assert json.loads(again.stdout)[0] == 1
    assert again.stderr.count("\n") == 1 and str(path) in again.stderr
    warm = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True, check=True)
    assert json.loads(warm.stdout)[0] == 0 and warm.stderr == ""
