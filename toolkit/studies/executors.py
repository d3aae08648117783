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
from toolkit.core.resources import check_time, format_seconds
from toolkit.core.signature import keywords
from toolkit.errors import NoWorkerError
from toolkit.studies.records import write_record
from toolkit.studies.runs import pack_model, run_chunk, run_cost

__all__ = ["InlineExecutor", "die_with_parent", "resolve_executor", "dask_client_of",
           "wait_for_workers", "live_threads", "collect", "case_chunks", "run_cases",
           "stopped_workers", "release_pool", "probe_dask_scheduler", "estimate_time",
           "ANNOUNCE_SECONDS",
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
    after ``worker_timeout`` without one). On a local process pool the same second
    checks the pool's processes: one that has stayed stopped (``SIGSTOP``, a debugger)
    for ``worker_timeout`` seconds can never finish its chunk, and ends the sweep with
    :class:`~toolkit.errors.NoWorkerError` naming it (:func:`stopped_workers`); a
    worker that died breaks the pool, which raises at once. A failed task raises its
    error here; on any error or interrupt the tasks not yet begun are cancelled. The
    caller shuts an owned ``pool`` down.

    Parameters
    ----------
    pool : concurrent.futures.Executor
        Where the tasks run.
    client : dask.distributed.Client or None
        The dask client behind ``pool``, if any.
    fn : callable
        The task (:func:`~toolkit.studies.runs.run_chunk`).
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
        if client is None and not hasattr(pool, "_processes"):
            for fut in as_completed(futures):
                finished(futures[fut], fut.result())
            return
        pending = set(futures)
        stopped_since: dict[int, float] = {}
        while pending:
            done, pending = wait(pending, timeout=1.0, return_when=FIRST_COMPLETED)
            for fut in done:
                finished(futures[fut], fut.result())
            if not done and pending:
                if client is not None:
                    wait_for_workers(client, timeout=worker_timeout)
                else:
                    _check_stopped(pool, stopped_since, timeout=worker_timeout)
    except BaseException:
        for fut in futures:
            fut.cancel()
        raise


@keywords
def stopped_workers(pool) -> list[int]:
    """The process ids of the local pool's workers that are stopped now (state ``T`` or
    ``t`` in ``/proc/PID/stat``: ``SIGSTOP``, ``SIGTSTP``, a tracer).

    Reads the worker list of a :class:`concurrent.futures.ProcessPoolExecutor` (its
    ``_processes`` attribute, the only place the standard library keeps it); any other
    executor, or a system without ``/proc``, gives an empty list: no check, as before.

    Parameters
    ----------
    pool : concurrent.futures.Executor
        The sweep's executor.

    Returns
    -------
    list of int
        The stopped workers' process ids, in increasing order.
    """
    processes = getattr(pool, "_processes", None) or {}
    stopped = []
    for pid in sorted(processes):
        try:
            with open(f"/proc/{pid}/stat", "rb") as f:
                stat = f.read()
        except OSError:  # gone (the pool notices by itself) or no /proc
            continue
        end = stat.rfind(b")")  # the command name may hold spaces and brackets
        if end >= 0 and stat[end + 2:end + 3] in (b"T", b"t"):
            stopped.append(pid)
    return stopped


def _check_stopped(pool, since: dict[int, float], *, timeout: float) -> None:
    """Raise NoWorkerError once a worker of ``pool`` has stayed stopped for
    ``timeout`` seconds; ``since`` records when each was first seen stopped."""
    now = time.monotonic()
    stopped = stopped_workers(pool)
    for pid in list(since):
        if pid not in stopped:
            del since[pid]  # it went on (SIGCONT)
    for pid in stopped:
        since.setdefault(pid, now)
        if now - since[pid] >= timeout:
            raise NoWorkerError(
                f"worker process {pid} of the sweep's pool has been stopped (SIGSTOP or a "
                f"debugger) for {now - since[pid]:.0f} s (worker_timeout {timeout:g} s): "
                f"its cases cannot finish (cases finished so far are in the sweep's cache, "
                f"if it has one)")


@keywords
def release_pool(pool) -> None:
    """Shut down a pool the sweep owns without waiting on a worker that cannot end.

    A stopped worker (:func:`stopped_workers`) would hold ``shutdown(wait=True)``
    forever: it is the sweep's own process, holds nothing worth saving (the parent
    writes every cache record), and is killed first (``SIGKILL`` ends a stopped process
    too); then the pool is shut down, its cases not yet begun cancelled.

    Parameters
    ----------
    pool : concurrent.futures.Executor
        The executor :func:`resolve_executor` created.
    """
    for pid in stopped_workers(pool):
        try:
            os.kill(pid, signal.SIGKILL)
        except OSError:  # already gone
            pass
    pool.shutdown(wait=True, cancel_futures=True)


#: most bytes a dask handshake's first message may announce: the real one is a few
#: hundred bytes, and a non-dask service's first bytes read as a length are huge
_DASK_HANDSHAKE_MAX = 1 << 20


