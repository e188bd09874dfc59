"""Safe writing of output files: atomic, regular files only, inside the folder, locked.

Every file symdesign writes (generated controllers and their manifest, traces,
figures, sweep tables, the report, the derivation cache) goes through this module, so
there is one implementation of each rule below.  It imports only the standard library
and :mod:`symdesign.errors`, so every layer may use it.

The rules
---------
Atomic
    The bytes go to a temporary file in the target's own folder, are flushed and
    fsynced, and the temporary is renamed over the target with :func:`os.replace`
    (then the folder is fsynced).  A reader sees the old file or the new one, never
    a mix; on any failure the temporary is removed.  Files get mode ``0o644``.
Regular files only
    An existing target must be a regular file (:func:`os.lstat`).  A device, FIFO,
    socket or folder is refused with a :class:`WriteError`: renaming over
    ``/dev/full`` would replace the device by a regular file.  A *symbolic link to a
    regular file* is accepted and, as rename does, the link itself is replaced by the
    new file: the file it pointed to is neither written nor removed, so a link can
    never make a write land outside the folder the caller chose.  A link to anything
    else (or to nothing) is refused.
Temporary names
    ``.NAME.XXXXXXXXXXXXXXXX.tmp``: a dot, the target's name (shortened when the
    whole would exceed the file system's limit), 16 hexadecimal digits.  While it is
    written a temporary is held under an exclusive :func:`fcntl.flock`, so
    :func:`clean_orphans` can tell the temporaries of a live writer (locked) from
    those a killed one left behind (unlocked); it removes only the latter, and only
    names of this scheme.
Folder lock
    :func:`folder_lock` serialises writers of one folder with an exclusive
    :func:`fcntl.flock` on the lock file :data:`LOCK_NAME` in it.  The holder removes
    the lock file when it is done (a waiter that then finds its lock file unlinked
    opens the new one), so no lock file stays behind to be listed or deleted as
    output; a killed holder's lock file is taken over by the next writer.
Inside the folder
    :func:`inside` checks that a relative path read from a file (a manifest, a plan)
    stays inside a folder: no absolute path, no ``..`` out of it, no symbolic link
    out of it.

Examples
--------
>>> import os, tempfile
>>> with tempfile.TemporaryDirectory() as folder:
...     path = os.path.join(folder, "a.txt")
...     first, again = write_text(path, "one\\n"), write_text(path, "one\\n")
...     os.mkfifo(os.path.join(folder, "pipe"))
...     try:
...         write_text(os.path.join(folder, "pipe"), "x")
...     except WriteError as exc:
...         refused = str(exc)
...     first, again, sorted(os.listdir(folder))
(True, False, ['a.txt', 'pipe'])
>>> refused.split(": ", 1)[1]
'it is a FIFO (named pipe), not a regular file; give the path of a new file or of a regular file to replace'
"""

from __future__ import annotations

import contextlib
import os
import re
import secrets
import stat
import time
from collections.abc import Iterator, Mapping
from pathlib import Path
from typing import IO

from symdesign.errors import ConfigError

try:  # POSIX; elsewhere writes stay atomic but are not locked.
    import fcntl
except ImportError:  # pragma: no cover
    fcntl = None  # type: ignore[assignment]

__all__ = ["WriteError", "LOCK_NAME", "FILE_MODE", "write_text", "write_bytes", "atomic_open",
           "write_group", "check_target", "check_folder", "inside", "folder_lock", "clean_orphans",
           "is_temporary", "name_max"]

#: The lock file :func:`folder_lock` takes in a folder.
LOCK_NAME = ".symdesign.lock"
#: The permissions of every file written here.
FILE_MODE = 0o644
#: Seconds :func:`folder_lock` waits for another writer by default.
LOCK_TIMEOUT = 60.0
_TEMP = re.compile(r"\.(?P<name>.+)\.[0-9a-f]{16}\.tmp", re.DOTALL)
_TAG_LEN = 1 + 1 + 16 + 4          # ".", ".", the digits, ".tmp"


class WriteError(ConfigError):
    """A file cannot be written: the target is not a regular file, lies outside its
    folder, its folder is missing or locked, or the operating system refused."""


# ------------------------------------------------------------------------------ checks

