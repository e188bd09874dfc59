"""The C allocator of a worker whose environment pinned glibc's trim threshold.

A Dask nanny starts its workers with ``MALLOC_TRIM_THRESHOLD_=65536`` in their
environment (``distributed.nanny.pre-spawn-environ``).  Setting that variable turns off
glibc's dynamic mmap threshold, so every array larger than 128 KiB is then mapped fresh
from the kernel and unmapped when freed: the batched simulation's temporaries (a few MiB
per block) are page-faulted in again on every use, and a worker spends about 2.7 times
the CPU of this process on the same rows (measured in ``docs/sweeps.md``).

:func:`tune_allocator` puts the two thresholds back where glibc's dynamic threshold
settles for such arrays (mmap above 32 MiB, trim above 64 MiB), once per process and only
when the variable is set.  Nothing else changes: the allocator hands out the same
numbers of bytes, so a row's bits are the same.
"""

from __future__ import annotations

import os
import sys
import threading

__all__ = ["MMAP_THRESHOLD", "TRIM_THRESHOLD", "tune_allocator"]

#: Bytes above which an allocation is mapped on its own (``M_MMAP_THRESHOLD``).
MMAP_THRESHOLD = 32 << 20
#: Free bytes at the top of the heap above which glibc returns them (``M_TRIM_THRESHOLD``).
TRIM_THRESHOLD = 64 << 20
_M_TRIM_THRESHOLD, _M_MMAP_THRESHOLD = -1, -3          # glibc's mallopt parameters
_DONE: list[bool] = []
_LOCK = threading.Lock()


def tune_allocator(environ=None) -> bool:
    """Raise glibc's mmap and trim thresholds if ``MALLOC_TRIM_THRESHOLD_`` is set.

    Parameters
    ----------
    environ : mapping, optional
        The environment to read (default :data:`os.environ`).

    Returns
    -------
    bool
        Whether the thresholds were set now: false when the variable is not set, off
        glibc (Linux only), or when this process already set them.

    Examples
    --------
    >>> tune_allocator({})
    False
    """
    env = os.environ if environ is None else environ
    if "MALLOC_TRIM_THRESHOLD_" not in env or not sys.platform.startswith("linux"):
        return False
    with _LOCK:
        if _DONE:
            return False
        _DONE.append(True)
        import ctypes
        import ctypes.util
        try:
            libc = ctypes.CDLL(ctypes.util.find_library("c") or "libc.so.6")
            mallopt = libc.mallopt
        except (OSError, AttributeError):       # not glibc (musl has no mallopt)
            return False
        return bool(mallopt(_M_MMAP_THRESHOLD, MMAP_THRESHOLD)
                    and mallopt(_M_TRIM_THRESHOLD, TRIM_THRESHOLD))
