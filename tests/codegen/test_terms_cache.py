"""The printed-terms cache: rendering from it gives the same bytes as printing with
SymPy, for every controller of ``examples/generated.toml`` and every compensation
option; its entries are keyed by the spec's shape and checked like the derivation
cache's.
"""

from __future__ import annotations

import itertools
import json
import logging
from pathlib import Path

import pytest

import symdesign.codegen.generate as cg
import symdesign.codegen.render as render
import symdesign.codegen.terms_cache as tc
from symdesign.codegen.spec import controller_spec
from symdesign.config import ESTIMATORS, FEEDFORWARDS, FF_SHAPES, load_config
from symdesign.designs.evaluate import design
from symdesign.symbolic.cache import entry_digest

PLAN = Path(__file__).resolve().parents[2] / "examples" / "generated.toml"

#: Every valid combination of the compensation options, in both loops (limits on in one of each pair).
COMPENSATION = [
    (config, [f"compensation.feedforward={ff}", f"compensation.estimator={est}"]
     + ([] if ff == "none" else [f"compensation.shape={shape}"])
     + (["compensation.deadzone=0.01"] if ff == "measured" else [])
     + (["limits.u_max=0.5", "limits.c_max=0.8"] if shape == "sgn" else []))
    for config, ff, shape, est in itertools.product(
        ("velocity_settling.toml", "position_settling.toml"), FEEDFORWARDS, FF_SHAPES, ESTIMATORS)
    if not (ff == "none" and (shape == "tanh" or est == "adaptive"))   # (adaptive adapts the feedforward)
]


def _specs():
    for item in cg.plan(PLAN):
        cfg = load_config(PLAN.parent / item["config"], item["set"])
        yield item["name"], controller_spec(design(cfg), name=item["name"])
    for i, (config, sets) in enumerate(COMPENSATION):
        cfg = load_config(PLAN.parent / config, sets)
        yield f"comp{i}", controller_spec(design(cfg), name=f"comp{i}")


@pytest.fixture
def cache_folder(tmp_path, monkeypatch):
    monkeypatch.setenv("SYMDESIGN_CACHE_DIR", str(tmp_path))
    tc.clear_memory_cache()
    yield tmp_path
    tc.clear_memory_cache()


def test_cached_and_uncached_terms_render_the_same_bytes(cache_folder, monkeypatch):
    specs = list(_specs())
    assert len(specs) == len(cg.plan(PLAN)) + 2 * (3 * 2 * 3 + 2)   # 3 feedforwards besides none
    assert sum("compensation" in s for _, s in specs) == 2 * (3 * 2 * 3 + 1)
    printed = []
    real_print = tc._print

    def counting_print(spec, lang):
        printed.append(spec["name"])
        return real_print(spec, lang)

    monkeypatch.setattr(tc, "_print", counting_print)
    cached = {name: render.render_files(spec) for name, spec in specs}        # prints, writes
    assert printed
    tc.clear_memory_cache()
    printed.clear()
    from_disk = {name: render.render_files(spec) for name, spec in specs}     # reads only
    assert printed == [], "a disk-cached entry was printed again"
    monkeypatch.setattr(render, "printed_terms", lambda spec, lang: real_print(spec, lang))
    uncached = {name: render.render_files(spec) for name, spec in specs}      # SymPy each time
    for name, _ in specs:
        assert cached[name] == uncached[name], name
        assert from_disk[name] == uncached[name], name


def test_the_committed_files_render_from_the_cache_unchanged(cache_folder):
    files = cg.render_plan(PLAN)
    tc.clear_memory_cache()
    assert cg.render_plan(PLAN) == files
    committed = {p.name: p.read_text(encoding="utf-8") for p in (PLAN.parent.parent / "generated").iterdir()}
    assert files == committed


def test_numbers_share_an_entry_and_shapes_do_not(cache_folder):
    base = controller_spec(design(load_config(PLAN.parent / "position_settling.toml")), name="p")
    other = controller_spec(design(load_config(PLAN.parent / "position_settling.toml",
                                               ["plant.J=0.0031", "plant.Fc=0.3"])), name="p")
    assert tc.skeleton(base) == tc.skeleton(other) and base != other
    tc.printed_terms(base, "c")
    tc.printed_terms(other, "c")
    assert len(list(cache_folder.glob("terms-c-*.json"))) == 1
    renamed = dict(base, name="q")
    ramp = controller_spec(design(load_config(PLAN.parent / "position_settling.toml",
                                              ["reference.kind=ramp"])), name="p")
    assert len(ramp["N1"]) != len(base["N1"])
    tc.printed_terms(renamed, "c")
    tc.printed_terms(ramp, "c")
    tc.printed_terms(base, "python")
    assert len(list(cache_folder.glob("terms-c-*.json"))) == 3
    assert len(list(cache_folder.glob("terms-python-*.json"))) == 1


