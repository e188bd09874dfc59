"""Where tasks run: this process, a local process pool whose workers die with it, or a
``dask.distributed`` scheduler reached within a timeout.
"""

from __future__ import annotations

import re
import threading
from collections.abc import Callable
from typing import Any

from symdesign.errors import ConfigError
from symdesign.sweep.spec import SweepError
from symdesign.sweep.workers import simulate_chunk

__all__ = ["SCHEDULER_TIMEOUT", "check_scheduler_address"]


def _chunks(indices: list[int], size: int) -> list[list[int]]:
    return [indices[k:k + size] for k in range(0, len(indices), size)]


def _pool(workers: int):
    """A process pool whose workers (and forkserver) die with this process
    (:mod:`symdesign.sweep.lifetime`)."""
    import multiprocessing
    from concurrent.futures import ProcessPoolExecutor

    from symdesign.sweep.lifetime import die_with_parent
    methods = multiprocessing.get_all_start_methods()
    if "forkserver" in methods:
        # A server that imported symdesign once forks every worker: quick to start and
        # free of the parent's threads (a progress bar, a Dask client).  It preloads the
        # module that ties its life to this process's first.
        ctx = multiprocessing.get_context("forkserver")
        ctx.set_forkserver_preload(["symdesign.sweep._forkserver", "symdesign.sweep.run"])
    else:
        ctx = multiprocessing.get_context("spawn")
    return ProcessPoolExecutor(max_workers=workers, mp_context=ctx, initializer=die_with_parent)


def _stop_workers(pool: Any) -> None:
    """End a pool's worker processes now (on an interrupt: their running chunks are lost and
    recomputed by the next run; every finished chunk is already in the journal)."""
    for proc in list(getattr(pool, "_processes", {}).values()):
        if proc.is_alive():
            proc.terminate()
    pool.shutdown(wait=True, cancel_futures=True)


class _Terminated(BaseException):
    """``SIGTERM`` arrived while a sweep ran (raised in the main thread by the handler)."""


def _on_sigterm(signum, frame):
    import signal
    signal.signal(signal.SIGTERM, signal.SIG_IGN)      # once: the shutdown must not be interrupted
    raise _Terminated()


#: Seconds to wait for a Dask scheduler to answer (connecting and the handshake together).
SCHEDULER_TIMEOUT = 10.0
_ADDRESS = re.compile(r"(?:tcp://)?(\[[0-9A-Fa-f:.]+\]|[A-Za-z0-9._-]+):([0-9]{1,5})")


def check_scheduler_address(address: str) -> str:
    """``address`` as ``tcp://HOST:PORT`` if it is one, else :class:`ConfigError`.

    Only plain TCP is supported (``tls://``, ``ucx://`` and others need certificates or
    libraries a sweep does not set up), and ``inproc://`` addresses of a cluster in this
    same process (``distributed.LocalCluster(processes=False)``, from Python).

    Examples
    --------
    >>> check_scheduler_address("localhost:8786")
    'tcp://localhost:8786'
    """
    if isinstance(address, str) and re.fullmatch(r"inproc://\S+", address):
        return address
    m = _ADDRESS.fullmatch(address.strip()) if isinstance(address, str) else None
    if m is None or not 0 < int(m.group(2)) < 65536:
        raise ConfigError(f"--scheduler {address!r} is not a Dask scheduler address tcp://HOST:PORT "
                          "(for example tcp://127.0.0.1:8786); only plain TCP is supported")
    return f"tcp://{m.group(1)}:{int(m.group(2))}"


def _dask_client(address: str):
    try:
        import distributed
    except ImportError:
        raise SweepError("--scheduler needs dask.distributed, which is not installed "
                         "(pip install 'dask[distributed]')") from None
    address = check_scheduler_address(address)
    # The client is made in a helper thread with a hard deadline: a listener that accepts
    # the connection but never answers would otherwise hold the handshake forever, and
    # one that answers another protocol (HTTP) makes the client misread a frame length.
    box: dict[str, Any] = {}

    def connect() -> None:
        try:
            box["client"] = distributed.Client(address, timeout=f"{SCHEDULER_TIMEOUT:g}s")
        except BaseException as exc:            # reported in the caller's thread
            box["error"] = exc
    worker = threading.Thread(target=connect, name="symdesign-dask-connect", daemon=True)
    worker.start()
    worker.join(SCHEDULER_TIMEOUT + 5.0)
    if worker.is_alive():
        raise SweepError(f"the Dask scheduler {address!r} accepted the connection but did not "
                         f"answer within {SCHEDULER_TIMEOUT + 5.0:g} s; check the address and "
                         "that a dask scheduler listens there")
    exc = box.get("error")
    if exc is None:
        return box["client"]
    if isinstance(exc, (MemoryError, OverflowError)):
        raise SweepError(f"{address!r} does not speak the Dask protocol (it answered something "
                         "else, perhaps HTTP); give the address of a dask scheduler") from None
    if isinstance(exc, (OSError, TimeoutError, ValueError, EOFError)) or type(exc).__name__ in (
            "CommClosedError", "TimeoutError"):
        text = str(exc).splitlines()[0] if str(exc) else type(exc).__name__
        raise SweepError(f"cannot connect to the Dask scheduler {address!r}: {text}") from None
    raise SweepError(f"cannot connect to the Dask scheduler {address!r}: {type(exc).__name__}: "
                     f"{str(exc).splitlines()[0] if str(exc) else ''}") from None


def _execute(tasks: list[dict[str, Any]], *, workers: int, client: Any,
             on_rows: Callable[[list[tuple]], None]) -> None:
    """Run ``tasks`` (on a Dask ``client``, else in this process or a process pool), handing
    each task's rows to ``on_rows`` as it completes."""
    if client is not None:
        import distributed
        futures = [client.submit(simulate_chunk, t, pure=False) for t in tasks]
        try:
            for fut in distributed.as_completed(futures):
                on_rows(fut.result())
        except BaseException:
            client.cancel(futures)
            raise
        return
    if workers <= 1:
        for t in tasks:
            on_rows(simulate_chunk(t))
        return
    import signal
    from concurrent.futures import as_completed
    pool = _pool(workers)
    # SIGTERM ends the sweep like an interrupt: the pool is shut down, its workers ended,
    # the journal closed; the process then exits with status 143 (128 + SIGTERM).
    main_thread = threading.current_thread() is threading.main_thread()
    previous = signal.signal(signal.SIGTERM, _on_sigterm) if main_thread else None
    try:
        futures = [pool.submit(simulate_chunk, t) for t in tasks]
        for fut in as_completed(futures):
            on_rows(fut.result())
    except _Terminated:
        _stop_workers(pool)
        raise SystemExit(128 + signal.SIGTERM) from None
    except BaseException:
        _stop_workers(pool)
        raise
    else:
        pool.shutdown(wait=True)
    finally:
        if main_thread:
            signal.signal(signal.SIGTERM, previous)
