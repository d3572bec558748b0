"""Where the runs of a sweep execute: this process, a local process pool, or dask.distributed.

Each executor takes the pending tasks ``(index, parameter mapping)`` and a picklable job
(:func:`~shaftpad.analysis.studies.sweep.metrics.evaluate_point` with its options) and yields
``(index, outcome)`` as runs finish, in any order; the outcome is the job's record, or the
exception that the executor got instead of it (a worker killed or out of memory, a lost
dask worker), which the caller records as a failed run.

Pool workers die with the main process: each one ignores SIGINT, SIGTERM and SIGHUP (the
main process handles them, writes its checkpoint and kills the workers), asks Linux to kill
it when its parent (the main process, or the forkserver) ends, and runs a watchdog thread
that ends it once the main process is gone, however it ended (``kill -9`` included).

The pool is kept between calls in one process (:func:`shared_pool`): a fit's Jacobians, a
map's rows after a sweep reuse its workers.

A pool whose worker died is replaced; the runs that were in flight are run again one at a
time, so the point that kills its worker is recorded as failed and the others are not.
"""

from __future__ import annotations

import atexit
import ctypes
import multiprocessing
import os
import signal
import sys
import threading
import time as _time
import uuid
from collections import deque
from collections.abc import Callable, Iterator, Mapping, Sequence
from concurrent.futures import FIRST_COMPLETED, Future, ProcessPoolExecutor, wait
from concurrent.futures.process import BrokenProcessPool
from typing import Any

from shaftpad.model.parameters import ParameterError

__all__ = ["check_scheduler", "check_workers", "close_shared_pool", "connect", "run_dask",
           "run_pool", "run_serial", "run_tasks", "shared_pool"]

Job = Callable[[Mapping[str, Any]], dict[str, Any]]
Task = tuple[tuple[int, ...], dict[str, Any]]
Outcome = Iterator[tuple[tuple[int, ...], "dict[str, Any] | BaseException"]]

#: seconds between two checks of a worker that the main process still runs
WATCHDOG_INTERVAL = 0.5
#: seconds to wait for killed workers to be reaped
STOP_TIMEOUT = 2.0
#: runs in flight per pool worker (one running, one queued behind it)
PREFETCH = 2
#: seconds to wait for a dask scheduler to answer
CONNECT_TIMEOUT = 10.0
#: prctl option: the signal a Linux process gets when its parent ends
PR_SET_PDEATHSIG = 1
#: signals that stop a sweep: a worker leaves them to the main process, which would
#: otherwise see its workers die first and record their points as failed
STOP_SIGNALS = tuple(getattr(signal, name) for name in ("SIGINT", "SIGTERM", "SIGHUP")
                     if hasattr(signal, name))


def run_serial(tasks: Sequence[Task], job: Job) -> Outcome:
    """The runs one after the other in this process."""
    for index, values in tasks:
        yield index, job(values)


def _alive(pid: int) -> bool:
    """Whether process ``pid`` runs: on Linux a zombie (killed, not yet reaped) counts as
    ended, since its children must not wait for its parent to reap it."""
    try:
        with open(f"/proc/{pid}/stat", "rb") as f:
            return f.read().rsplit(b")", 1)[1].split()[0] not in (b"Z", b"X")
    except FileNotFoundError:
        return False
    except OSError:  # no /proc: ask the kernel
        try:
            os.kill(pid, 0)
        except ProcessLookupError:
            return False
        except PermissionError:
            return True
        return True


def _watch(main_pid: int) -> None:
    while _alive(main_pid):
        _time.sleep(WATCHDOG_INTERVAL)
    os._exit(1)


def _worker_start(main_pid: int) -> None:
    """Initializer of a pool worker: die with the main process (see the module docstring)."""
    for signum in STOP_SIGNALS:
        signal.signal(signum, signal.SIG_IGN)
    if sys.platform.startswith("linux"):
        try:
            ctypes.CDLL(None, use_errno=True).prctl(PR_SET_PDEATHSIG, signal.SIGKILL)
        except (OSError, AttributeError):  # no prctl: the watchdog alone does it
            pass
    threading.Thread(target=_watch, args=(main_pid,), name="shaftpad-watchdog",
                     daemon=True).start()


