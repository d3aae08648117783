"""The sweep's cache records: one small JSON file per finished case.

Each record carries its full key, its case and an HMAC-SHA256 of both with the
statistics under the user's cache key (:mod:`toolkit.core.authkey`, kept outside every
cache folder); a record that fails any check (unreadable, not JSON, another key or case,
an HMAC that does not verify, a statistic that is not finite or out of range) is not used
(:func:`read_cache_record` says why), and the case is computed again. Whoever can write
the cache folder but not the key can delete records, not make a number of theirs be used.
"""

from __future__ import annotations

import json
import math
import time
import warnings
from pathlib import Path

from toolkit.core.authkey import CacheKeyError, record_mac, verify_mac
from toolkit.core.files import atomic_write
from toolkit.core.signature import keywords
from toolkit.errors import CacheRecordWarning
from toolkit.studies.cases import CACHE_VERSION, STATISTICS

__all__ = ["CACHE_SCHEMA", "payload_digest", "cache_record", "read_cache_record",
           "write_record"]

#: what every sweep cache record declares itself to be
CACHE_SCHEMA = "dither-toolkit sweep case"


def _payload(key: str, case: dict, stats: dict) -> bytes:
    """The canonical JSON of a record's payload, tagged with the schema and version."""
    text = json.dumps({"schema": CACHE_SCHEMA, "v": CACHE_VERSION, "key": key, "case": case,
                       "stats": stats}, sort_keys=True, allow_nan=False)
    return text.encode()


@keywords
def payload_digest(key: str, *, case: dict, stats: dict) -> str:
    """HMAC-SHA256, under the user's cache key (:func:`toolkit.core.authkey.load_key`), of
    the canonical JSON of a record's payload (its schema and version, key, case and
    statistics): what a record must carry to be used. Without the key it cannot be
    recomputed, so an edited record is refused whatever checksum it carries.

    Parameters
    ----------
    key : str
        The case's cache key (:func:`toolkit.studies.cases.case_key`).
    case : dict
        The completed case.
    stats : dict
        Its statistics.

    Raises
    ------
    toolkit.core.authkey.CacheKeyError
        When the key cannot be read or created.

    See Also
    --------
    cache_record, read_cache_record
    """
    return record_mac(_payload(key, case, stats))


@keywords
def cache_record(key: str, *, case: dict, stats: dict) -> str:
    """The JSON text of the cache record of a finished case: the schema and version, the
    full key, the full case, the statistics and the HMAC of them all under the user's key
    (:func:`payload_digest`; :func:`read_cache_record` checks all of them).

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
                       "stats": stats, "hmac": payload_digest(key, case=case, stats=stats),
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
        or case, an HMAC that does not verify under the user's key (an edited record,
        or one written under another key), or statistics that are missing, not finite or
        out of their range (negative, a fraction above 1).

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
        genuine = verify_mac(_payload(key, case, st), mac=data.get("hmac"))
    except CacheKeyError as exc:
        return None, f"cannot be authenticated ({exc})"
    except (TypeError, ValueError):
        return None, "payload cannot be checked"
    if not genuine:
        return None, ("not authenticated: its checksum, an HMAC under this user's key, "
                      "does not verify (edited, or written under another key)")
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
