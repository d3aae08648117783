"""A sweep never hangs on a worker or a scheduler that cannot answer: a stopped pool
worker ends it with a clear error after ``worker_timeout``, and an address that is not a
dask scheduler is refused before dask reads a byte of it."""

from __future__ import annotations

import os
import signal
import socket
import subprocess
import sys
import threading
import time
from concurrent.futures import ProcessPoolExecutor

import pytest

from toolkit.errors import NoWorkerError
from toolkit.studies import executors as ex


def _slow_echo(parcel, payload):
    time.sleep(payload)
    return [payload]


def _worker_pids(pool):
    # a ProcessPoolExecutor starts its workers on the first submit
    return sorted(pool._processes)


@pytest.mark.slow
def test_stopped_worker_ends_collect_and_pool_is_released():
    pool = ProcessPoolExecutor(max_workers=1)
    try:
        # warm the worker up, then stop it before it takes the next task
        assert pool.submit(_slow_echo, None, 0.0).result() == [0.0]
        (pid,) = _worker_pids(pool)
        os.kill(pid, signal.SIGSTOP)
        time.sleep(0.1)
        assert ex.stopped_workers(pool) == [pid]
        got = []
        t0 = time.monotonic()
        with pytest.raises(NoWorkerError, match=rf"worker process {pid} .* stopped"):
            ex.collect(pool, client=None, fn=_slow_echo, parcel=None,
                       tasks=[("a", 0.01), ("b", 0.01)],
                       finished=lambda tag, res: got.append(tag), worker_timeout=1.5)
        waited = time.monotonic() - t0
        # about the timeout, checked once a second: never the forever of before
        assert 1.5 <= waited < 6.0
        assert got == []
    finally:
        t0 = time.monotonic()
        ex.release_pool(pool)  # kills the stopped worker instead of waiting on it
        assert time.monotonic() - t0 < 10.0
    assert ex.stopped_workers(pool) == []


def test_worker_that_continues_is_not_blamed():
    pool = ProcessPoolExecutor(max_workers=1)
    try:
        pool.submit(_slow_echo, None, 0.0).result()
        (pid,) = _worker_pids(pool)
        os.kill(pid, signal.SIGSTOP)
        # SIGCONT before the timeout: the sweep goes on and finishes
        threading.Timer(1.2, os.kill, (pid, signal.SIGCONT)).start()
        got = []
        ex.collect(pool, client=None, fn=_slow_echo, parcel=None, tasks=[("a", 0.01)],
                   finished=lambda tag, res: got.append((tag, res)), worker_timeout=3.0)
        assert got == [("a", [0.01])]
    finally:
        ex.release_pool(pool)


def test_stopped_workers_of_other_executors_is_empty():
    assert ex.stopped_workers(ex.InlineExecutor()) == []


class _Server:
    """A loopback TCP server that, on each connection, sends ``banner`` (None: says
    nothing) and keeps the connection open for ``hold`` seconds."""

    def __init__(self, banner: bytes | None, hold: float = 3.0):
        self.sock = socket.create_server(("127.0.0.1", 0))
        self.sock.settimeout(10.0)
        self.address = f"tcp://127.0.0.1:{self.sock.getsockname()[1]}"
        self.banner, self.hold = banner, hold
        self.thread = threading.Thread(target=self._serve, daemon=True)
        self.thread.start()

    def _serve(self):
        try:
            conn, _ = self.sock.accept()
        except OSError:
            return
        with conn:
            if self.banner is not None:
                conn.sendall(self.banner)
            time.sleep(self.hold)

    def close(self):
        self.sock.close()


@pytest.mark.parametrize("banner", [b"SSH-2.0-OpenSSH_9.2p1 Debian\r\n",
                                    b"220 mail.example ESMTP\r\n"])
