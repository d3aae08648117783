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
  on this project's test machine; longer runs or finer steps take proportionally more.
"""

from __future__ import annotations

import math
import os
import re

from toolkit.core import checks as check
from toolkit.core.checks import ParameterError
from toolkit.errors import ResourceLimitError  # noqa: F401 (re-exported)

__all__ = ["MAX_CASES", "ResourceLimitError", "available_memory", "memory_limit",
           "check_memory", "check_cases", "format_bytes", "parse_bytes", "analysis_memory",
           "check_model_memory"]

#: default largest number of simulation runs of one sweep or Monte Carlo study
MAX_CASES = 100_000

_UNITS = {"B": 1, "kB": 10**3, "MB": 10**6, "GB": 10**9, "TB": 10**12, "KiB": 2**10,
          "MiB": 2**20, "GiB": 2**30, "TiB": 2**40}


def available_memory() -> int:
    """Memory available to a new allocation now, bytes (``MemAvailable`` on Linux)."""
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


def memory_limit(max_memory: float | None = None) -> float:
    """The memory a command may plan to use, bytes: ``max_memory`` if given (> 0), else
    half of :func:`available_memory`."""
    if max_memory is None:
        return 0.5 * available_memory()
    if isinstance(max_memory, bool) or not isinstance(max_memory, int | float) or \
            not max_memory > 0 or not math.isfinite(max_memory):
        raise ParameterError("max_memory", f"max_memory must be a finite number of bytes "
                                           f"> 0, got {max_memory!r}")
    return float(max_memory)


def format_bytes(n: float) -> str:
    """``1.5 GiB`` and the like (binary prefixes)."""
    for unit in ("TiB", "GiB", "MiB", "KiB"):
        if n >= _UNITS[unit]:
            return f"{n / _UNITS[unit]:.3g} {unit}"
    return f"{n:.0f} B"


def parse_bytes(text: str) -> float:
    """``"4GiB"``, ``"500 MB"``, ``"1e9"`` (bytes) -> bytes; ValueError otherwise."""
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


def check_memory(needed: float, max_memory: float | None, what: str,
                 parameter: str) -> None:
    """Refuse ``needed`` bytes above :func:`memory_limit`, naming ``what`` needs them."""
    limit = memory_limit(max_memory)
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


def analysis_memory(n_states: int, samples: int = 0) -> float:
    """Bytes a linear analysis (``select_dither``, ``predict_limit_cycle`` with
    ``samples`` orbit samples) of a model of ``n_states`` states plans to hold at its
    peak: the constants above."""
    n = float(n_states)
    return (ANALYSIS_BASE_BYTES + ANALYSIS_MATRICES * 8.0 * n * n
            + ORBIT_BYTES_PER_SAMPLE_STATE * float(samples) * n)


def model_states(path) -> int | None:
    """States of the model an axis file describes, counted from its parameters without
    building the model; None for a file the loader refuses (it says why when the model
    is built)."""
    from toolkit.models import axisfile, telescope

    try:
        _, params, _ = axisfile.load(path)
    except (ParameterError, OSError):
        return None
    return len(telescope.state_names(len(params["mode_frequency"].value)))


def check_model_memory(path, max_memory: float | None, samples: int, what: str,
                       extra: float = 0.0) -> None:
    """Refuse, before the model of the axis file ``path`` is built, an analysis whose
    :func:`analysis_memory` (plus ``extra`` bytes) exceeds :func:`memory_limit`;
    ``.parameter`` is ``"config"`` (a model with that many structural modes)."""
    n = model_states(path)
    if n is None:
        return
    check_memory(analysis_memory(n, samples) + extra, max_memory,
                 f"{what} of a model of {n} states (its mode_frequency list)", "config")


def check_cases(n: float, max_cases: int | None, what: str, parameter: str) -> int:
    """Refuse more than ``max_cases`` (default :data:`MAX_CASES`) simulation runs."""
    limit = MAX_CASES if max_cases is None else max_cases
    limit = check.integer("max_cases", limit, 1)
    if n > limit:
        raise ResourceLimitError(
            parameter, f"{what} has {n:.4g} simulation runs, more than max_cases = {limit} "
                       f"(--max-cases); raise it to run them all")
    return limit
