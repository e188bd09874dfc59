"""symdesign.fileio: atomic writes of regular files only, paths inside a folder, the
folder lock, and the cleaning of orphaned temporaries."""

from __future__ import annotations

import fcntl
import os
import stat
from pathlib import Path

import pytest

from symdesign import fileio
from symdesign.errors import ConfigError
from symdesign.fileio import WriteError


def _listing(folder: Path) -> list[str]:
    return sorted(p.name for p in folder.iterdir())


def test_writes_atomically_with_mode_644_and_skips_unchanged(tmp_path):
    old = os.umask(0o077)
    try:
        assert fileio.write_text(tmp_path / "a.txt", "one\n") is True
    finally:
        os.umask(old)
    assert stat.S_IMODE((tmp_path / "a.txt").stat().st_mode) == 0o644
    stamp = (tmp_path / "a.txt").stat().st_mtime_ns
    assert fileio.write_text(tmp_path / "a.txt", "one\n") is False
    assert (tmp_path / "a.txt").stat().st_mtime_ns == stamp
    assert fileio.write_bytes(tmp_path / "a.txt", b"two\n") is True
    assert (tmp_path / "a.txt").read_bytes() == b"two\n"
    assert _listing(tmp_path) == ["a.txt"]


@pytest.mark.parametrize("kind", ["fifo", "folder", "dangling link", "link to a folder"])
def test_refuses_a_target_that_is_not_a_regular_file(tmp_path, kind):
    target = tmp_path / "target"
    if kind == "fifo":
        os.mkfifo(target)
    elif kind == "folder":
        target.mkdir()
    elif kind == "dangling link":
        target.symlink_to(tmp_path / "nothing")
    else:
        (tmp_path / "sub").mkdir()
        target.symlink_to(tmp_path / "sub")
    before = os.lstat(target).st_mode
    for write in (lambda: fileio.write_text(target, "x"), lambda: fileio.write_group(tmp_path, {"target": "x"})):
        with pytest.raises(WriteError, match="not (to )?a regular file|link to nothing") as exc:
            write()
        assert str(target) in str(exc.value) and "\n" not in str(exc.value)
    with pytest.raises(WriteError), fileio.atomic_open(target) as fh:
        fh.write(b"x")                                           # pragma: no cover
    assert os.lstat(target).st_mode == before
    assert not [n for n in _listing(tmp_path) if n.endswith(".tmp")]


def test_a_link_to_a_regular_file_is_replaced_not_written_through(tmp_path):
    elsewhere = tmp_path / "elsewhere.txt"
    elsewhere.write_text("theirs\n")
    link = tmp_path / "out.txt"
    link.symlink_to(elsewhere)
    assert fileio.write_text(link, "mine\n") is True
    assert not link.is_symlink() and link.read_text() == "mine\n"
    assert elsewhere.read_text() == "theirs\n"


def test_dev_null_is_refused_and_stays_a_character_device(monkeypatch):
    """Read-only check of a real device; os.replace onto it is made impossible first."""
    real_replace = os.replace

    def guarded(src, dst, *args, **kwargs):
        assert os.path.abspath(dst) != "/dev/null", "attempted to replace /dev/null"
        return real_replace(src, dst, *args, **kwargs)

    monkeypatch.setattr(os, "replace", guarded)
    with pytest.raises(WriteError, match="character device"):
        fileio.write_text("/dev/null", "x")
    assert stat.S_ISCHR(os.lstat("/dev/null").st_mode)


def test_empty_path_and_missing_folder_are_refused(tmp_path):
    with pytest.raises(WriteError, match="empty"):
        fileio.write_text("", "x", what="trace")
    with pytest.raises(WriteError, match="does not exist"):
        fileio.write_text(tmp_path / "no" / "a.txt", "x")
    with pytest.raises(WriteError, match="empty"):
        fileio.check_folder("")


def test_name_longer_than_the_file_system_allows_is_refused_before_writing(tmp_path):
    limit = fileio.name_max(tmp_path)
    with pytest.raises(WriteError, match=f"at most {limit}"):
        fileio.write_group(tmp_path, {"a.txt": "a", "x" * (limit + 1): "b"})
    assert _listing(tmp_path) == []
    # A name just within the limit works, although its temporary's name is shortened.
    fileio.write_text(tmp_path / ("y" * limit), "ok")
    assert _listing(tmp_path) == ["y" * limit]


@pytest.mark.parametrize("rel", ["../victim", "/etc/passwd", "a/../../victim", "", ".", "..", "x\0y",
                                 "link/victim", 5, None])
