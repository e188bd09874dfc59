"""Pool workers that do not outlive the sweep that started them.

A sweep's process pool forks its workers from a forkserver.  When the sweep's process is
killed (``SIGKILL`` leaves it no chance to clean up), Linux can still end its children:
:func:`die_with_parent` asks the kernel (``prctl(PR_SET_PDEATHSIG, SIGKILL)``) to kill
the calling process as soon as its parent exits.  The forkserver calls it when it starts
(it preloads :mod:`symdesign.sweep._forkserver`), and every worker calls it as the pool's
initializer, so the chain sweep -> forkserver -> workers unwinds from the top.  On
systems without ``prctl`` it does nothing (the pool then relies on its own shutdown).

Examples
--------
>>> import os
>>> die_with_parent(os.getppid()) in (True, False)      # True on Linux
True
"""

from __future__ import annotations

import ctypes
import ctypes.util
import os
import signal
import sys

__all__ = ["die_with_parent"]

_PR_SET_PDEATHSIG = 1


def die_with_parent(expected_parent: int | None = None) -> bool:
    """Have the kernel kill this process with ``SIGKILL`` when its parent exits.

    ``expected_parent``: the parent's pid as the caller knows it; if the parent is
    already gone (this process was re-parented before the call), exit at once.
    Returns whether the request was made (``False`` where ``prctl`` is unavailable).
    """
    if not sys.platform.startswith("linux"):
        return False
    try:
        libc = ctypes.CDLL(ctypes.util.find_library("c") or "libc.so.6", use_errno=True)
        if libc.prctl(_PR_SET_PDEATHSIG, int(signal.SIGKILL), 0, 0, 0) != 0:
            return False
    except (OSError, AttributeError):
        return False
    if expected_parent is not None and os.getppid() != expected_parent:
        os._exit(1)                      # the parent died before the request took effect
    return True
