"""Where campaign runs execute: this process, a local process pool, an executor, or a Dask cluster.

Any ``concurrent.futures.Executor`` is used as it is; a Dask ``distributed``
cluster is reached through a client. A run is the module-level function
:func:`~.runner.run_one` of picklable arguments, so the executors need nothing but
the package (and the robot files, found by name in robots/ or at the same path)
on their workers.

The local pool's workers never outlive the campaign's process, even when it is
killed without a chance to clean up: each worker asks Linux to kill it when its
parent dies (``prctl(PR_SET_PDEATHSIG)``) and, on every platform but Windows, a
thread of the worker polls its parent and ends the worker within
:data:`PARENT_POLL` seconds of the parent's death.
"""

from __future__ import annotations

import concurrent.futures as cf
import ctypes
import multiprocessing
import os
import signal
import sys
import threading
import time
from collections.abc import Callable
from dataclasses import dataclass
from typing import TYPE_CHECKING, TypeGuard

from .errors import CampaignSpecError, ExecutorError

if TYPE_CHECKING:
    from distributed import Client

#: Seconds to wait for a Dask scheduler (and for its first worker) before giving up.
CONNECT_TIMEOUT = 5.0
_DASK_SCHEMES = ("dask://", "tcp://")
#: Seconds between two checks, in a local pool's worker, that the campaign's process is alive.
PARENT_POLL = 0.5
_PR_SET_PDEATHSIG = 1  # from linux/prctl.h


def _kill_on_parent_death() -> bool:
    """Ask Linux to SIGKILL this process when its parent dies; False where that is not available."""
    if not sys.platform.startswith("linux"):
        return False
    try:
        libc = ctypes.CDLL(None, use_errno=True)
        return libc.prctl(_PR_SET_PDEATHSIG, int(signal.SIGKILL), 0, 0, 0) == 0
    except (OSError, AttributeError):
        return False


def _poll_parent(parent: int) -> None:
    while os.getppid() == parent:
        time.sleep(PARENT_POLL)
    os._exit(1)  # the parent died: no cleanup is owed to anyone


def watch_parent(parent: int, use_prctl: bool = True) -> None:
    """End this process when ``parent`` dies (the initializer of the local pool's workers).

    Sets Linux's parent-death signal (unless ``use_prctl`` is False) and starts a
    daemon thread that exits the process once its parent is no longer ``parent``
    (orphans are adopted by another process). The thread needs the GIL, so only the
    signal ends a worker stuck in a call that holds it. The parent-death signal is
    sent when the thread that started the worker ends; the pool's workers are
    started by the thread that submits the runs, which outlives the pool.

    Args:
        parent: Process id of the campaign's process.
        use_prctl: Use Linux's parent-death signal where available.
    """
    if use_prctl:
        _kill_on_parent_death()
    if os.getppid() != parent:  # the parent died before the watch was set up
        os._exit(1)
    threading.Thread(target=_poll_parent, args=(parent,), name="watch-campaign-process", daemon=True).start()


def available_cores() -> int:
    """Cores this process may run on."""
    if hasattr(os, "sched_getaffinity"):
        return max(1, len(os.sched_getaffinity(0)))
    return max(1, os.cpu_count() or 1)


def check_workers(workers: object) -> int | None:
    """The ``workers`` argument, checked: None (one process per core) or an integer >= 1.

    Args:
        workers: The value given (a bool is refused, though it is an int).

    Returns:
        ``workers`` unchanged.

    Raises:
        CampaignSpecError: Zero, negative, or not an integer.
    """
    if workers is None:
        return None
    if isinstance(workers, bool) or not isinstance(workers, int) or workers < 1:
        raise CampaignSpecError("workers", workers, "must be an integer >= 1, the processes of the local pool "
                                "(leave it out for one per core)")
    return workers


@dataclass
class ExecutorHandle:
    """An executor and how to let go of it.

    Attributes:
        executor: Something with ``submit`` returning ``concurrent.futures.Future``;
            None to run in this process, one run after another.
        description: For logs and the report (``"local pool of 2 processes"``).
        close: Called once at the end with ``cancel=True`` after an interruption.
    """

    executor: cf.Executor | None
    description: str
    close: Callable[[bool], None]


def _no_close(cancel: bool) -> None:
    return None


def _shutdown(executor: cf.Executor) -> Callable[[bool], None]:
    def close(cancel: bool) -> None:
        if cancel:
            try:
                executor.shutdown(wait=False, cancel_futures=True)
            except TypeError:  # executors without cancel_futures
                executor.shutdown(wait=False)
        else:
            executor.shutdown(wait=True)

    return close


def _is_dask_client(value: object) -> TypeGuard[Client]:
    return type(value).__name__ == "Client" and type(value).__module__.startswith("distributed")