def _context() -> multiprocessing.context.BaseContext:
    """``fork`` on Linux when this process runs no other thread: a worker then starts in
    milliseconds with every module already imported; else ``forkserver``, whose children fork
    from a clean server (no inherited threads or locks) that imports shaftpad once; ``spawn``
    where there is no ``forkserver`` (Windows), each worker importing shaftpad itself."""
    if sys.platform.startswith("linux") and threading.active_count() == 1:
        return multiprocessing.get_context("fork")
    if "forkserver" not in multiprocessing.get_all_start_methods():
        return multiprocessing.get_context("spawn")
    ctx = multiprocessing.get_context("forkserver")
    ctx.set_forkserver_preload(["shaftpad.analysis.studies.sweep"])
    return ctx


def _new_pool(workers: int) -> ProcessPoolExecutor:
    return ProcessPoolExecutor(max_workers=workers, mp_context=_context(),
                               initializer=_worker_start, initargs=(os.getpid(),))


#: the pool kept between calls of :func:`run_pool` in this process, and its size
_SHARED: dict[str, Any] = {"pool": None, "workers": 0}


def shared_pool(workers: int) -> ProcessPoolExecutor:
    """The process pool of ``workers`` workers that this process keeps between calls (its
    start-up, about 1 s with ``forkserver``, is paid once), ended at exit; a pool of
    another size replaces it."""
    pool = _SHARED["pool"]
    if pool is not None and _SHARED["workers"] == workers:
        return pool
    close_shared_pool()
    pool = _new_pool(workers)
    _SHARED.update(pool=pool, workers=workers)
    return pool


def close_shared_pool(now: bool = False) -> None:
    """End the kept pool, if any (``now``: kill its workers, see :func:`_stop`)."""
    pool = _SHARED["pool"]
    _SHARED.update(pool=None, workers=0)
    if pool is not None:
        _stop(pool, now)


atexit.register(close_shared_pool)


def _stop(pool: ProcessPoolExecutor, now: bool) -> None:
    """Shut ``pool`` down; ``now`` (an interrupt, a broken pool): kill its workers instead
    of waiting for their runs (they hold no files: results come back to this process)."""
    # the executor has no public way to end its workers before Python 3.14
    processes = list((getattr(pool, "_processes", None) or {}).values()) if now else []
    for process in processes:
        process.kill()
    pool.shutdown(wait=not now, cancel_futures=True)
    deadline = _time.monotonic() + STOP_TIMEOUT
    for process in processes:
        process.join(max(0.0, deadline - _time.monotonic()))


def run_pool(tasks: Sequence[Task], job: Job, workers: int) -> Outcome:
    """The runs on the kept pool of ``workers`` local processes (:func:`shared_pool`).

    :data:`PREFETCH` runs per worker are in flight, so that a worker finds its next run
    queued when it ends one; each run is its own task (no chunks): a round trip costs about
    0.1 ms, far below a run, and a run that kills its worker then takes only itself down.
    A worker that dies (killed, out of memory) breaks the pool: the runs then in flight are
    run again alone on a new pool; one that breaks it again yields the BrokenProcessPool.
    An interrupt (or a consumer that stops early) kills the pool's workers.
    """
    todo, suspects = deque(tasks), deque()
    finished = False
    try:
        while todo or suspects:
            pool = shared_pool(workers)
            alone = bool(suspects)
            source, limit = (suspects, 1) if alone else (todo, PREFETCH * workers)
            inflight: dict[Future, Task] = {}
            broken = False
            while (source or inflight) and not broken:
                while source and len(inflight) < limit:
                    task = source.popleft()
                    inflight[pool.submit(job, task[1])] = task
                done, _ = wait(inflight, return_when=FIRST_COMPLETED)
                for future in done:
                    task = inflight.pop(future)
                    try:
                        yield task[0], future.result()
                    except BrokenProcessPool as exc:
                        broken = True
                        if alone:
                            yield task[0], BrokenProcessPool(
                                f"the worker process died while it ran this point "
                                f"(killed or out of memory): {exc}")
                        else:
                            suspects.append(task)
                    except Exception as exc:  # e.g. a result not picklable
                        yield task[0], exc
            if broken:
                suspects.extend(inflight.values())
                close_shared_pool(now=True)
        finished = True
    finally:
        if not finished:
            close_shared_pool(now=True)


def check_workers(workers: int | None) -> int:
    """The number of local workers: ``workers``, or one per core when None."""
    if workers is None:
        return max(1, os.cpu_count() or 1)
    if isinstance(workers, bool) or not isinstance(workers, int) or workers < 1:
        raise ParameterError(f"--workers = {workers!r} must be an integer >= 1")
    return workers