def _kind(mode: int) -> str:
    for test, name in ((stat.S_ISDIR, "folder"), (stat.S_ISCHR, "character device"),
                       (stat.S_ISBLK, "block device"), (stat.S_ISFIFO, "FIFO (named pipe)"),
                       (stat.S_ISSOCK, "socket"), (stat.S_ISLNK, "symbolic link")):
        if test(mode):
            return name
    return "special file"


def _text(path: str | os.PathLike[str]) -> str:
    return os.fsdecode(os.fspath(path))


def _given(path: str | os.PathLike[str], what: str, give: str) -> str:
    """``path`` as text; an empty one or one with a NUL is refused (``give``: what to give)."""
    text = _text(path)
    if not text:
        raise WriteError(f"the {what} path is empty; {give}")
    if "\0" in text:
        raise WriteError(f"the {what} path {text!r} contains a NUL character; {give}")
    return text


def name_max(folder: str | os.PathLike[str]) -> int:
    """The longest file name (in bytes) the file system of ``folder`` allows.

    A missing folder is asked through its nearest existing parent; 255 where the
    system does not say.

    >>> name_max("/") >= 14
    True
    """
    p = Path(os.path.abspath(_text(folder) or "."))
    for candidate in (p, *p.parents):
        try:
            value = os.pathconf(candidate, "PC_NAME_MAX")
        except (OSError, ValueError):
            continue
        if value and value > 0:
            return int(value)
    return 255


def _check_name_length(path: Path, what: str, limit: int | None = None) -> None:
    size = len(os.fsencode(path.name))
    limit = name_max(path.parent) if limit is None else limit
    if size > limit:
        raise WriteError(f"cannot write the {what} {str(path)!r}: its name is {size} bytes long and "
                         f"this file system allows at most {limit}; give a shorter name")


def check_target(path: str | os.PathLike[str], *, what: str = "file", symlinks: bool = True) -> Path:
    """``path`` as a :class:`~pathlib.Path` if a file may be written there, else raise.

    It may be written when it is not empty, its folder exists, its name fits the file
    system, and it is absent or a regular file (or, with ``symlinks``, a symbolic link
    to one: the link is then replaced, see the module docstring).

    Raises
    ------
    WriteError
        Naming ``what`` (``"trace"``, ``"plot"``...), the path and what would be valid.

    Examples
    --------
    >>> check_target("/dev/null", what="trace")
    Traceback (most recent call last):
    ...
    symdesign.fileio.WriteError: cannot write the trace '/dev/null': it is a character device, \
not a regular file; give the path of a new file or of a regular file to replace
    >>> check_target("", what="trace")
    Traceback (most recent call last):
    ...
    symdesign.fileio.WriteError: the trace path is empty; give a file name
    """
    text = _given(path, what, "give a file name")
    p = Path(text)
    folder = p.parent
    if not folder.is_dir():
        raise WriteError(f"cannot write the {what} {text!r}: the folder {str(folder)!r} does not exist")
    try:
        st = os.lstat(p)
    except FileNotFoundError:
        _check_name_length(p, what)
        return p
    except OSError as exc:
        raise WriteError(f"cannot write the {what} {text!r}: {exc.strerror or exc}") from exc
    if stat.S_ISREG(st.st_mode):
        return p
    if stat.S_ISLNK(st.st_mode) and symlinks:
        try:
            target = os.stat(p)
        except OSError:
            raise WriteError(f"cannot write the {what} {text!r}: it is a symbolic link to nothing; "
                             "remove the link or give another path") from None
        if stat.S_ISREG(target.st_mode):
            return p
        raise WriteError(f"cannot write the {what} {text!r}: it is a symbolic link to a "
                         f"{_kind(target.st_mode)}, not to a regular file; give the path of a new file "
                         "or of a regular file to replace")
    raise WriteError(f"cannot write the {what} {text!r}: it is a {_kind(st.st_mode)}, not a regular "
                     "file; give the path of a new file or of a regular file to replace")