BAD = {
    "list": "[]", "null": "null", "string": '"x"', "empty object": "{}", "empty file": "",
}


@pytest.mark.parametrize("case", [*BAD, "empty payload", "edited terms, old digest", "wrong key",
                                  "terms not text"])
def test_a_bad_terms_entry_is_discarded_and_reprinted(cache_folder, case, caplog):
    spec = controller_spec(design(load_config(PLAN.parent / "velocity_settling.toml")), name="v")
    good = tc.printed_terms(spec, "python")
    (path,) = cache_folder.glob("terms-python-*.json")
    data = json.loads(path.read_text(encoding="utf-8"))
    src = tc.terms_source()
    if case in BAD:
        text = BAD[case]
    elif case == "empty payload":
        text = json.dumps(dict(data, payload={}, digest=entry_digest({}, src)))
    elif case == "edited terms, old digest":
        text = json.dumps(dict(data, payload=dict(data["payload"], outer="r*0")))
    elif case == "wrong key":
        text = json.dumps(dict(data, key="terms-python-other"))
    else:
        payload = dict(data["payload"], outer=["r"])
        text = json.dumps(dict(data, payload=payload, digest=entry_digest(payload, src)))
    path.write_text(text, encoding="utf-8")
    tc.clear_memory_cache()
    with caplog.at_level(logging.WARNING, logger="symdesign.symbolic.cache"):
        again = tc.printed_terms(spec, "python")
    assert again == good
    assert len(caplog.records) == 1 and str(path) in caplog.records[0].getMessage()
    assert json.loads(path.read_text(encoding="utf-8"))["payload"] == good      # reprinted whole


def test_a_folder_in_place_of_a_terms_entry_leaves_no_temporary_files(cache_folder, caplog):
    spec = controller_spec(design(load_config(PLAN.parent / "velocity_settling.toml")), name="v")
    good = tc.printed_terms(spec, "c")
    (path,) = cache_folder.glob("terms-c-*.json")
    path.unlink()
    path.mkdir()
    for _ in range(3):
        tc.clear_memory_cache()
        with caplog.at_level(logging.WARNING, logger="symdesign.symbolic.cache"):
            assert tc.printed_terms(spec, "c") == good
    assert len(caplog.records) == 3
    assert not list(cache_folder.glob("*.tmp")) and not list(cache_folder.glob(".*"))


def test_compiled_templates_are_cached_and_a_bad_entry_is_recompiled(cache_folder, caplog):
    """Jinja's compiled template code (template_cache.py): same bytes from the cache, and a
    bad entry is discarded with one warning and recompiled."""
    import jinja2

    from symdesign.codegen.template_cache import CompiledTemplates

    def fresh_render(spec):
        env = jinja2.Environment(loader=jinja2.FileSystemLoader(str(render.BACKENDS)),
                                 undefined=jinja2.StrictUndefined, trim_blocks=True, lstrip_blocks=True,
                                 keep_trailing_newline=True, autoescape=False,
                                 bytecode_cache=CompiledTemplates())
        return {t: env.get_template(t).render(**render._context(spec, t.split("/")[0]))
                for lang in render.LANGUAGES.values() for t, _ in lang}

    spec = controller_spec(design(load_config(PLAN.parent / "velocity_settling.toml")), name="v")
    first = fresh_render(spec)
    entries = sorted(cache_folder.glob("jinja-*.json"))
    assert len(entries) == 3
    texts = {p: p.read_text(encoding="utf-8") for p in entries}
    stamps = {p: p.stat().st_mtime_ns for p in entries}
    assert fresh_render(spec) == first
    assert {p: p.stat().st_mtime_ns for p in entries} == stamps             # read, not rewritten
    for bad in ("null", "{}", json.dumps(dict(json.loads(texts[entries[0]]),
                                              payload={"checksum": "x", "code": "AAAA"}))):
        entries[0].write_text(bad, encoding="utf-8")
        caplog.clear()
        with caplog.at_level(logging.WARNING, logger="symdesign.symbolic.cache"):
            assert fresh_render(spec) == first
        assert len(caplog.records) == 1 and str(entries[0]) in caplog.records[0].getMessage()
        assert entries[0].read_text(encoding="utf-8") == texts[entries[0]]      # recompiled whole
