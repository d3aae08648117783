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

from toolkit import _validate as check
from toolkit._validate import ParameterError

__all__ = ["MAX_CASES", "ResourceLimitError", "available_memory", "memory_limit",
           "check_memory", "check_cases", "format_bytes", "parse_bytes"]

#: default largest number of simulation runs of one sweep or Monte Carlo study
MAX_CASES = 100_000

_UNITS = {"B": 1, "kB": 10**3, "MB": 10**6, "GB": 10**9, "TB": 10**12, "KiB": 2**10,
          "MiB": 2**20, "GiB": 2**30, "TiB": 2**40}


class ResourceLimitError(ParameterError):
    """A command that would exceed a resource limit, refused before it starts.

    ``.parameter`` names what sets the size (``"duration"``, ``"n"``, ``"grid"``); the
    message gives the figure, the limit and how to raise it.
    """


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


def check_cases(n: float, max_cases: int | None, what: str, parameter: str) -> int:
    """Refuse more than ``max_cases`` (default :data:`MAX_CASES`) simulation runs."""
    limit = MAX_CASES if max_cases is None else max_cases
    limit = check.integer("max_cases", limit, 1)
    if n > limit:
        raise ResourceLimitError(
            parameter, f"{what} has {n:.4g} simulation runs, more than max_cases = {limit} "
                       f"(--max-cases); raise it to run them all")
    return limit
