"""Resource limits checked before any work: memory of a run and number of cases.

A command that would need more memory than the machine can give, or more cases than a
study can finish, is refused up front with the figure, instead of running into a
``MemoryError`` (or the kernel's out-of-memory killer) after minutes, or printing
nothing for hours. The limits can be raised where the user knows better
(``max_memory=``, ``max_cases=``; ``--max-memory`` and ``--max-cases`` on the command
line).

Limits (assumed, not measured):

- memory: by default half of the memory the machine has available now
  (``MemAvailable`` of ``/proc/meminfo`` on Linux, else physical memory); the other
  half is left to the rest of the machine and to what the estimate leaves out (the
  Python objects around the arrays, a few MiB);
- cases: :data:`MAX_CASES` = 100 000 simulation runs per sweep: about 11 minutes on
  two cores for 40-second runs of the GBT-like model at 1 ms, which took 13 ms each
  on this project's test machine; longer runs or finer steps take proportionally more;
- local worker processes: :func:`max_workers`, :data:`WORKERS_PER_CPU` = 4 per CPU of
  the machine (a fixed bound: more processes than that only share the same CPUs, each
  with its own copy of the libraries).

The check of an axis file's model before it is built is
:func:`toolkit.models.size.check_model_memory`.
"""

from __future__ import annotations

import math
import os
import re

from toolkit.core.signature import keywords
from toolkit.errors import (
    ParameterError,
    ResourceLimitError,  # noqa: F401 (re-exported)
)

__all__ = ["MAX_CASES", "ResourceLimitError", "available_memory", "memory_limit",
           "check_memory", "check_cases", "check_time", "format_bytes", "format_seconds",
           "parse_bytes", "analysis_memory",
           "ORBIT_BYTES_PER_SAMPLE_STATE", "ANALYSIS_MATRICES", "ANALYSIS_BASE_BYTES",
           "WORKERS_PER_CPU", "max_workers", "check_workers"]

#: default largest number of simulation runs of one sweep or Monte Carlo study
MAX_CASES = 100_000

_UNITS = {"B": 1, "kB": 10**3, "MB": 10**6, "GB": 10**9, "TB": 10**12, "KiB": 2**10,
          "MiB": 2**20, "GiB": 2**30, "TiB": 2**40}


@keywords
def available_memory() -> int:
    """Memory available to a new allocation now, bytes (``MemAvailable`` on Linux).

    See Also
    --------
    memory_limit : the part of it a command may plan to use.
    """
    try:
        with open("/proc/meminfo") as fh:
            for line in fh:
                if line.startswith("MemAvailable:"):
                    return int(line.split()[1]) * 1024
    except (OSError, ValueError, IndexError):
        pass
    try:
        return int(os.sysconf("SC_PAGE_SIZE") * os.sysconf("SC_PHYS_PAGES"))
    except (ValueError, OSError, AttributeError):
        return 8 * 2**30  # unknown: assume a small workstation


@keywords
def memory_limit(*, max_memory: float | None = None) -> float:
    """The memory a command may plan to use, bytes: ``max_memory`` if given (> 0), else
    half of :func:`available_memory`.

    Parameters
    ----------
    max_memory : float or None
        The limit the user gave, bytes (None: none given).

    See Also
    --------
    check_memory : refuses a plan above the limit.
    """
    if max_memory is None:
        return 0.5 * available_memory()
    if isinstance(max_memory, bool) or not isinstance(max_memory, int | float) or \
            not max_memory > 0 or not math.isfinite(max_memory):
        raise ParameterError("max_memory", f"max_memory must be a finite number of bytes "
                                           f"> 0, got {max_memory!r}")
    return float(max_memory)


@keywords
def format_bytes(n: float) -> str:
    """``1.5 GiB`` and the like (binary prefixes).

    Parameters
    ----------
    n : float
        A number of bytes.

    See Also
    --------
    parse_bytes : the way back.
    """
    for unit in ("TiB", "GiB", "MiB", "KiB"):
        if n >= _UNITS[unit]:
            return f"{n / _UNITS[unit]:.3g} {unit}"
    return f"{n:.0f} B"