def check_folder(folder: str | os.PathLike[str], *, what: str = "output folder",
                 create: bool = False) -> Path:
    """``folder`` as a :class:`~pathlib.Path` if files may be written into it, else raise.

    With ``create``, a missing folder is made (with its parents, as ``mkdir -p``);
    otherwise it must exist.  It must be a folder (or a link to one) and writable.

    >>> check_folder("", what="output folder")
    Traceback (most recent call last):
    ...
    symdesign.fileio.WriteError: the output folder path is empty; give a folder (for example generated)
    """
    text = _given(folder, what, "give a folder (for example generated)")
    p = Path(text)
    try:
        st = os.stat(p)
    except FileNotFoundError:
        if not create:
            raise WriteError(f"{what} {text!r} does not exist; create it first") from None
        try:
            p.mkdir(parents=True, exist_ok=True)
        except OSError as exc:
            raise WriteError(f"cannot create the {what} {text!r}: {exc.strerror or exc}") from None
        st = os.stat(p)
    except OSError as exc:
        raise WriteError(f"cannot use the {what} {text!r}: {exc.strerror or exc}") from None
    if stat.S_ISREG(st.st_mode):
        raise WriteError(f"{what} {text!r} is a file, not a folder; give a folder")
    if not stat.S_ISDIR(st.st_mode):
        raise WriteError(f"{what} {text!r} is a {_kind(st.st_mode)}, not a folder; give a folder")
    if not os.access(p, os.W_OK | os.X_OK):
        raise WriteError(f"{what} {text!r} is not writable")
    return p


def inside(folder: str | os.PathLike[str], relpath: object, *, what: str = "path") -> Path:
    """``folder / relpath`` if the relative path ``relpath`` (read from a manifest, a
    plan...) stays inside ``folder``, else raise :class:`WriteError`.

    Refused: a non-string, an empty or absolute path, a NUL character, ``.`` or a path
    that leaves the folder through ``..`` or through a symbolic link among its
    folders.  The last component is not resolved (removing a link removes the link).

    >>> inside("out", "vel.py")
    PosixPath('out/vel.py')
    >>> inside("out", "../victim", what="file listed in MANIFEST.json")
    Traceback (most recent call last):
    ...
    symdesign.fileio.WriteError: the file listed in MANIFEST.json '../victim' is not inside the \
folder 'out'; give a relative path below it
    """
    base = _text(folder)
    if not isinstance(relpath, str):
        raise WriteError(f"the {what} {relpath!r} is not a string; give a relative path below "
                         f"the folder {base!r}")
    bad = (not relpath or "\0" in relpath or os.path.isabs(relpath)
           or os.path.normpath(relpath) in (".", "..") or os.path.normpath(relpath).startswith(".." + os.sep))
    if not bad:
        real = os.path.realpath(base or ".")
        parent = os.path.realpath(os.path.join(real, os.path.dirname(os.path.normpath(relpath))))
        bad = parent != real and not parent.startswith(real.rstrip(os.sep) + os.sep)
    if bad:
        raise WriteError(f"the {what} {relpath!r} is not inside the folder {base!r}; give a relative "
                         "path below it")
    return Path(base) / os.path.normpath(relpath)


# ------------------------------------------------------------------------- temporaries

def is_temporary(name: str) -> bool:
    """Whether the file name ``name`` is of this module's temporary naming scheme.

    >>> is_temporary(".vel.py.0123456789abcdef.tmp"), is_temporary(".vel.py.tmp")
    (True, False)
    """
    return _TEMP.fullmatch(name) is not None


def _temp_prefix(name: str, limit: int) -> str:
    """``name`` shortened (by whole characters) so that its temporary's name fits ``limit``."""
    room = max(1, limit - _TAG_LEN)
    raw = os.fsencode(name)
    if len(raw) <= room:
        return name
    return os.fsdecode(raw[:room]).encode("utf-8", "ignore").decode("utf-8", "ignore") or "x"


def _lock(fd: int) -> bool | None:
    """Exclusive flock on ``fd`` without waiting: ``True`` when taken, ``False`` when another
    process holds it, ``None`` when this system or file system has no such locks."""
    if fcntl is None:  # pragma: no cover
        return None
    try:
        fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
    except BlockingIOError:
        return False
    except OSError:
        return None
    return True


def _same_file(fd: int, path: Path) -> bool:
    """Whether the open ``fd`` is still the file at ``path`` (not unlinked nor replaced)."""
    try:
        a, b = os.fstat(fd), os.lstat(path)
    except FileNotFoundError:
        return False
    return (a.st_dev, a.st_ino) == (b.st_dev, b.st_ino)


