"""generate and regenerate never lose nor half-write anything, and touch nothing outside
their output folder.

1. A manifest that lists a path outside the folder, or that is not a manifest at all,
   is a one-line error and nothing is touched; regenerate removes a stale file only
   when its content still has the recorded hash.
2. A generation is validated before anything is written (a target that is a folder,
   a name too long for the file system, a bad plan).
3. Killed at random moments (renames slowed down), ``symdesign generate`` always leaves
   a folder whose manifest is complete and whose listed files are whole; the next run
   leaves it consistent with no temporaries.
4. Concurrent generations into one folder keep every controller's manifest entry.
"""

from __future__ import annotations

import hashlib
import json
import os
import random
import subprocess
import sys
import time
from pathlib import Path

import pytest

import symdesign.codegen.generate as cg
from symdesign.cli import main
from symdesign.fileio import LOCK_NAME, name_max

ROOT = Path(__file__).resolve().parents[2]
PLAN = ROOT / "examples" / "generated.toml"
VEL = str(ROOT / "examples" / "velocity_settling.toml")


def _snapshot(folder: Path) -> dict[str, bytes]:
    return {str(p.relative_to(folder)): (p.read_bytes() if p.is_file() else b"<dir>")
            for p in sorted(folder.rglob("*"))}


def _sha(data: bytes) -> str:
    return hashlib.sha256(data).hexdigest()


# ================================================================ 1. the manifest's paths
def test_regenerate_refuses_manifest_paths_outside_the_folder(tmp_path, one_line_error):
    """The reproducer: ``../victim`` and an absolute path were deleted, exit status 0."""
    out = tmp_path / "out"
    out.mkdir()
    victim, victim2 = tmp_path / "victim", tmp_path / "abs" / "victim2"
    victim2.parent.mkdir()
    for v in (victim, victim2):
        v.write_text("precious\n")
    for listed in ({"../victim": _sha(b"precious\n")}, {str(victim2): _sha(b"precious\n")},
                   {"../victim": "0", str(victim2): "0"}):
        (out / cg.MANIFEST).write_text(json.dumps({"controllers": {"x": {"files": listed}}}))
        before = _snapshot(tmp_path)
        status = main(["regenerate", "--plan", str(PLAN), "--out", str(out)])
        one_line_error(status, cg.MANIFEST, "not inside the folder", next(iter(listed)))
        assert _snapshot(tmp_path) == before
        assert victim.read_text() == victim2.read_text() == "precious\n"
        # generate reads the same manifest (to keep its entries) and refuses it too.
        one_line_error(main(["generate", VEL, "--out", str(out), "--name", "vel"]), cg.MANIFEST)
        assert _snapshot(tmp_path) == before


@pytest.mark.parametrize("content, words", [
    (b"\xff\xfe{}", ["not UTF-8"]),
    (b"{not json", ["not valid JSON"]),
    (b"[1, 2]", ["JSON list, not an object"]),
    (b'{"generator": "someone else"}', ["controllers = None"]),
    (b'{"controllers": 3}', ["controllers = 3"]),
    (b'{"controllers": {"a": 1}}', ["entry 'a'"]),
    (b'{"controllers": {"a": {"files": ["a.py"]}}}', ["entry 'a'", "['a.py']"]),
    (b'{"controllers": {"a": {"files": {"a.py": 5}}}}', ["hash 5"]),
    (b'{"controllers": {"a": {"files": {"MANIFEST.json": "0"}}}}', ["'MANIFEST.json'", "never generates"]),
    (('{"controllers": {"a": {"files": {"%s": "0"}}}}' % LOCK_NAME).encode(), [LOCK_NAME]),
    (b'{"controllers": {"a": {"files": {"sub/a.py": "0"}}}}', ["'sub/a.py'"]),
    (b'{"controllers": {"a": {"files": {"./vel.py": "0"}}}}', ["'./vel.py'"]),
])
@pytest.mark.parametrize("command", ["generate", "regenerate"])
def test_a_manifest_symdesign_cannot_use_is_a_one_line_error(tmp_path, one_line_error, content, words, command):
    (tmp_path / cg.MANIFEST).write_bytes(content)
    (tmp_path / "vel.py").write_text("# mine\n")
    before = _snapshot(tmp_path)
    argv = (["generate", VEL, "--name", "vel"] if command == "generate"
            else ["regenerate", "--plan", str(PLAN)])
    one_line_error(main([*argv, "--out", str(tmp_path)]), str(tmp_path / cg.MANIFEST), *words)
    assert _snapshot(tmp_path) == before