@keywords
def format_seconds(t: float) -> str:
    """``0.4 s``, ``35 s``, ``4.2 min``, ``1.5 h``: a duration as a person reads it.

    Parameters
    ----------
    t : float
        A duration, s.
    """
    if t >= 5400.0:
        return f"{t / 3600.0:.2g} h"
    if t >= 90.0:
        return f"{t / 60.0:.2g} min"
    return f"{t:.2g} s" if t < 10.0 else f"{t:.0f} s"


@keywords
def check_time(estimate: float, *, max_time: float | None, what: str,
               parameter: str = "max_time") -> None:
    """Refuse work whose estimated wall time exceeds ``max_time``, before it starts.

    Parameters
    ----------
    estimate : float
        The estimated wall time, s.
    max_time : float or None
        The bound the user gave, s (None: no bound).
    what : str
        What would take that long, for the message (``"the sweep's 24 runs"``).
    parameter : str
        The parameter the error names.

    Raises
    ------
    toolkit.errors.ResourceLimitError
        When ``estimate`` exceeds ``max_time``.
    """
    if max_time is not None and estimate > max_time:
        raise ResourceLimitError(
            parameter, f"{what} would take about {format_seconds(estimate)}, more than "
                       f"max_time (--max-time) {format_seconds(max_time)}; run fewer cases, "
                       f"shorten them or raise max_time")


@keywords
def parse_bytes(text: str) -> float:
    """``"4GiB"``, ``"500 MB"``, ``"1e9"`` (bytes) -> bytes; ValueError otherwise.

    Parameters
    ----------
    text : str
        A number with a unit (B, kB, MB, GB, TB, KiB, MiB, GiB, TiB), or bytes alone.

    See Also
    --------
    format_bytes : the way back.
    """
    m = re.fullmatch(r"\s*([0-9.eE+-]+)\s*([A-Za-z]*)\s*", str(text))
    unit = m.group(2) if m else ""
    if not m or (unit and unit not in _UNITS):
        raise ParameterError(
            "text", f"a size is a number and a unit ({', '.join(_UNITS)}), got "
                    f"{text!r}")
    try:
        value = float(m.group(1)) * _UNITS.get(unit, 1)
    except ValueError:
        raise ParameterError(
            "text", f"a size is a number and a unit, got {text!r}") from None
    if not (math.isfinite(value) and value > 0):
        raise ParameterError(
            "text", f"a size must be finite and > 0, got {text!r}")
    return value


@keywords
def check_memory(needed: float, *, max_memory: float | None, what: str,
                 parameter: str) -> None:
    """Refuse ``needed`` bytes above :func:`memory_limit`, naming ``what`` needs them.

    Parameters
    ----------
    needed : float
        The bytes planned.
    max_memory : float or None
        The limit the user gave, bytes (None: half of the memory available now).
    what : str
        What needs the memory, for the message (``"a run of 40 s"``).
    parameter : str
        The parameter the error names (``ResourceLimitError.parameter``).

    Raises
    ------
    toolkit.errors.ResourceLimitError
        When ``needed`` exceeds the limit.

    See Also
    --------
    memory_limit, analysis_memory, check_cases
    toolkit.models.size.check_model_memory : the check of an axis file's model.
    """
    limit = memory_limit(max_memory=max_memory)
    if needed > limit:
        source = ("the max_memory given" if max_memory is not None else
                  "half of the memory available now")
        raise ResourceLimitError(
            parameter, f"{what} needs {format_bytes(needed)} of memory, more than the limit "
                       f"of {format_bytes(limit)} ({source}); shorten it or raise "
                       f"max_memory (--max-memory)")