def _create_temp(target: Path) -> tuple[int, Path]:
    """A new, locked, empty temporary beside ``target``: ``(fd, path)``."""
    prefix = _temp_prefix(target.name, name_max(target.parent))
    for _ in range(100):
        tmp = target.with_name(f".{prefix}.{secrets.token_hex(8)}.tmp")
        try:
            fd = os.open(tmp, os.O_WRONLY | os.O_CREAT | os.O_EXCL | os.O_NOFOLLOW | os.O_CLOEXEC,
                         FILE_MODE)
        except FileExistsError:
            continue
        try:
            # A cleaner may have taken this fresh file for an orphan: then take another name.
            if _lock(fd) is not False and _same_file(fd, tmp):
                os.fchmod(fd, FILE_MODE)
                return fd, tmp
        except BaseException:
            os.close(fd)
            _unlink_quietly(tmp)
            raise
        os.close(fd)
    raise WriteError(f"cannot create a temporary file beside {str(target)!r}")  # pragma: no cover


def _unlink_quietly(path: Path) -> None:
    with contextlib.suppress(OSError):
        os.unlink(path)


def clean_orphans(folder: str | os.PathLike[str], names: Iterator[str] | list[str] | None = None
                  ) -> list[Path]:
    """Remove the temporaries that killed writers left in ``folder``; return them.

    Only regular files named by this module's scheme (:func:`is_temporary`) that no
    live process holds locked are removed; ``names`` limits that to the temporaries
    of those target names.  Anything unreadable or unlockable is left alone.

    >>> import tempfile
    >>> with tempfile.TemporaryDirectory() as folder:
    ...     orphan = Path(folder, ".vel.py.0123456789abcdef.tmp")
    ...     _ = orphan.write_text("half")
    ...     mine = Path(folder, ".notes.tmp")
    ...     _ = mine.write_text("keep")
    ...     [p.name for p in clean_orphans(folder)], sorted(os.listdir(folder))
    (['.vel.py.0123456789abcdef.tmp'], ['.notes.tmp'])
    """
    base = Path(_text(folder))
    prefixes = None
    if names is not None:
        limit = name_max(base)
        prefixes = {_temp_prefix(n, limit) for n in names}
    removed = []
    try:
        entries = list(os.scandir(base))
    except OSError:
        return removed
    for entry in entries:
        m = _TEMP.fullmatch(entry.name)
        if m is None or (prefixes is not None and m.group("name") not in prefixes):
            continue
        path = base / entry.name
        try:
            if not entry.is_file(follow_symlinks=False):
                continue
            fd = os.open(path, os.O_RDONLY | os.O_NOFOLLOW | os.O_NONBLOCK | os.O_CLOEXEC)
        except OSError:
            continue
        try:
            if _lock(fd) is True and _same_file(fd, path):
                os.unlink(path)
                removed.append(path)
        except OSError:
            pass
        finally:
            os.close(fd)
    return sorted(removed)


def _fsync_folder(folder: Path) -> None:
    try:
        fd = os.open(folder, os.O_RDONLY | os.O_DIRECTORY | os.O_CLOEXEC)
    except OSError:
        return
    try:
        os.fsync(fd)
    except OSError:
        pass
    finally:
        os.close(fd)


def _os_error(path: Path, what: str, exc: OSError) -> WriteError:
    err = WriteError(f"cannot write the {what} {str(path)!r}: {exc.strerror or exc}")
    err.__cause__ = exc
    return err


# ----------------------------------------------------------------------------- writing

def _unchanged(path: Path, data: bytes) -> bool:
    """Whether ``path`` is a regular file (or a link to one) holding exactly ``data``."""
    try:
        # O_NONBLOCK: a FIFO put there since the check must not hang the read.
        fd = os.open(path, os.O_RDONLY | os.O_NONBLOCK | os.O_CLOEXEC)
    except OSError:
        return False
    try:
        st = os.fstat(fd)
        if not stat.S_ISREG(st.st_mode) or st.st_size != len(data):
            return False
        with os.fdopen(fd, "rb", closefd=False) as fh:
            return fh.read() == data
    except OSError:
        return False
    finally:
        os.close(fd)


class _Pending:
    """A temporary being written for ``target``; :meth:`commit` renames it over the target."""

    def __init__(self, target: Path, what: str):
        self.target, self.what = target, what
        self.fd, self.tmp = _create_temp(target)
        self.file: IO[bytes] | None = os.fdopen(self.fd, "wb", closefd=False)

    def finish(self) -> None:
        """Flush and fsync the bytes (the temporary stays locked until commit or discard)."""
        assert self.file is not None
        self.file.flush()
        os.fsync(self.fd)
        self.file.close()
        self.file = None

    def commit(self) -> None:
        os.replace(self.tmp, self.target)
        self.tmp = None
        os.close(self.fd)
        self.fd = -1

    def discard(self) -> None:
        if self.file is not None:
            with contextlib.suppress(OSError, ValueError):
                self.file.close()
            self.file = None
        if self.tmp is not None:
            _unlink_quietly(self.tmp)
            self.tmp = None
        if self.fd >= 0:
            with contextlib.suppress(OSError):
                os.close(self.fd)
            self.fd = -1