def test_banner_service_is_not_a_scheduler(banner):
    server = _Server(banner)
    try:
        t0 = time.monotonic()
        with pytest.raises(NoWorkerError, match="is not a dask scheduler: its first bytes"):
            ex.probe_dask_scheduler(server.address, timeout=2.0)
        assert time.monotonic() - t0 < 2.0
    finally:
        server.close()


def test_silent_service_is_not_a_scheduler():
    server = _Server(None, hold=3.0)
    try:
        t0 = time.monotonic()
        with pytest.raises(NoWorkerError, match=r"sent no dask handshake within 0.5 s"):
            ex.probe_dask_scheduler(server.address, timeout=0.5)
        assert time.monotonic() - t0 < 2.0
    finally:
        server.close()


def test_service_that_hangs_up_is_not_a_scheduler():
    server = _Server(b"", hold=0.0)
    try:
        with pytest.raises(NoWorkerError, match="closed the connection"):
            ex.probe_dask_scheduler(server.address, timeout=2.0)
    finally:
        server.close()


def test_a_dask_handshake_passes_the_probe():
    # what distributed.comm.tcp writes first: an 8-byte native length, then the frame
    import struct

    server = _Server(struct.pack("Q", 180) + b"\x00" * 180)
    try:
        ex.probe_dask_scheduler(server.address, timeout=2.0)
    finally:
        server.close()


def test_other_schemes_are_not_probed():
    ex.probe_dask_scheduler("tls://127.0.0.1:1", timeout=0.1)
    ex.probe_dask_scheduler("inproc://127.0.0.1/1/2", timeout=0.1)


def test_cli_refuses_a_banner_scheduler_in_one_line():
    pytest.importorskip("dask.distributed")
    server = _Server(b"SSH-2.0-OpenSSH_9.2p1\r\n", hold=10.0)
    try:
        t0 = time.monotonic()
        proc = subprocess.run(
            [sys.executable, "-m", "toolkit", "sweep", "--amplitude", "0,0.18deg/s",
             "--rate", "0.3mdeg/s", "--duration", "2s", "--window", "1s", "2s",
             "--scheduler", server.address, "--no-progress"],
            capture_output=True, text=True, timeout=60, stdin=subprocess.DEVNULL)
        took = time.monotonic() - t0
    finally:
        server.close()
    assert proc.returncode == 2, proc.stderr
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1, proc.stderr
    assert "--scheduler" in lines[0] and "is not a dask scheduler" in lines[0]
    assert "Traceback" not in proc.stderr
    assert took < 30.0


@pytest.mark.slow
def test_cli_sweep_with_a_stopped_worker_ends_within_a_minute(tmp_path):
    # the whole command, as a user would meet it: `dither sweep` on a local pool of two,
    # one worker stopped from outside; the sweep ends with one line within 60 s and
    # leaves no process behind
    cmd = [sys.executable, "-m", "toolkit", "sweep", "--amplitude", "0.1,0.15,0.2,0.25deg/s",
           "--rate", "0.2,0.3mdeg/s", "--mu", "0.0012,0.0016,0.002", "--duration", "60s",
           "--window", "40s", "60s", "--workers", "2", "--no-progress"]
    proc = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                            stdin=subprocess.DEVNULL)
    try:
        children = []
        deadline = time.monotonic() + 40.0
        while time.monotonic() < deadline and len(children) < 2:
            time.sleep(0.2)
            children = _children(proc.pid)
        assert len(children) >= 2, "the sweep's pool never started"
        time.sleep(0.5)
        os.kill(children[0], signal.SIGSTOP)
        t0 = time.monotonic()
        _, err = proc.communicate(timeout=90)
        took = time.monotonic() - t0
    finally:
        if proc.poll() is None:
            proc.kill()
    # a failure of the machine, not of the input: exit 1, one line
    assert proc.returncode == 1, err
    assert len(err.strip().splitlines()) == 1, err
    assert "stopped" in err and "Traceback" not in err
    assert took < 60.0
    time.sleep(0.5)
    assert not [pid for pid in children if _alive(pid)]