#: bytes per orbit sample and state of the exact limit-cycle predictor (the sampled orbit,
#: its outputs and the work arrays of the sampling): 3.5 float64 values; measured with
#: tracemalloc on toolkit.models.examples.gbt_with_modes at 64, 128 and 256 states, 40 000
#: samples (3.37, 3.33 and 3.40 x 8 bytes), rounded up
ORBIT_BYTES_PER_SAMPLE_STATE = 3.5 * 8

#: float64 n x n matrices the linear analyses hold at once, n the number of states
#: (assumed: the matrix, its eigenvectors, a complex Schur form with its vectors, the
#: exponential of the augmented matrix with scipy's work arrays; negligible next to the
#: orbit below some 10 000 states, so not measurable on the models above)
ANALYSIS_MATRICES = 20

#: fixed part of a design or prediction: the frequency and amplitude grids and the
#: libraries' buffers; measured 19-38 MiB for the GBT-like model and 64-256 states
ANALYSIS_BASE_BYTES = 40 * 2**20


@keywords
def analysis_memory(n_states: int, *, samples: int = 0) -> float:
    """Bytes a linear analysis (``select_dither``, ``predict_limit_cycle`` with
    ``samples`` orbit samples) of a model of ``n_states`` states plans to hold at its
    peak: the constants above.

    Parameters
    ----------
    n_states : int
        States of the model.
    samples : int
        Orbit samples of the exact limit-cycle predictor (0: none, a describing-function
        analysis or a design).

    See Also
    --------
    check_memory : refuses the figure above the limit.
    """
    n = float(n_states)
    return (ANALYSIS_BASE_BYTES + ANALYSIS_MATRICES * 8.0 * n * n
            + ORBIT_BYTES_PER_SAMPLE_STATE * float(samples) * n)


@keywords
def check_cases(n: float, *, max_cases: int | None, what: str, parameter: str) -> int:
    """Refuse more than ``max_cases`` (default :data:`MAX_CASES`) simulation runs.

    Parameters
    ----------
    n : float
        Number of simulation runs planned.
    max_cases : int or None
        The limit the user gave (None: :data:`MAX_CASES`).
    what : str
        What the runs are, for the message (``"the grid"``).
    parameter : str
        The parameter the error names (``ResourceLimitError.parameter``).

    Returns
    -------
    int
        The limit applied.

    Raises
    ------
    toolkit.errors.ResourceLimitError
        When ``n`` exceeds the limit.

    See Also
    --------
    check_memory : the same check for memory.
    """
    limit = MAX_CASES if max_cases is None else max_cases
    from toolkit.core import checks as check  # lazy: numpy only when a count is checked

    limit = check.integer("max_cases", limit, minimum=1)
    if n > limit:
        raise ResourceLimitError(
            parameter, f"{what} has {n:.4g} simulation runs, more than max_cases = {limit} "
                       f"(--max-cases); raise it to run them all")
    return limit


#: local worker processes a sweep may start per CPU of the machine
WORKERS_PER_CPU = 4


@keywords
def max_workers() -> int:
    """The most local worker processes of a sweep: :data:`WORKERS_PER_CPU` times the CPUs
    of the machine (``os.cpu_count()``; one when unknown).

    See Also
    --------
    check_workers : refuses more.
    """
    return WORKERS_PER_CPU * (os.cpu_count() or 1)


@keywords
def check_workers(workers, *, parameter: str = "workers") -> int:
    """``workers`` as an integer in 1 .. :func:`max_workers`.

    Parameters
    ----------
    workers : int
        The local worker processes asked for.
    parameter : str
        The parameter the error names.

    Raises
    ------
    ParameterError
        On a non-integer, one below 1, or one above the limit (named in the message).

    See Also
    --------
    max_workers : the limit.
    """
    from toolkit.core import checks as check  # lazy: numpy only when a count is checked

    workers = check.integer(parameter, workers, minimum=1)
    limit = max_workers()
    if workers > limit:
        raise ParameterError(
            parameter, f"{parameter} must be <= {limit} (the limit of local worker "
                       f"processes: {WORKERS_PER_CPU} per CPU, {os.cpu_count() or 1} CPUs), "
                       f"got {workers}")
    return workers