@contextlib.contextmanager
def atomic_open(path: str | os.PathLike[str], *, what: str = "file", symlinks: bool = True
                ) -> Iterator[IO[bytes]]:
    """A binary file to write ``path``'s new content into; it replaces ``path`` on success.

    For writers that stream (``Figure.savefig``, ``DataFrame.to_parquet``).  The target is
    checked first (:func:`check_target`); when the block raises, the temporary is
    removed and ``path`` is untouched.  An :class:`OSError` becomes a :class:`WriteError`.

    >>> import tempfile
    >>> with tempfile.TemporaryDirectory() as folder:
    ...     with atomic_open(os.path.join(folder, "b.bin")) as fh:
    ...         _ = fh.write(b"abc")
    ...     sorted(os.listdir(folder))
    ['b.bin']
    """
    target = check_target(path, what=what, symlinks=symlinks)
    clean_orphans(target.parent, [target.name])
    try:
        pending = _Pending(target, what)
    except OSError as exc:
        raise _os_error(target, what, exc) from exc
    try:
        assert pending.file is not None
        yield pending.file
        pending.finish()
        check_target(target, what=what, symlinks=symlinks)      # still not a device, FIFO...
        pending.commit()
        _fsync_folder(target.parent)
    except OSError as exc:
        pending.discard()
        raise _os_error(target, what, exc) from exc
    except BaseException:
        pending.discard()
        raise


def write_bytes(path: str | os.PathLike[str], data: bytes, *, what: str = "file",
                skip_unchanged: bool = True, symlinks: bool = True) -> bool:
    """Write ``data`` to ``path`` atomically; ``False`` (and no write) when it already holds them.

    Parameters
    ----------
    path
        The target: absent, a regular file, or (with ``symlinks``) a link to one, which
        is then replaced by the new file.
    data
        The new content.
    what
        What the file is, for messages (``"trace"``, ``"plot"``...).
    skip_unchanged
        Leave a file that already holds ``data`` alone (its modification time too).

    Raises
    ------
    WriteError
        The target may not be written (:func:`check_target`) or the write failed; the
        previous file is then intact and no temporary is left.

    Examples
    --------
    >>> import tempfile
    >>> with tempfile.TemporaryDirectory() as folder:
    ...     path = os.path.join(folder, "t.bin")
    ...     write_bytes(path, b"1"), write_bytes(path, b"1"), write_bytes(path, b"2")
    (True, False, True)
    """
    target = check_target(path, what=what, symlinks=symlinks)
    if skip_unchanged and _unchanged(target, data):
        return False
    with atomic_open(target, what=what, symlinks=symlinks) as fh:
        fh.write(data)
    return True


def write_text(path: str | os.PathLike[str], text: str, *, what: str = "file",
               skip_unchanged: bool = True, symlinks: bool = True) -> bool:
    """Write ``text`` (UTF-8, ``\\n`` line ends as given) to ``path`` atomically.

    ``False`` (and no write) when the file already holds exactly that text.  See
    :func:`write_bytes` for the parameters and errors.

    >>> import tempfile
    >>> with tempfile.TemporaryDirectory() as folder:
    ...     path = os.path.join(folder, "t.csv")
    ...     write_text(path, "t,y\\n0,1\\n"), open(path).read()
    (True, 't,y\\n0,1\\n')
    """
    return write_bytes(path, text.encode("utf-8"), what=what, skip_unchanged=skip_unchanged,
                       symlinks=symlinks)