def test_regenerate_removes_only_stale_files_it_generated(tmp_path, capsys):
    assert main(["regenerate", "--plan", str(PLAN), "--out", str(tmp_path)]) == 0
    manifest = json.loads((tmp_path / cg.MANIFEST).read_text())
    (tmp_path / "gone.py").write_text("# generated once\n")
    (tmp_path / "edited.py").write_text("# generated once, then edited\n")
    (tmp_path / "now_a_folder.py").mkdir()
    (tmp_path / "now_a_link.py").symlink_to(tmp_path / "gone.py")
    manifest["controllers"]["old"] = {"files": {
        "gone.py": _sha(b"# generated once\n"), "edited.py": _sha(b"# generated once\n"),
        "now_a_folder.py": _sha(b""), "now_a_link.py": _sha(b"# generated once\n"),
        "never_there.py": _sha(b"")}}
    (tmp_path / cg.MANIFEST).write_text(json.dumps(manifest))
    capsys.readouterr()
    assert main(["regenerate", "--plan", str(PLAN), "--out", str(tmp_path)]) == 0
    out = capsys.readouterr().out
    assert not (tmp_path / "gone.py").exists()
    assert (tmp_path / "edited.py").read_text() == "# generated once, then edited\n"
    assert (tmp_path / "now_a_folder.py").is_dir() and (tmp_path / "now_a_link.py").is_symlink()
    kept = [line for line in out.splitlines() if line.startswith("kept ")]
    assert len(kept) == 3, out
    assert "edited.py" in kept[0] and "edited since it was generated" in kept[0]
    assert "now_a_folder.py" in kept[1] and "now_a_link.py" in kept[2]
    assert "old" not in json.loads((tmp_path / cg.MANIFEST).read_text())["controllers"]
    # Through the API the kept files are passed to on_kept (or warned about).
    with pytest.warns(UserWarning, match="edited.py"):
        manifest["controllers"]["old"] = {"files": {"edited.py": "0"}}
        (tmp_path / cg.MANIFEST).write_text(json.dumps(manifest))
        cg.regenerate(tmp_path, plan_path=PLAN)


# ============================================================== 2. validate before writing
def test_a_target_that_is_a_folder_writes_nothing(tmp_path, one_line_error):
    """The reproducer: the manifest listed three files next to one new ``vel.c``."""
    (tmp_path / "vel.h").mkdir()
    one_line_error(main(["generate", VEL, "--out", str(tmp_path), "--name", "vel"]),
                    str(tmp_path / "vel.h"), "folder", "not a regular file")
    assert _snapshot(tmp_path) == {"vel.h": b"<dir>"}


def test_a_name_too_long_for_the_file_system_writes_nothing(tmp_path, capsys, one_line_error):
    limit = name_max(tmp_path)
    # 240 characters: the files fit (their temporaries' names are shortened); all or nothing.
    long_name = "v" * 240
    assert main(["generate", VEL, "--out", str(tmp_path / "ok"), "--name", long_name]) == 0
    manifest = json.loads((tmp_path / "ok" / cg.MANIFEST).read_text())
    for fname, digest in manifest["controllers"][long_name]["files"].items():
        assert _sha((tmp_path / "ok" / fname).read_bytes()) == digest
    assert sorted(p.name for p in (tmp_path / "ok").iterdir()) == sorted(
        [cg.MANIFEST, *manifest["controllers"][long_name]["files"]])
    # One more than the file system allows for NAME.py: refused, and the folder is not made.
    too_long = "v" * (limit - 2)
    capsys.readouterr()
    one_line_error(main(["generate", VEL, "--out", str(tmp_path / "no"), "--name", too_long]),
                    f"at most {limit}", "--name")
    assert not (tmp_path / "no").exists()


@pytest.mark.parametrize("name", ["vel\n", "vel\r", "\nvel", "vel\x00", "vél\n"])
def test_a_name_with_a_trailing_newline_is_refused(tmp_path, one_line_error, name):
    one_line_error(main(["generate", VEL, "--out", str(tmp_path), "--name", name]),
                    repr(name), "identifier")
    assert list(tmp_path.iterdir()) == []


def test_vary_ranges_are_matched_whole():
    from symdesign.sweep.spec import _PERCENT
    assert _PERCENT.fullmatch("±20%") and not _PERCENT.fullmatch("±20%\n")