def open_executor(executor: str | cf.Executor | Client | None = None, workers: int | None = None,
                  n_tasks: int | None = None, connect_timeout: float = CONNECT_TIMEOUT) -> ExecutorHandle:
    """Resolve the ``executor`` argument of :func:`~parallel_adaptive.run_campaign`.

    Args:
        executor: ``None`` or ``"local"`` (a process pool of ``workers`` processes, the
            cores by default), ``"serial"`` (this process), ``"dask://HOST:PORT"`` (a
            Dask scheduler), a ``distributed.Client``, or any
            ``concurrent.futures.Executor`` (used as is, not shut down).
        workers: Size of the local pool (an integer >= 1), or None for one per core.
        n_tasks: Runs to execute; the local pool is not made larger than this.
        connect_timeout: Seconds to reach a Dask scheduler and find a worker [s].

    Returns:
        The executor (None for ``"serial"``), its description and how to close it:
        a pool or a client made here is shut down, an executor given is not.

    Raises:
        CampaignSpecError: ``workers`` is not None or an integer >= 1.
        ExecutorError: Unknown executor, Dask not installed, or a scheduler that does
            not answer (or has no worker) within ``connect_timeout``.
    """
    check_executor(executor)
    if executor is None or executor == "local":
        size = check_workers(workers) or available_cores()
        size = min(size, n_tasks) if n_tasks else size
        pool = cf.ProcessPoolExecutor(max_workers=size, mp_context=multiprocessing.get_context("spawn"),
                                      initializer=watch_parent, initargs=(os.getpid(),))
        return ExecutorHandle(pool, f"local pool of {size} process{'es' if size > 1 else ''}", _shutdown(pool))
    if executor == "serial":
        return ExecutorHandle(None, "this process (serial)", _no_close)
    if isinstance(executor, str) and executor.startswith(_DASK_SCHEMES):
        return _dask(executor, connect_timeout)
    if _is_dask_client(executor):
        return ExecutorHandle(executor.get_executor(pure=False), f"Dask cluster at {executor.scheduler.address}",
                              _no_close)
    return ExecutorHandle(executor, type(executor).__name__, _no_close)


def check_executor(executor: object) -> None:
    """Check the ``executor`` argument's form, before anything is written; nothing is started or reached.

    Args:
        executor: As for :func:`open_executor`.

    Raises:
        ExecutorError: Not one of the executors :func:`open_executor` takes, or a Dask
            address that is not ``dask://HOST:PORT``.
    """
    if isinstance(executor, str) and executor.startswith(_DASK_SCHEMES):
        _dask_address(executor)
        return
    if isinstance(executor, str):
        known = executor in ("local", "serial")
    else:
        known = executor is None or _is_dask_client(executor) or isinstance(executor, cf.Executor)
    if not known:
        raise ExecutorError(
            f"unknown executor {executor!r}; use 'local', 'serial', 'dask://HOST:PORT', a distributed.Client "
            "or a concurrent.futures.Executor"
        )


def _dask_address(text: str) -> tuple[str, str, str]:
    """``(tcp://HOST:PORT, HOST, PORT)`` of ``dask://HOST:PORT`` (or ``tcp://HOST:PORT``)."""
    address = "tcp://" + text.split("://", 1)[1]
    host, _, port = address[len("tcp://"):].rpartition(":")
    if not host or not port.isdigit():
        raise ExecutorError(f"executor {text!r}: expected dask://HOST:PORT, e.g. dask://127.0.0.1:8786", address)
    return address, host, port


def _dask(text: str, timeout: float) -> ExecutorHandle:
    """A client of the Dask scheduler at ``dask://HOST:PORT`` (or ``tcp://HOST:PORT``)."""
    address, host, port = _dask_address(text)
    try:
        import distributed
    except ImportError as error:
        raise ExecutorError(
            f"executor {text!r} needs Dask's distributed package; install it with pip install "
            "'parallel_adaptive[dask]' (or pip install 'dask[distributed]')", address,
        ) from error
    try:
        client = distributed.Client(address, timeout=timeout, set_as_default=False)
    except Exception as error:  # OSError, TimeoutError, CommClosedError, ...
        raise ExecutorError(
            f"no Dask scheduler answered at {address} within {timeout:g} s ({type(error).__name__}); start one "
            f"with 'dask scheduler --host {host} --port {port}' and workers with 'dask worker {address}', "
            "or use --executor local", address,
        ) from error
    try:
        client.wait_for_workers(1, timeout=timeout)
    except Exception as error:
        client.close()
        raise ExecutorError(
            f"the Dask scheduler at {address} has no worker after {timeout:g} s; start some with "
            f"'dask worker {address}'", address,
        ) from error
    executor = client.get_executor(pure=False)
    count = len(client.scheduler_info().get("workers", {}))

    def close(cancel: bool) -> None:
        try:
            executor.shutdown(wait=not cancel)
        finally:
            client.close()

    return ExecutorHandle(executor, f"Dask cluster at {address} ({count} worker{'s' if count != 1 else ''})", close)
