"""How long ``make test`` takes to give its answer: the fast suite (``-m "not slow"``, two
pytest-xdist workers, ``--dist loadgroup``, as the Makefile runs it), once, in a fresh
process, with the kernel cache as the machine has it.

- ``suite_s``: its wall time; ``suite_cpu_s``: the CPU time of it and its workers (user
  + system), which a loaded machine stretches less than the wall time;
  ``tests_passed``: how many tests passed (the run must pass);
- ``slowest_test_s`` and ``slowest_test``: the longest phase of one test (its call or
  its set-up, ``--durations``), ``tests_over_10_s``: how many exceed 10 s;
- ``loop_s``: ten million additions of the interpreter (``for i in range(10**7): s +=
  i``), timed before and after the suite (the median of five each): the speed of this
  machine in this run, which moved by a factor of 1.8 within an hour on these shared
  machines; ``suite_over_loop``: ``suite_s / loop_s``, the suite in units of it, to
  compare runs on machines of different speed.

Target: ``suite_s < 120`` (an absolute bound, as the suite's own answer time: read it
with ``loop_s`` and the load recorded beside it).
"""

from __future__ import annotations

import os
import re
import resource
import statistics
import subprocess
import sys
import time
from pathlib import Path

TARGETS = {"suite_s": ("<", 120.0)}

ROOT = Path(__file__).resolve().parents[1]

_LOOP = """
import time
t = time.perf_counter()
s = 0
for i in range(10_000_000):
    s += i
print(time.perf_counter() - t)
"""


def _loop_s() -> float:
    """Median of five fresh processes' timing of the loop, s."""
    runs = [float(subprocess.run([sys.executable, "-c", _LOOP], capture_output=True,
                                 text=True, check=True).stdout) for _ in range(5)]
    return statistics.median(runs)


def _durations(text: str) -> list[tuple[float, str]]:
    """The ``--durations`` lines of pytest's report: (seconds, "phase test id")."""
    out = []
    for line in text.splitlines():
        m = re.match(r"^([\d.]+)s (call|setup|teardown)\s+(\S.*)$", line)
        if m:
            out.append((float(m.group(1)), f"{m.group(2)} {m.group(3)}"))
    return out


def run() -> dict:
    figures: dict = {"load_average_1min_at_start": round(os.getloadavg()[0], 2)}
    loop_before = _loop_s()
    env = {k: v for k, v in os.environ.items() if k != "PYTHONDONTWRITEBYTECODE"}
    env["PYTHONPATH"] = str(ROOT)
    cmd = [sys.executable, "-m", "pytest", "-q", "-n", "2", "--dist", "loadgroup", "-m",
           "not slow", "--durations=20", "tests"]
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    t0 = time.perf_counter()
    out = subprocess.run(cmd, cwd=ROOT, env=env, capture_output=True, text=True,
                         check=False)
    wall = time.perf_counter() - t0
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    if out.returncode != 0:
        raise RuntimeError(f"the suite failed (exit {out.returncode}): {out.stdout[-800:]}")
    passed = re.search(r"(\d+) passed", out.stdout)
    durations = _durations(out.stdout)
    slowest = max(durations, default=(0.0, ""))
    loop_after = _loop_s()
    loop = statistics.mean([loop_before, loop_after])
    figures.update(
        suite_s=round(wall, 1),
        suite_cpu_s=round((after.ru_utime - before.ru_utime)
                          + (after.ru_stime - before.ru_stime), 1),
        tests_passed=int(passed.group(1)) if passed else 0,
        slowest_test_s=slowest[0], slowest_test=slowest[1],
        tests_over_10_s=sum(1 for s, _ in durations if s > 10.0),
        loop_s=round(loop, 3), loop_before_s=round(loop_before, 3),
        loop_after_s=round(loop_after, 3),
        suite_over_loop=round(wall / loop, 1))
    figures["load_average_1min_at_end"] = round(os.getloadavg()[0], 2)
    for k, v in figures.items():
        print(f"  {k}: {v}")
    return figures