def write_group(folder: str | os.PathLike[str], files: Mapping[str, str | bytes], *,
                last: str | None = None, what: str = "file", clean: bool = True) -> list[Path]:
    """Write several files of one folder, all validated and written before any is replaced.

    1. Every name must stay inside ``folder`` (:func:`inside`) and every target must be
       absent or a regular file (:func:`check_target`); otherwise nothing is touched.
    2. With ``clean``, the orphaned temporaries of earlier runs are removed
       (:func:`clean_orphans`).
    3. Each changed file is written to its temporary and fsynced (unchanged files are
       left alone, their modification time too).
    4. The temporaries are renamed over their targets one right after the other, in
       sorted order, ``last`` (the commit point, e.g. a manifest) after all others, the
       folder fsynced before and after it.

    A failure before step 4 leaves the folder as it was.  A kill or failure during
    step 4 can leave some targets new and others old, ``last`` still old; a reader
    that trusts ``last`` sees that as a folder in mid-update.  Returns the paths of
    all ``files`` (written or unchanged), sorted by name.

    >>> import tempfile
    >>> with tempfile.TemporaryDirectory() as folder:
    ...     paths = write_group(folder, {"b.txt": "b", "a.txt": "a", "index": "a b"}, last="index")
    ...     [p.name for p in paths]
    ['a.txt', 'b.txt', 'index']
    """
    base = Path(_text(folder))
    if last is not None and last not in files:
        raise ValueError(f"last={last!r} is not one of the files")
    targets = {}
    limit = name_max(base)
    for fname in sorted(files):
        path = inside(base, fname, what=f"{what} name")
        _check_name_length(path, what, limit)
        targets[fname] = check_target(path, what=what)
    data = {f: (t.encode("utf-8") if isinstance(t, str) else bytes(t)) for f, t in files.items()}
    changed = [f for f in sorted(files) if not _unchanged(targets[f], data[f])]
    if clean:
        clean_orphans(base)
    pending: list[_Pending] = []
    order = [f for f in changed if f != last] + [f for f in changed if f == last]
    current = base
    try:
        for fname in order:
            current = targets[fname]
            p = _Pending(targets[fname], what)
            pending.append(p)
            assert p.file is not None
            p.file.write(data[fname])
            p.finish()
        for fname in order:                       # still what was checked (not a FIFO, a folder...)
            check_target(targets[fname], what=what)
        for p in pending:
            current = p.target
            if p.target.name == last and len(pending) > 1:
                _fsync_folder(base)
            p.commit()
        _fsync_folder(base)
    except OSError as exc:
        raise _os_error(current, what, exc) from exc
    finally:
        for p in pending:
            p.discard()
    return [targets[f] for f in sorted(files)]


# -------------------------------------------------------------------------------- lock

@contextlib.contextmanager
def folder_lock(folder: str | os.PathLike[str], *, name: str = LOCK_NAME,
                timeout: float = LOCK_TIMEOUT, what: str | None = None) -> Iterator[Path]:
    """Hold the exclusive advisory lock of ``folder`` (the lock file ``name`` in it).

    Writers that take it one after the other see each other's complete work.  Waits
    up to ``timeout`` seconds for another holder (``0``: not at all), then raises
    :class:`WriteError` naming ``what`` is locked (default: the folder).  The lock
    file is removed on release (see the module docstring); yields its path.

    >>> import tempfile
    >>> with tempfile.TemporaryDirectory() as folder:
    ...     with folder_lock(folder) as lock:
    ...         held = sorted(os.listdir(folder))
    ...     held, sorted(os.listdir(folder))
    (['.symdesign.lock'], [])
    """
    base = Path(_text(folder))
    path = base / name
    deadline = time.monotonic() + timeout
    while True:
        try:
            fd = os.open(path, os.O_RDWR | os.O_CREAT | os.O_NOFOLLOW | os.O_CLOEXEC, FILE_MODE)
        except OSError as exc:
            raise WriteError(f"cannot lock the folder {str(base)!r} (lock file {str(path)!r}): "
                             f"{exc.strerror or exc}") from exc
        got = _lock(fd)
        if got is None:
            os.close(fd)
            raise WriteError(f"cannot lock the folder {str(base)!r} (lock file {str(path)!r}): this "
                             "file system does not support file locks (flock)")
        if got and _same_file(fd, path):
            break
        os.close(fd)
        if not got and time.monotonic() >= deadline:
            raise WriteError(f"{what or 'the folder ' + repr(str(base))} is locked by another symdesign "
                             f"process (lock file {str(path)!r}); wait for it to finish, then try again")
        time.sleep(0.02 if got else 0.05)
    try:
        yield path
    finally:
        # Unlink while holding the lock: a waiter holding the old file notices and retries.
        with contextlib.suppress(OSError):
            if _same_file(fd, path):
                os.unlink(path)
        os.close(fd)