@keywords
def probe_dask_scheduler(address: str, *, timeout: float = 5.0) -> None:
    """Check that ``tcp://HOST:PORT`` answers as a dask scheduler before a client
    connects to it.

    A dask server writes its handshake as soon as a connection opens: a frame whose
    first 8 bytes are its length (a native-order unsigned 64-bit integer, as
    ``distributed.comm.tcp`` reads it). Another service either says nothing (an HTTP
    server waits for a request) or sends text (an SSH or SMTP banner), whose first 8
    bytes read as a length of exabytes: dask's own client would try to allocate that,
    or wait forever. Addresses of other schemes (``tls://``, ``ws://``,
    ``inproc://``) are not probed.

    Parameters
    ----------
    address : str
        The scheduler's address, ``tcp://HOST:PORT`` or ``HOST:PORT``.
    timeout : float, optional
        Seconds to wait for the connection and the handshake's first bytes.

    Raises
    ------
    OSError
        No connection (refused, unreachable, timed out).
    toolkit.errors.NoWorkerError
        The service at ``address`` does not answer as a dask scheduler; the message
        says what it did.
    """
    import socket
    import struct

    text = address.strip()
    if "://" in text:
        scheme, _, rest = text.partition("://")
        if scheme != "tcp":
            return
    else:
        rest = text
    host, sep, port_text = rest.rpartition(":")
    if not sep or not port_text.isdigit():
        return  # dask's own parser reports a malformed address
    host = host.strip("[]") or "127.0.0.1"
    with socket.create_connection((host, int(port_text)), timeout=timeout) as sock:
        deadline = time.monotonic() + timeout
        head = b""
        while len(head) < 8:
            left = deadline - time.monotonic()
            if left <= 0:
                break
            sock.settimeout(left)
            try:
                chunk = sock.recv(8 - len(head))
            except TimeoutError:
                break
            if not chunk:
                break
            head += chunk
    if len(head) < 8:
        said = "closed the connection" if head or time.monotonic() < deadline \
            else f"sent no dask handshake within {timeout:g} s"
        raise NoWorkerError(f"{address} is not a dask scheduler: it {said}")
    (length,) = struct.unpack("Q", head)
    if not 0 < length <= _DASK_HANDSHAKE_MAX:
        raise NoWorkerError(f"{address} is not a dask scheduler: its first bytes "
                            f"{head!r} are not a dask handshake")


#: a sweep estimated to take longer than this (s) says so on stderr before it starts,
#: when it shows its progress
ANNOUNCE_SECONDS = 10.0


@keywords
def estimate_time(model, *, cases, chunks, n_workers: int) -> float:
    """The wall time, s, that the ``cases`` of ``model``, in ``chunks`` over ``n_workers``
    workers, are estimated to take here.

    Each case costs its run's fixed part plus its steps (``duration / dt``) times the
    step's cost, both measured now on the case with the shortest step
    (:func:`~toolkit.studies.runs.run_cost`); the chunks go longest first to the first
    free worker, as :func:`collect` sends them. The workers that run at once are at
    most the cores that the machine's other work leaves free: ``min(n_workers, cpus -
    other)``, at least 1, where ``other`` is the one-minute load average less this
    process's own 1 (it has just been computing; its workers' parent then sleeps).
    Measured on a 2-core machine at load 5.4: two workers ran no faster than one, and
    this rule predicted so. Assumed: a running worker is as fast as this process was while it
    measured, and the pool's start-up and the model's transfer are small beside the
    runs; the load average lags by about a minute, so the figure is a guide.

    Parameters
    ----------
    model : TelescopeModel
        The sweep's model.
    cases : list of dict
        The completed cases, with their steps.
    chunks : list of list of int
        The chunks, as :func:`case_chunks` makes them.
    n_workers : int
        Workers of the executor.
    """
    if not chunks:
        return 0.0
    probe = min((i for ch in chunks for i in ch), key=lambda i: cases[i]["dt"])
    fixed, per_step = run_cost(model, case=cases[probe])
    cpus = os.cpu_count() or 1
    try:
        free = cpus - max(0.0, os.getloadavg()[0] - 1.0)
    except OSError:  # no load average on this system
        free = cpus
    lanes = [0.0] * max(1, min(n_workers, int(free + 0.5)))
    for chunk in chunks:
        cost = sum(fixed + per_step * cases[i]["duration"] / cases[i]["dt"] for i in chunk)
        k = lanes.index(min(lanes))
        lanes[k] += cost
    return max(lanes)


@keywords
def run_cases(model, *, fingerprint, cases, keys, todo, stats, cache, pool, client,
              workers, chunksize, show, progress, worker_timeout=30.0, max_time=None):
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
    max_time : float, optional
        Seconds the runs may take: a larger :func:`estimate_time` is refused before any
        runs (:class:`~toolkit.core.resources.ResourceLimitError`).
    """
    parcel = pack_model(model, fingerprint=fingerprint)
    if client is not None:  # the cluster's own size decides the chunks
        wait_for_workers(client, timeout=worker_timeout)
    n_workers = (sum(client.nthreads().values()) if client is not None else 0) \
        or getattr(pool, "_max_workers", None) or workers
    chunks = case_chunks(cases, todo=todo, n_workers=n_workers, chunksize=chunksize)
    if max_time is not None or show:
        estimate = estimate_time(model, cases=cases, chunks=chunks, n_workers=n_workers)
        runs = f"{len(todo)} run{'s' if len(todo) != 1 else ''}"
        check_time(estimate, max_time=max_time, what=f"the sweep's {runs}")
        if show and estimate > ANNOUNCE_SECONDS:
            print(f"sweep: {runs} on {n_workers} worker{'s' if n_workers != 1 else ''}, "
                  f"about {format_seconds(estimate)} (estimated here now)",
                  file=sys.stderr, flush=True)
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