@pytest.mark.parametrize("content, words", [
    (b"\xff\xfe", ["not UTF-8"]),
    (b"controller = 1\n", ["controller = 1", "array of tables"]),
    (b"controller = [1]\n", ["1", "not a table"]),
    (b'[[controller]]\nname = 5\nconfig = "velocity_settling.toml"\n', ["name = 5", "identifier"]),
    (b'[[controller]]\nname = "v"\nconfig = 5\n', ["config = 5", "path"]),
    (b'[[controller]]\nname = "v"\nconfig = "velocity_settling.toml"\nset = "design.Pv=1"\n',
     ["set = 'design.Pv=1'", "array of strings"]),
    (b'[[controller]]\nname = "v"\nconfig = "velocity_settling.toml"\nset = [1]\n', ["set = [1]"]),
    (b'[[controller]]\nname = "v"\nconfig = "velocity_settling.toml"\n'
     b'[[controller]]\nname = "v"\nconfig = "position_settling.toml"\n', ["'v'", "two controllers"]),
    (b'[[controller]]\nname = "v\\n"\nconfig = "velocity_settling.toml"\n', ["'v\\n'", "identifier"]),
    (b'title = "x"\n', ["title", "[[controller]]"]),
])
def test_a_bad_plan_is_a_one_line_error_and_writes_nothing(tmp_path, one_line_error, content, words):
    plan_file = tmp_path / "plan.toml"
    plan_file.write_bytes(content)
    # Next to the examples, so that a config path would resolve.
    (tmp_path / "velocity_settling.toml").write_bytes(Path(VEL).read_bytes())
    out = tmp_path / "out"
    out.mkdir()
    one_line_error(main(["regenerate", "--plan", str(plan_file), "--out", str(out)]),
                    str(plan_file), *words)
    assert list(out.iterdir()) == []


def test_a_plan_that_is_a_folder_is_a_one_line_error(tmp_path, one_line_error):
    out = tmp_path / "out"
    out.mkdir()
    one_line_error(main(["regenerate", "--plan", str(tmp_path), "--out", str(out)]),
                    str(tmp_path), "is a folder")
    assert list(out.iterdir()) == []


def test_output_folder_is_created_and_a_file_or_empty_path_refused(tmp_path, capsys, one_line_error):
    out = tmp_path / "a" / "b"
    assert main(["generate", VEL, "--out", str(out), "--name", "vel"]) == 0
    assert sorted(p.name for p in out.iterdir()) == [cg.MANIFEST, "vel.c", "vel.h", "vel.py"]
    capsys.readouterr()
    (tmp_path / "file").write_text("keep\n")
    one_line_error(main(["generate", VEL, "--out", str(tmp_path / "file"), "--name", "vel"]),
                    "is a file")
    one_line_error(main(["generate", VEL, "--out", str(tmp_path / "file" / "sub"),
                                  "--name", "vel"]), str(tmp_path / "file" / "sub"))
    assert (tmp_path / "file").read_text() == "keep\n"
    cwd = os.getcwd()
    os.chdir(tmp_path / "a")
    try:
        for argv in (["generate", VEL, "--name", "vel"], ["regenerate", "--plan", str(PLAN)]):
            one_line_error(main([*argv, "--out", ""]), "empty")
    finally:
        os.chdir(cwd)
    assert sorted(p.name for p in (tmp_path / "a").iterdir()) == ["b"]


# ============================================================ 3. and 4. other processes
SITECUSTOMIZE = '''\
"""Test hook: slow down os.replace and log each call (see tests/codegen/test_generate_safety.py)."""
import os
import time

_delay = float(os.environ.get("SYMDESIGN_TEST_SLOW_REPLACE") or 0)
_log = os.environ.get("SYMDESIGN_TEST_REPLACE_LOG")
if _delay:
    _real_replace = os.replace

    def _slow_replace(src, dst, *args, **kwargs):
        if _log:
            with open(_log, "a") as fh:
                fh.write(os.fspath(dst) + "\\n")
        time.sleep(_delay)
        return _real_replace(src, dst, *args, **kwargs)

    os.replace = _slow_replace
'''


def _env(tmp_path: Path, delay: float, log: Path | None = None) -> dict[str, str]:
    hook = tmp_path / "hook"
    hook.mkdir(exist_ok=True)
    (hook / "sitecustomize.py").write_text(SITECUSTOMIZE)
    env = dict(os.environ)
    env["PYTHONPATH"] = os.pathsep.join([str(hook), *filter(None, [env.get("PYTHONPATH")])])
    env["SYMDESIGN_TEST_SLOW_REPLACE"] = str(delay)
    if log is not None:
        env["SYMDESIGN_TEST_REPLACE_LOG"] = str(log)
    return env


def _generate(out: Path, name: str, *overrides: str) -> list[str]:
    sets = [a for o in overrides for a in ("--set", o)]
    return [sys.executable, "-m", "symdesign", "generate", VEL, "--out", str(out), "--name", name, *sets]


def _reader_view(out: Path) -> tuple[dict, dict[str, str | None]]:
    """What a reader sees: the manifest's controllers and the hash of every file it lists."""
    controllers = json.loads((out / cg.MANIFEST).read_text(encoding="utf-8"))["controllers"]
    hashes = {}
    for entry in controllers.values():
        for fname in entry["files"]:
            p = out / fname
            hashes[fname] = _sha(p.read_bytes()) if p.is_file() else None
    return controllers, hashes


