"""Where the cases of a sweep run: any :class:`concurrent.futures.Executor`, a local
process pool by default, this process itself for one worker, or a
``dask.distributed.Client`` (dask is an optional extra, never imported here: the
caller's client brings it). The cases go out in chunks, longest first, and each
finished chunk is collected (and cached) as it ends.
"""

from __future__ import annotations

import ctypes
import os
import signal
import sys
import threading
import time
from concurrent.futures import (
    FIRST_COMPLETED,
    Executor,
    Future,
    ProcessPoolExecutor,
    as_completed,
    wait,
)

from toolkit.core import checks as check
from toolkit.core.signature import keywords
from toolkit.errors import NoWorkerError
from toolkit.studies.records import write_record
from toolkit.studies.runs import pack_model, run_chunk

__all__ = ["InlineExecutor", "die_with_parent", "resolve_executor", "dask_client_of",
           "wait_for_workers", "live_threads", "collect", "case_chunks", "run_cases",
           "DASK_CONFIG", "MAX_CHUNK", "TICK"]


class InlineExecutor(Executor):
    """Runs the cases in this process (one worker: no pool to start); the sweep calls
    its chunks one after the other and never submits to it."""

    _max_workers = 1

    def submit(self, fn, /, *args, **kwargs):
        """Call ``fn(*args, **kwargs)`` now, in this process.

        Parameters
        ----------
        fn : callable
            The function to call.
        *args : object
            Its positional arguments.
        **kwargs : object
            Its keyword arguments.

        Returns
        -------
        concurrent.futures.Future
            A future already done, with ``fn``'s value (or the exception it raised).
        """
        fut = Future()
        fut.set_result(fn(*args, **kwargs))
        return fut


#: PR_SET_PDEATHSIG of <linux/prctl.h>: the signal a process gets when its parent dies
_PR_SET_PDEATHSIG = 1


@keywords
def die_with_parent(parent: int) -> None:
    """Initializer of the local pool's worker processes: never outlive the sweep.

    On Linux the kernel sends the worker SIGKILL when its parent dies (``prctl
    PR_SET_PDEATHSIG``), so ``kill -9`` of ``dither sweep`` leaves no worker blocked on
    its pipe; elsewhere (or if prctl fails) a daemon thread polls ``os.getppid()``
    every 0.5 s. A parent that died before this ran is caught by the first check.
    Workers hold nothing worth saving: the parent writes every cache record.

    Parameters
    ----------
    parent : int
        The process id of the sweep (passed positionally, as a pool's ``initargs``).
    """
    if sys.platform.startswith("linux"):
        try:
            libc = ctypes.CDLL(None, use_errno=True)
            if libc.prctl(_PR_SET_PDEATHSIG, signal.SIGKILL, 0, 0, 0) == 0:
                parent_watched = True
            else:
                parent_watched = False
        except (OSError, AttributeError):
            parent_watched = False
    else:
        parent_watched = False
    if os.getppid() != parent:
        os._exit(1)
    if not parent_watched:
        def watch():
            while os.getppid() == parent:
                time.sleep(0.5)
            os._exit(1)

        threading.Thread(target=watch, name="parent-watchdog", daemon=True).start()


@keywords
def resolve_executor(executor, *, workers: int):
    """The executor a sweep runs on, and whether the sweep owns it (and shuts it down).

    Parameters
    ----------
    executor : concurrent.futures.Executor, dask.distributed.Client or None
        The caller's; None: a new process pool of ``workers`` processes (this process
        itself, :class:`InlineExecutor`, for one worker), whose workers die with this
        process (:func:`die_with_parent`). A dask client gives its
        ``concurrent.futures`` view.
    workers : int
        Size of the default pool.

    Returns
    -------
    (executor, owned)
    """
    if executor is None:
        if workers == 1:
            return InlineExecutor(), True
        return ProcessPoolExecutor(max_workers=workers, initializer=die_with_parent,
                                   initargs=(os.getpid(),)), True
    if isinstance(executor, Executor):
        return executor, False
    mod = type(executor).__module__ or ""
    if mod.startswith("distributed") and hasattr(executor, "get_executor"):
        # dask.distributed.Client: its concurrent.futures view (dask imported by the caller)
        return executor.get_executor(pure=False), False
    raise check.ParameterTypeError(
        "executor", "executor must be None, a concurrent.futures.Executor or a "
                    f"dask.distributed.Client, got {executor!r}")


@keywords
def dask_client_of(executor):
    """The dask client ``executor`` is, or None.

    Parameters
    ----------
    executor : object
        The caller's executor.
    """
    mod = type(executor).__module__ or ""
    return executor if mod.startswith("distributed") and hasattr(executor, "nthreads") \
        else None


