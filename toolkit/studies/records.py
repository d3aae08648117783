"""The sweep's cache records: one small JSON file per finished case.

Each record carries its full key, its case and a SHA-256 of both with the statistics;
a record that fails any check (unreadable, not JSON, another key or case, a wrong
checksum, a statistic that is not finite or out of range) is not used
(:func:`read_cache_record` says why), and the case is computed again.
"""

from __future__ import annotations

import hashlib
import json
import math
import time
import warnings
from pathlib import Path

from toolkit.core.files import atomic_write
from toolkit.core.signature import keywords
from toolkit.errors import CacheRecordWarning
from toolkit.studies.cases import CACHE_VERSION, STATISTICS

__all__ = ["CACHE_SCHEMA", "payload_digest", "cache_record", "read_cache_record",
           "write_record"]

#: what every sweep cache record declares itself to be
CACHE_SCHEMA = "dither-toolkit sweep case"


@keywords
def payload_digest(key: str, *, case: dict, stats: dict) -> str:
    """SHA-256 of the canonical JSON of a record's payload (its key, case and statistics).

    Parameters
    ----------
    key : str
        The case's cache key (:func:`toolkit.studies.cases.case_key`).
    case : dict
        The completed case.
    stats : dict
        Its statistics.

    See Also
    --------
    cache_record, read_cache_record
    """
    text = json.dumps({"key": key, "case": case, "stats": stats}, sort_keys=True,
                      allow_nan=False)
    return hashlib.sha256(text.encode()).hexdigest()


@keywords
def cache_record(key: str, *, case: dict, stats: dict) -> str:
    """The JSON text of the cache record of a finished case: the schema and version, the
    full key, the full case, the statistics and the SHA-256 of key, case and statistics
    (:func:`read_cache_record` checks all of them).

    Parameters
    ----------
    key : str
        The case's cache key.
    case : dict
        The completed case.
    stats : dict
        Its statistics (:data:`~toolkit.studies.cases.STATISTICS`).

    See Also
    --------
    read_cache_record, write_record
    """
    return json.dumps({"schema": CACHE_SCHEMA, "v": CACHE_VERSION, "key": key, "case": case,
                       "stats": stats, "sha256": payload_digest(key, case=case, stats=stats),
                       "written": time.time()}, allow_nan=False)


@keywords
def read_cache_record(path: Path, *, key: str, case: dict) -> tuple[dict | None, str | None]:
    """Read and validate the cache record of ``case`` (cache key ``key``) at ``path``.

    Parameters
    ----------
    path : path
        The record's file.
    key : str
        The case's cache key.
    case : dict
        The completed case.

    Returns
    -------
    (stats, reason)
        ``(stats, None)`` for a record that passes every check; ``(None, None)`` when
        there is no record; ``(None, reason)`` for a record that must not be used: not
        a regular readable file, not UTF-8 JSON, another schema or version, another key
        or case, a checksum that does not match the payload, or statistics that are
        missing, not finite or out of their range (negative, a fraction above 1).

    See Also
    --------
    cache_record
    """
    path = Path(path)
    try:
        if not path.exists():
            return None, None
        if not path.is_file():
            return None, "not a regular file"
        data = json.loads(path.read_bytes().decode("utf-8"))
    except PermissionError:
        return None, "cannot be read (permission denied)"
    except OSError as exc:
        return None, f"cannot be read ({exc.strerror or exc})"
    except (UnicodeDecodeError, json.JSONDecodeError, RecursionError):
        return None, "not a JSON record"
    if not isinstance(data, dict):
        return None, f"not a JSON object (got {type(data).__name__})"
    if data.get("schema") != CACHE_SCHEMA or data.get("v") != CACHE_VERSION:
        return None, "of another schema or version"
    if data.get("key") != key:
        return None, "holds another key"
    if data.get("case") != case:
        return None, "holds another case"
    st = data.get("stats")
    if not isinstance(st, dict) or set(st) != set(STATISTICS):
        return None, "statistics missing or incomplete"
    for k in STATISTICS:
        v = st[k]
        if isinstance(v, bool) or not isinstance(v, int | float) or not math.isfinite(v):
            return None, f"statistic {k} is not a finite number (got {v!r})"
        if v < 0 or (k == "stuck_fraction" and v > 1):
            return None, f"statistic {k} is out of range (got {v!r})"
    try:
        digest = payload_digest(key, case=case, stats=st)
    except (TypeError, ValueError):
        return None, "payload cannot be checked"
    if data.get("sha256") != digest:
        return None, "checksum does not match its contents"
    return {k: float(st[k]) for k in STATISTICS}, None


@keywords
def write_record(path: Path, *, key: str, case: dict, stats: dict) -> None:
    """Store a finished case atomically; a failure to store is reported (a
    :class:`~toolkit.errors.CacheRecordWarning`), never fatal.

    Parameters
    ----------
    path : path
        The record's file.
    key : str
        The case's cache key.
    case : dict
        The completed case.
    stats : dict
        Its statistics.

    See Also
    --------
    cache_record
    """
    try:
        atomic_write(path, cache_record(key, case=case, stats=stats))
    except (OSError, ValueError) as exc:
        reason = exc.strerror if isinstance(exc, OSError) and exc.strerror else str(exc)
        warnings.warn(CacheRecordWarning(f"cache record {str(path)!r} could not be "
                                         f"written ({reason}); the case is not cached"),
                      stacklevel=4)