def check_scheduler(scheduler: Any) -> Any:
    """``scheduler`` if it is a ``distributed.Client`` or an address of the form
    ``[PROTOCOL://]HOST:PORT``; else :class:`ParameterError` naming ``--scheduler``."""
    if not isinstance(scheduler, str):
        return scheduler
    try:
        from distributed.comm.addressing import parse_address, parse_host_port
    except ModuleNotFoundError:  # an optional dependency: say how to get it, no traceback
        raise ParameterError(f"--scheduler = {scheduler!r} needs dask.distributed, which is "
                             "not installed: pip install 'shaftpad[dask]'") from None
    try:
        protocol, location = parse_address(scheduler.strip())
        if protocol in ("tcp", "tls", "ws", "wss", "ucx"):
            host, port = parse_host_port(location)
            if not host or not port or any(c.isspace() for c in host):
                raise ValueError(location)
    except (ValueError, TypeError):
        raise ParameterError(f"--scheduler = {scheduler!r} is not a scheduler address: give "
                             "[PROTOCOL://]HOST:PORT, e.g. tcp://10.0.0.5:8786") from None
    return scheduler


def connect(scheduler: Any) -> Any:
    """A ``distributed.Client`` for ``scheduler`` (itself if it is one); a scheduler that
    does not answer is a :class:`ParameterError` naming ``--scheduler``."""
    scheduler = check_scheduler(scheduler)  # first: it names the missing extra
    from distributed import Client  # only when a cluster is asked for

    if isinstance(scheduler, Client):
        return scheduler
    try:
        return Client(scheduler, timeout=CONNECT_TIMEOUT)
    except (OSError, TimeoutError, ValueError) as exc:
        raise ParameterError(f"--scheduler = {scheduler!r}: no scheduler answered within "
                             f"{CONNECT_TIMEOUT:g} s ({type(exc).__name__})") from None


def _dask_bar(futures: list, client: Any) -> threading.Thread:
    """dask's own text bar, in a thread (it blocks until the runs end)."""
    from distributed.diagnostics.progressbar import TextProgressBar
    def show() -> None:
        try:
            TextProgressBar(futures, scheduler=client.scheduler.address, complete=True)
        except Exception:  # a bar must never stop the sweep
            pass

    thread = threading.Thread(target=show, name="shaftpad-dask-progress", daemon=True)
    thread.start()
    return thread


def run_dask(tasks: Sequence[Task], job: Job, client: Any, bar: bool = False,
             close: bool = False) -> Outcome:
    """The runs on the dask.distributed cluster of ``client`` (see :func:`connect`), closed
    at the end if ``close``; with ``bar``, dask's own progress bar on stdout. A run whose
    worker was lost yields its exception."""
    from distributed import as_completed as dask_completed
    token = uuid.uuid4().hex[:12]
    keys = [f"shaftpad-sweep-{token}-{n}" for n in range(len(tasks))]
    index_of = {key: index for key, (index, _) in zip(keys, tasks, strict=True)}
    futures = client.map(job, [values for _, values in tasks], key=keys, pure=False)
    shown = _dask_bar(futures, client) if bar else None
    try:
        for future in dask_completed(futures):
            try:
                outcome = future.result()
            except Exception as exc:  # KilledWorker, a lost connection, …
                outcome = exc
            yield index_of[future.key], outcome
    finally:
        client.cancel(futures)
        if shown is not None:  # let the bar close its connection before the client does
            shown.join(STOP_TIMEOUT)
        if close:
            client.close()


def run_tasks(tasks: Sequence[Task], job: Job, workers: int | None = 1,
              scheduler: Any = None) -> Outcome:
    """The runs where the ``--workers N | --scheduler ADDRESS`` pair says: on the dask
    cluster at ``scheduler`` (a client this function opens is closed at the end), else on
    the kept pool of ``workers`` processes (None: one per core), or in this process for
    one worker or one task."""
    if scheduler is not None:
        client = connect(scheduler)
        return run_dask(tasks, job, client, close=client is not scheduler)
    workers = check_workers(workers)
    if workers == 1 or len(tasks) <= 1:
        return run_serial(tasks, job)
    return run_pool(tasks, job, min(workers, len(tasks)))