def _identity(path: Path) -> tuple[int, int]:
    st = os.stat(path)
    return st.st_ino, st.st_mtime_ns


def test_generate_killed_at_random_moments_leaves_a_readable_folder(tmp_path):
    """Consistency as :func:`symdesign.codegen.generate.generate` defines it: after every
    SIGKILL the manifest is one of the complete versions, every file it lists exists and
    holds one of the complete versions (never a mix, never half), and when the manifest is
    the killed run's new one, every file matches it; the next run leaves the folder
    consistent, with no temporary and no lock file."""
    out = tmp_path / "out"
    log = tmp_path / "replaced.log"
    delay = 0.25
    env = _env(tmp_path, delay, log)
    versions = (("plant.J=0.0023",), ("plant.J=0.0031",))
    assert main(_generate(out, "other")[3:]) == 0                # in this process: quicker
    files = {}
    for i, v in enumerate(versions):
        t0 = time.monotonic()
        if i == 0:
            assert main(_generate(out, "vel", *v)[3:]) == 0
        else:                                    # as the killed runs will run, and how long
            subprocess.run(_generate(out, "vel", *v), env=env, check=True, capture_output=True)
            whole_run = time.monotonic() - t0
        files[i] = json.loads((out / cg.MANIFEST).read_text())["controllers"]["vel"]["files"]
    other = json.loads((out / cg.MANIFEST).read_text())["controllers"]["other"]
    assert files[0].keys() == files[1].keys() and all(files[0][f] != files[1][f] for f in files[0])

    rng = random.Random(0)
    observed = {"consistent": 0, "mid-update": 0, "committed": 0, "renames done": []}
    for kill in range(10):
        target = kill % 2                            # each run changes every file
        log.unlink(missing_ok=True)
        manifest_before = _identity(out / cg.MANIFEST)
        proc = subprocess.Popen(_generate(out, "vel", *versions[target]), env=env,
                                stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        if kill % 3 == 0:                            # any moment of the run
            time.sleep(rng.uniform(0, whole_run))
        else:                                        # a moment of the writing phase
            deadline = time.monotonic() + 120
            while not log.exists() and proc.poll() is None and time.monotonic() < deadline:
                time.sleep(0.01)
            time.sleep(rng.uniform(0, 4 * delay))
        proc.kill()
        proc.wait()
        observed["renames done"].append(len(log.read_text().splitlines()) if log.exists() else 0)

        controllers, hashes = _reader_view(out)
        assert controllers["other"] == other, "another controller's entry was lost"
        listed = controllers["vel"]["files"]
        assert listed in (files[0], files[1]), "the manifest is not one complete version"
        for fname, digest in hashes.items():
            if fname in files[0]:
                assert digest in (files[0][fname], files[1][fname]), f"{fname} is missing or half-written"
            else:
                assert digest == other["files"][fname]
        consistent = all(hashes[f] == h for f, h in listed.items())
        if _identity(out / cg.MANIFEST) != manifest_before:
            # This run renamed its new manifest into place: only after every file it lists.
            assert listed == files[target] and consistent, "the manifest was renamed before its files"
            observed["committed"] += 1
        observed["consistent" if consistent else "mid-update"] += 1

    print(f"\n10 kills: {observed}")
    assert observed["mid-update"] + observed["consistent"] == 10
    subprocess.run(_generate(out, "vel", *versions[0]), env=_env(tmp_path, 0), check=True,
                   capture_output=True)
    controllers, hashes = _reader_view(out)
    assert controllers["vel"]["files"] == files[0]
    assert all(hashes[f] == h for entry in controllers.values() for f, h in entry["files"].items())
    leftovers = [p.name for p in out.iterdir() if p.name.endswith(".tmp") or p.name == LOCK_NAME]
    assert leftovers == []


def test_concurrent_generations_keep_every_manifest_entry(tmp_path):
    """The reproducer: ``alpha`` and ``beta`` at once both exited 0, but the manifest
    listed only one of them in 3 of 6 runs.  (Renames are slowed down to widen the race.)"""
    env = _env(tmp_path, 0.05)
    for round_ in range(6):
        out = tmp_path / f"round{round_}"
        procs = [subprocess.Popen(_generate(out, name), env=env, stdout=subprocess.DEVNULL,
                                  stderr=subprocess.PIPE, text=True) for name in ("alpha", "beta")]
        for p in procs:
            _, err = p.communicate(timeout=600)
            assert p.returncode == 0, err
        controllers, hashes = _reader_view(out)
        assert sorted(controllers) == ["alpha", "beta"], f"round {round_}: {sorted(controllers)}"
        assert all(hashes[f] == h for entry in controllers.values() for f, h in entry["files"].items())
        assert not [p.name for p in out.iterdir() if p.name.endswith(".tmp") or p.name == LOCK_NAME]