@keywords
def wait_for_workers(client, *, timeout: float) -> None:
    """Return once the cluster has a live worker (a cluster whose workers all died would
    otherwise hold the sweep's tasks forever).

    Parameters
    ----------
    client : dask.distributed.Client
        The cluster's client.
    timeout : float
        Seconds without a live worker before giving up.

    Raises
    ------
    toolkit.errors.NoWorkerError
        No live worker for ``timeout`` seconds, or a scheduler that does not answer.
    """
    deadline = time.monotonic() + timeout
    while True:
        try:
            if client.nthreads():
                return
        except Exception as exc:  # the scheduler itself is gone
            raise NoWorkerError(f"the dask scheduler does not answer "
                                f"({type(exc).__name__}); cannot run the sweep") from None
        if time.monotonic() >= deadline:
            raise NoWorkerError(f"the dask cluster has had no live worker for "
                                f"{timeout:g} s (worker_timeout); the sweep cannot run")
        time.sleep(min(0.5, max(0.0, deadline - time.monotonic())))


#: seconds between redraws of a sweep's progress bar while no case finishes
TICK = 0.5


def _tick(bar, delay: float):
    """Redraw ``bar`` every :data:`TICK` s from ``delay`` on, so that its elapsed time
    runs while the first cases (or one slow case) compute: tqdm itself draws only when
    a case finishes. Returns the function that stops the redraws."""
    stop = threading.Event()

    def run():
        if stop.wait(delay):
            return
        while True:
            bar.refresh()
            if stop.wait(TICK):
                return

    thread = threading.Thread(target=run, name="sweep-progress", daemon=True)
    thread.start()

    def halt():
        stop.set()
        thread.join()

    return halt


#: dask settings for a cluster that runs sweeps, CPU-bound cases of a fraction of a
#: second each: ``with dask.config.set(DASK_CONFIG): cluster = LocalCluster(...)`` (or
#: the same keys in the cluster's dask configuration file). dask's housekeeping by
#: default wakes each server 50 times a second (its event-loop health tick), samples the
#: worker's stack every 10 ms (its statistical profiler), polls each worker's memory
#: every 100 ms and its system figures every 500 ms; on a 2-core machine that took
#: about 0.1 of a core from the 2 workers of a sweep (the client process, which holds a
#: LocalCluster's scheduler and nannies, used 0.26 s of CPU per 2.6 s sweep; 0.13 s with
#: these settings). Nothing here changes a result.
DASK_CONFIG = {
    "distributed.worker.profile.enabled": False,
    "distributed.admin.tick.interval": "1s",
    "distributed.worker.memory.monitor-interval": "1s",
    "distributed.admin.system-monitor.interval": "2s",
    "distributed.admin.system-monitor.gil.enabled": False,
}

#: most cases in a chunk (a fraction of a second each, so that an interrupted sweep has
#: cached nearly everything it computed)
MAX_CHUNK = 8


@keywords
def case_chunks(cases, *, todo, n_workers: int, chunksize: int | None) -> list[list[int]]:
    """The cases ``todo`` (indices into ``cases``) in the chunks sent to ``n_workers``
    workers, the longest first.

    A given ``chunksize`` cuts them in order. Otherwise a chunk holds at most
    :data:`MAX_CHUNK` cases and about a quarter of a worker's share of the steps (a
    case's ``duration / dt``, what it costs), so that about 4 chunks go to each worker
    and the long cases of a grid (a dither's resolving step can be 1/10260 of its
    period) stand alone instead of holding back a chunk of others. The chunks go out
    longest first, so that the last ones to finish are short and no worker idles while
    another still has a long chunk to run.

    Parameters
    ----------
    cases : list of dict
        The completed cases, with their steps.
    todo : list of int
        The indices of the cases to run.
    n_workers : int
        Workers of the executor.
    chunksize : int or None
        Cases per chunk; None: as above.
    """
    steps = {i: cases[i]["duration"] / cases[i]["dt"] for i in todo}
    if chunksize is not None:
        chunks = [todo[k:k + chunksize] for k in range(0, len(todo), chunksize)]
    else:
        share = sum(steps.values()) / (4 * n_workers)
        chunks, chunk, acc = [], [], 0.0
        for i in todo:
            if chunk and (len(chunk) == MAX_CHUNK or acc + steps[i] > share * (1 + 1e-9)):
                chunks.append(chunk)
                chunk, acc = [], 0.0
            chunk.append(i)
            acc += steps[i]
        chunks.append(chunk)
    return sorted(chunks, key=lambda ch: -sum(steps[i] for i in ch))


@keywords
def live_threads(client) -> int:
    """The worker threads a dask cluster has now (0 when its scheduler does not answer);
    no waiting.

    Parameters
    ----------
    client : dask.distributed.Client
        The cluster's client.
    """
    try:
        return sum(client.nthreads().values())
    except Exception:  # the scheduler is gone: nothing to send work to
        return 0