def test_inside_refuses_paths_that_leave_the_folder(tmp_path, rel):
    out = tmp_path / "out"
    out.mkdir()
    (out / "link").symlink_to(tmp_path)
    with pytest.raises(WriteError, match="not inside|not a string"):
        fileio.inside(out, rel)


def test_inside_accepts_paths_below_the_folder(tmp_path):
    (tmp_path / "sub").mkdir()
    assert fileio.inside(tmp_path, "a.py") == tmp_path / "a.py"
    assert fileio.inside(tmp_path, "sub/../b.py") == tmp_path / "b.py"
    assert fileio.inside(tmp_path, "sub/c.py") == tmp_path / "sub" / "c.py"


def test_write_group_checks_every_target_before_writing_any(tmp_path):
    (tmp_path / "b.txt").mkdir()
    with pytest.raises(WriteError, match="b.txt"):
        fileio.write_group(tmp_path, {"a.txt": "a", "b.txt": "b", "index": "a b"}, last="index")
    assert _listing(tmp_path) == ["b.txt"]
    with pytest.raises(WriteError, match="not inside"):
        fileio.write_group(tmp_path, {"a.txt": "a", "../escape": "x"})
    assert _listing(tmp_path) == ["b.txt"] and not (tmp_path.parent / "escape").exists()


def test_write_group_renames_the_last_file_last(tmp_path, monkeypatch):
    order = []
    real_replace = os.replace

    def recording(src, dst, *args, **kwargs):
        order.append(Path(dst).name)
        return real_replace(src, dst, *args, **kwargs)

    monkeypatch.setattr(os, "replace", recording)
    fileio.write_group(tmp_path, {"z.txt": "z", "index": "a z", "a.txt": "a"}, last="index")
    assert order == ["a.txt", "z.txt", "index"]
    order.clear()
    fileio.write_group(tmp_path, {"z.txt": "z2", "index": "a z", "a.txt": "a"}, last="index")
    assert order == ["z.txt"]                                    # unchanged files are not rewritten


def test_a_failed_rename_removes_every_temporary(tmp_path, monkeypatch):
    fileio.write_group(tmp_path, {"a.txt": "a", "b.txt": "b"})
    real_replace = os.replace

    def failing(src, dst, *args, **kwargs):
        if Path(dst).name == "b.txt":
            raise OSError(28, "No space left on device")
        return real_replace(src, dst, *args, **kwargs)

    monkeypatch.setattr(os, "replace", failing)
    with pytest.raises(WriteError, match="No space left on device"):
        fileio.write_group(tmp_path, {"a.txt": "A", "b.txt": "B"})
    assert _listing(tmp_path) == ["a.txt", "b.txt"]


def test_clean_orphans_removes_only_unheld_temporaries_of_its_own_scheme(tmp_path):
    orphan = tmp_path / ".vel.py.0123456789abcdef.tmp"
    orphan.write_text("half")
    held = tmp_path / ".vel.c.fedcba9876543210.tmp"
    held.write_text("being written")
    fifo = tmp_path / ".vel.h.00112233445566aa.tmp"
    os.mkfifo(fifo)
    others = [".notes.tmp", "vel.py.0123456789abcdef.tmp", ".vel.py.0123.tmp", "keep.txt"]
    for name in others:
        (tmp_path / name).write_text("mine")
    fd = os.open(held, os.O_RDWR)
    try:
        fcntl.flock(fd, fcntl.LOCK_EX)                # a live writer holds its temporary locked
        assert fileio.clean_orphans(tmp_path, ["other.py"]) == []
        assert fileio.clean_orphans(tmp_path) == [orphan]
    finally:
        os.close(fd)
    assert _listing(tmp_path) == sorted([held.name, fifo.name, *others])
    assert fileio.clean_orphans(tmp_path) == [held]              # its writer is gone


def test_folder_lock_excludes_a_second_holder_and_leaves_no_lock_file(tmp_path):
    with fileio.folder_lock(tmp_path) as lock:
        assert lock == tmp_path / fileio.LOCK_NAME and lock.is_file()
        with pytest.raises(WriteError, match="locked by another symdesign process"):
            with fileio.folder_lock(tmp_path, timeout=0):
                pass                                             # pragma: no cover
        with pytest.raises(WriteError, match="the table 't.csv' is locked"):
            with fileio.folder_lock(tmp_path, timeout=0.1, what="the table 't.csv'"):
                pass                                             # pragma: no cover
    assert _listing(tmp_path) == []
    # A lock file a killed holder left behind is taken over (and then removed).
    (tmp_path / fileio.LOCK_NAME).write_text("")
    with fileio.folder_lock(tmp_path, timeout=0):
        pass
    assert _listing(tmp_path) == []


def test_write_error_is_a_config_error():
    assert issubclass(WriteError, ConfigError)