def _children(pid: int) -> list[int]:
    found = []
    for entry in os.listdir("/proc"):
        if not entry.isdigit():
            continue
        try:
            with open(f"/proc/{entry}/stat", "rb") as f:
                stat = f.read()
        except OSError:
            continue
        fields = stat[stat.rfind(b")") + 2:].split()
        if int(fields[1]) == pid:
            found.append(int(entry))
    return sorted(found)


def _alive(pid: int) -> bool:
    try:
        with open(f"/proc/{pid}/stat", "rb") as f:
            stat = f.read()
    except OSError:
        return False
    return stat[stat.rfind(b")") + 2:stat.rfind(b")") + 3] != b"Z"


# --- the time estimate ------------------------------------------------------------------

@pytest.fixture(scope="module")
def axis34(tmp_path_factory):
    """The 34-m class axis of tests/example_axes.py (not the built-in model)."""
    from tests.example_axes import AXIS_34M
    from toolkit.models.telescope import from_toml

    path = tmp_path_factory.mktemp("axis") / "axis34.toml"
    path.write_text(AXIS_34M)
    return from_toml(path)


def test_max_time_refuses_before_any_case_runs(tmp_path, axis34):
    from toolkit.core.resources import ResourceLimitError
    from toolkit.core.units import DEG, MDEG
    from toolkit.studies import sweeps as sw
    model = axis34
    grid = {"amplitude": [0.0, 0.2 * DEG], "rate": [0.3 * MDEG]}
    with pytest.raises(ResourceLimitError, match=r"the sweep's 2 runs would take about .* "
                                                 r"more than max_time") as info:
        sw.sweep(model, grid=grid, workers=1, duration=5.0, window=(4.0, 5.0),
                 progress=False, max_time=1e-6, cache_dir=tmp_path / "cache")
    assert info.value.parameter == "max_time"
    assert not list((tmp_path / "cache").glob("*.json"))  # nothing ran
    # a bound it meets: the same table as without one
    free = sw.sweep(model, grid=grid, workers=1, duration=5.0, window=(4.0, 5.0),
                    progress=False)
    bounded = sw.sweep(model, grid=grid, workers=1, duration=5.0, window=(4.0, 5.0),
                       progress=False, max_time=600.0)
    assert bounded.rows == free.rows


def test_estimate_grows_with_the_steps(axis34):
    from toolkit.core.units import MDEG
    from toolkit.studies import cases as cs
    model = axis34
    settings = cs.run_settings(duration=4.0, dt=1e-3, window=(3.0, 4.0), ramp=0.0)
    nominal = cs.nominal_friction(model)
    short = [cs.complete_case(c, nominal=nominal, settings=settings)
             for c in cs.expand_grid({"amplitude": [0.0], "rate": [0.3 * MDEG] * 4})]
    long = [dict(c, duration=40.0, t0=30.0, t1=40.0) for c in short]
    for c in short + long:
        c["dt"] = 1e-3
    chunks = [[0, 1], [2, 3]]
    t_short = ex.estimate_time(model, cases=short, chunks=chunks, n_workers=1)
    t_long = ex.estimate_time(model, cases=long, chunks=chunks, n_workers=1)
    assert 0.0 < t_short < t_long
    assert ex.estimate_time(model, cases=short, chunks=[], n_workers=1) == 0.0


def test_cli_max_time_is_one_line(capsys):
    from toolkit.cli import commands as cli

    status = cli.main(["sweep", "--amplitude", "0,0.18deg/s", "--rate", "0.3mdeg/s",
                       "--duration", "2s", "--window", "1s", "2s", "--workers", "1",
                       "--no-progress", "--max-time", "1ms"])
    err = capsys.readouterr().err.strip().splitlines()
    assert status == 2
    assert len(err) == 1 and err[0].startswith("dither sweep: error: --max-time: the "
                                               "sweep's 2 runs would take about")