@keywords
def collect(pool, *, client, fn, parcel, tasks, finished, worker_timeout: float) -> None:
    """Submit ``fn(parcel, payload)`` for each ``(tag, payload)`` of ``tasks`` to
    ``pool`` and call ``finished(tag, result)`` as each ends, in the order they end.

    With a dask ``client``, whenever no task ended for a second the cluster is checked
    for a live worker (:func:`wait_for_workers`, :class:`~toolkit.errors.NoWorkerError`
    after ``worker_timeout`` without one). A failed task raises its error here; on any
    error or interrupt the tasks not yet begun are cancelled. The caller shuts an owned
    ``pool`` down.

    Parameters
    ----------
    pool : concurrent.futures.Executor
        Where the tasks run.
    client : dask.distributed.Client or None
        The dask client behind ``pool``, if any.
    fn : callable
        The task (:func:`~toolkit.studies.runs.run_chunk` or
        :func:`~toolkit.studies.runs.steps_chunk`).
    parcel : tuple
        The model (:func:`~toolkit.studies.runs.pack_model`).
    tasks : iterable of (tag, payload)
        The chunks.
    finished : callable
        Called with the tag and the result of each task.
    worker_timeout : float
        As for :func:`wait_for_workers`.
    """
    futures = {}
    try:
        for tag, payload in tasks:
            futures[pool.submit(fn, parcel, payload)] = tag
        if client is None:
            for fut in as_completed(futures):
                finished(futures[fut], fut.result())
            return
        pending = set(futures)
        while pending:
            done, pending = wait(pending, timeout=1.0, return_when=FIRST_COMPLETED)
            for fut in done:
                finished(futures[fut], fut.result())
            if not done and pending:
                wait_for_workers(client, timeout=worker_timeout)
    except BaseException:
        for fut in futures:
            fut.cancel()
        raise


@keywords
def run_cases(model, *, fingerprint, cases, keys, todo, stats, cache, pool, client,
              workers, chunksize, show, progress, worker_timeout=30.0):
    """Run the cases ``todo`` on ``pool`` (the sweep's executor, shut down by the
    sweep), filling in ``stats`` and writing each finished case to ``cache``.

    Parameters
    ----------
    model : TelescopeModel
        The sweep's model.
    fingerprint : str
        Its :func:`~toolkit.studies.cases.model_fingerprint`.
    cases, keys : list
        The completed cases and their cache keys.
    todo : list of int
        The indices of the cases to run.
    stats : list
        The statistics of each case, filled in here.
    cache : pathlib.Path or None
        The cache folder.
    pool : concurrent.futures.Executor
        The sweep's executor.
    client : dask.distributed.Client or None
        The dask client behind ``pool``, if any.
    workers : int
        Size of the default pool, for an executor that does not tell its own.
    chunksize : int or None
        As for :func:`case_chunks`.
    show : bool
        Show a progress bar.
    progress : bool or None
        The caller's choice (None: the bar appears after a second).
    worker_timeout : float
        As for :func:`wait_for_workers`.
    """
    parcel = pack_model(model, fingerprint=fingerprint)
    if client is not None:  # the cluster's own size decides the chunks
        wait_for_workers(client, timeout=worker_timeout)
    n_workers = (sum(client.nthreads().values()) if client is not None else 0) \
        or getattr(pool, "_max_workers", None) or workers
    chunks = case_chunks(cases, todo=todo, n_workers=n_workers, chunksize=chunksize)
    bar = stop_ticks = None
    if show:
        from tqdm import tqdm  # only when a bar is shown

        # delay: the bar appears only once the sweep has run for a second
        delay = 1.0 if progress is None else 0.0
        bar = tqdm(total=len(todo), unit="case", desc="sweep", leave=False, delay=delay)
        stop_ticks = _tick(bar, delay)

    def finished(chunk, results):
        for i, st in zip(chunk, results, strict=True):
            stats[i] = st
            if cache is not None:
                write_record(cache / f"{keys[i]}.json", key=keys[i], case=cases[i], stats=st)
        if bar is not None:
            bar.update(len(chunk))

    try:
        if isinstance(pool, InlineExecutor):  # one chunk after the other, cached as it ends
            for chunk in chunks:
                finished(chunk, run_chunk(parcel, [cases[i] for i in chunk]))
            return
        collect(pool, client=client, fn=run_chunk, parcel=parcel,
                tasks=[(chunk, [cases[i] for i in chunk]) for chunk in chunks],
                finished=finished, worker_timeout=worker_timeout)
    finally:
        if bar is not None:
            stop_ticks()
            bar.close()
