"""Disk cache of expensive report computations, keyed by a hash of their inputs.

A simulation for the report is identified by everything that determines its result:
the plant matrices and signal names, the friction law, the inputs, the step and the
duration, and the code that computes it. :func:`fingerprint` turns such inputs into a
SHA-256 digest; :class:`Cache` stores a result under that digest and returns it on the
next build with the same inputs, so that an unchanged rebuild skips the simulations.
The code identity is the installed distribution's version plus a digest of the source
files of ``toolkit/``, ``theory/`` and ``reports/``, so editing the code invalidates
every entry, as a version number alone would not during development.

An entry holds data, never code: the result in the format of :mod:`reports.serial`
(JSON for the structure, raw bytes for the arrays, only the toolkit's result classes of
its registry rebuilt), never a pickle. Entries are written atomically (temporary file,
then rename). Each starts with a header line holding its full key and the HMAC-SHA256 of
key and payload under the user's cache key (:mod:`toolkit.core.authkey`, kept outside
the cache folder): an entry whose header, key or HMAC does not verify (an edited entry,
its checksum recomputed or not, or one written under another key), that is not a
readable regular file, or whose payload is not of the format, is reported once, as a
:class:`CacheEntryWarning` naming the file and the reason, and recomputed, never
trusted. A value the format cannot hold is computed on every build
(:attr:`Cache.unstorable`). Entries written by other code are deleted when a new one of
the same name is stored, so the cache does not grow with every edit.
"""

from __future__ import annotations

import dataclasses
import hashlib
import os
import warnings
from collections.abc import Callable
from pathlib import Path

import numpy as np

from reports import serial
from toolkit.core.authkey import CacheKeyError, load_key, record_mac, verify_mac
from toolkit.core.files import atomic_write
from toolkit.core.files import code_identity as _code_identity
from toolkit.studies.sweeps import CacheRecordWarning

__all__ = ["ROOT", "CacheEntryWarning", "code_identity", "fingerprint", "default_dir", "Cache"]

ROOT = Path(__file__).resolve().parent.parent

#: first word of every entry's header line (bump the number when the layout changes)
_SCHEMA = b"dither-report-cache/3"

#: file name suffix of the entries (``.pkl``: entries of the pickled format, pruned)
_SUFFIX = ".entry"


class CacheEntryWarning(CacheRecordWarning):
    """A report cache entry that was not used or could not be stored (file named); a
    :class:`toolkit.studies.sweeps.CacheRecordWarning`, so ``dither report`` shows it as the
    other commands show theirs."""


def code_identity() -> str:
    """Version of the toolkit plus a digest of the sources of ``toolkit/``, ``theory/`` and
    ``reports/`` (the last because cached markup is printed by reports' own code): the
    sweep cache's :func:`toolkit.core.files.code_identity`, with ``reports/`` added."""
    return _code_identity(packages=("toolkit", "theory", "reports"))


def _feed(h, obj, known=None) -> None:
    """Feed a canonical byte form of ``obj`` to the hash ``h``; an object of ``known``
    (a value the cache returned, by ``id``) is fed as the key it was stored under."""
    if known is not None:
        entry = known.get(id(obj))
        if entry is not None and entry[0] is obj:
            h.update(f"cached:{entry[1]};".encode())
            return
    if obj is None or isinstance(obj, bool | int | str):
        h.update(f"{type(obj).__name__}:{obj!r};".encode())
    elif isinstance(obj, float | np.floating):
        h.update(f"float:{float(obj).hex()};".encode())
    elif isinstance(obj, np.integer):
        h.update(f"int:{int(obj)};".encode())
    elif isinstance(obj, bytes):
        h.update(b"bytes:" + obj + b";")
    elif isinstance(obj, np.ndarray):
        arr = np.ascontiguousarray(obj)
        h.update(f"ndarray:{arr.dtype.str}:{arr.shape};".encode())
        h.update(arr.tobytes())
    elif isinstance(obj, list | tuple):
        h.update(f"{type(obj).__name__}[{len(obj)}];".encode())
        for item in obj:
            _feed(h, item, known)
    elif isinstance(obj, dict):
        h.update(f"dict[{len(obj)}];".encode())
        for key in sorted(obj, key=repr):
            _feed(h, key, known)
            _feed(h, obj[key], known)
    elif dataclasses.is_dataclass(obj) and not isinstance(obj, type):
        h.update(f"dataclass:{type(obj).__qualname__};".encode())
        for f in dataclasses.fields(obj):
            _feed(h, f.name, known)
            _feed(h, getattr(obj, f.name), known)
    elif _is_statespace(obj):
        h.update(b"StateSpace;")
        for m in (obj.A, obj.B, obj.C, obj.D):
            _feed(h, np.asarray(m, dtype=float))
        _feed(h, list(obj.input_labels))
        _feed(h, list(obj.output_labels))
        _feed(h, obj.dt)
    else:
        raise TypeError(f"cannot fingerprint an object of type {type(obj).__name__}; "
                        "pass its defining numbers instead")


def _is_statespace(obj) -> bool:
    return all(hasattr(obj, a) for a in ("A", "B", "C", "D", "input_labels", "output_labels"))


def fingerprint(*parts, known: dict | None = None) -> str:
    """SHA-256 hex digest of ``parts`` (numbers, strings, arrays, containers, dataclasses,
    ``control.StateSpace``) together with :func:`code_identity`.

    ``known`` (:attr:`Cache.derived`) names values the cache returned by the key they
    were stored under, which determines them (code and inputs): a figure of a long run
    is then keyed without hashing the run's arrays again.

    Raises
    ------
    TypeError
        For an object it cannot reduce to numbers, rather than hashing its ``repr``.
    """
    h = hashlib.sha256()
    _feed(h, code_identity())
    for part in parts:
        _feed(h, part, known)
    return h.hexdigest()


def default_dir() -> Path:
    """``reports/out/cache`` beside the report output."""
    return ROOT / "reports" / "out" / "cache"


class Cache:
    """Results on disk under ``root``, one authenticated data file per key.

    Parameters
    ----------
    root : path-like
        Folder of the entries (created when needed).
    enabled : bool
        ``False`` computes every time and stores nothing (``--no-cache``).

    Attributes
    ----------
    hits, misses : int
        Entries found and computed in this process.
    unstorable : list of str
        Names of values the format cannot hold (computed again on every build).
    derived : dict
        The values this cache returned (read or computed and stored), by ``id``, each
        with its key: ``fingerprint(..., known=cache.derived)`` names them by that key.
    """

    def __init__(self, root: str | os.PathLike | None = None, enabled: bool = True):
        self.root = Path(root) if root is not None else default_dir()
        self.enabled = enabled
        self.hits = 0
        self.misses = 0
        self.unstorable: list[str] = []
        self.derived: dict[int, tuple[object, str]] = {}
        self._key: bytes | None = None
        self._key_problem: str | None = None

    @staticmethod
    def _code_tag() -> str:
        return hashlib.sha256(code_identity().encode()).hexdigest()[:8]

    def path(self, name: str, key: str) -> Path:
        """``<name>-<code tag>-<key>.entry``: the code tag lets old entries be pruned."""
        return self.root / f"{name}-{self._code_tag()}-{key[:24]}{_SUFFIX}"

    def _prune(self, name: str) -> None:
        """Remove the entries of ``name`` written by other code, and those of the old
        pickled format: they can never hit."""
        keep = f"{name}-{self._code_tag()}-"
        for old in self.root.glob(f"{name}-*{_SUFFIX}"):
            if not old.name.startswith(keep):
                old.unlink(missing_ok=True)
        for old in self.root.glob(f"{name}-*.pkl"):
            old.unlink(missing_ok=True)

    @staticmethod
    def _signed(key: str, payload: bytes) -> bytes:
        """What the HMAC covers: the schema, the full key and the payload."""
        return _SCHEMA + b" " + key.encode() + b"\n" + payload

    def _auth_key(self) -> bytes | None:
        """The user's cache key; None, reported once, when it cannot be had."""
        if self._key is None and self._key_problem is None:
            try:
                self._key = load_key()
            except CacheKeyError as exc:
                self._key_problem = str(exc)
                warnings.warn(CacheEntryWarning(f"report cache {str(self.root)!r} not used: "
                                                f"{exc}; every result is computed"),
                              stacklevel=3)
        return self._key

    def _read(self, path: Path, key: str, secret: bytes):
        """(True, value) for a valid entry; (False, None) for none; (False, reason) for
        an entry that must not be used. The header line holds the schema, the full key
        and the HMAC of both with the payload under ``secret``; the payload is read
        (:func:`reports.serial.loads`, which builds data only) only when all verify."""
        try:
            if not path.exists():
                return False, None
            if not path.is_file():
                return False, "not a regular file"
            blob = path.read_bytes()
        except OSError as exc:
            return False, f"cannot be read ({exc.strerror or exc})"
        head, sep, payload = blob.partition(b"\n")
        fields = head.split(b" ")
        if not sep or len(fields) != 3 or fields[0] != _SCHEMA:
            return False, "not a cache entry of this format"
        if fields[1].decode("ascii", "replace") != key:
            return False, "holds another key"
        if not verify_mac(self._signed(key, payload), key=secret,
                          mac=fields[2].decode("ascii", "replace")):
            return False, ("not authenticated: its checksum, an HMAC under this user's "
                           "key, does not verify (edited, or written under another key)")
        try:
            return True, serial.loads(payload)
        except serial.NotLoadable as exc:  # written by other code (a class that moved)
            return False, f"cannot be read back ({exc})"

    def _store(self, name: str, key: str, path: Path, value, secret: bytes) -> bool:
        """Write ``value`` as the entry at ``path``; a value the format cannot hold is
        listed in :attr:`unstorable`, a file that cannot be written is reported. Returns
        whether the value is one of the format (stored or not)."""
        try:
            payload = serial.dumps(value)
        except serial.NotStorable:
            self.unstorable.append(name)  # computed each build; the result is still right
            return False
        mac = record_mac(self._signed(key, payload), key=secret)
        record = b" ".join((_SCHEMA, key.encode(), mac.encode()))
        try:
            self.root.mkdir(parents=True, exist_ok=True)
            self._prune(name)
            atomic_write(path, record + b"\n" + payload)
        except OSError as exc:
            warnings.warn(CacheEntryWarning(f"report cache entry {str(path)!r} could not be "
                                            f"written ({exc.strerror or exc}); not cached"),
                          stacklevel=3)
        return True

    def holds(self, name: str, parts: tuple) -> bool:
        """Whether an entry for ``(name, *parts)`` of this format and key is on disk, its
        header read only: what the build's time estimate counts as served (reading it,
        :meth:`get` still verifies its HMAC and refuses it when it does not verify).

        Parameters
        ----------
        name : str
            The kind of value.
        parts : tuple
            Its inputs (as given to :meth:`get`).

        Returns
        -------
        bool
            False when the cache is off, or the entry absent or of another key.
        """
        if not self.enabled:
            return False
        try:
            key = fingerprint(name, *parts)
            with open(self.path(name, key), "rb") as fh:
                head = fh.readline(4096).split(b" ")
        except (OSError, TypeError):
            return False
        return len(head) == 3 and head[0] == _SCHEMA and head[1] == key.encode()

    def get(self, name: str, parts: tuple, compute: Callable[[], object]):
        """Return the cached value for ``(name, *parts)``, computing and storing it if absent.

        An entry that fails its checks (see :meth:`_read`) is reported once as a
        :class:`CacheEntryWarning` naming the file, and recomputed; an entry that cannot
        be stored is reported too, and the computed value is returned all the same.
        Without the user's cache key (it cannot be read or created) nothing is read or
        stored, and that is reported once.
        """
        if not self.enabled or self._auth_key() is None:
            self.misses += 1
            return compute()
        return self.get_keyed(name, fingerprint(name, *parts), compute=compute)

    def get_keyed(self, name: str, key: str, *, compute: Callable[[], object]):
        """:meth:`get` for a key already computed (``fingerprint(name, *parts)``), so that
        a caller that needs the key first does not hash its inputs twice.

        Parameters
        ----------
        name : str
            The kind of value (the first part of its file name).
        key : str
            Its :func:`fingerprint`.
        compute : callable
            Computes the value when no valid entry holds it.

        Returns
        -------
        object
            The value.
        """
        secret = self._auth_key() if self.enabled else None
        if secret is None:
            self.misses += 1
            return compute()
        path = self.path(name, key)
        ok, value = self._read(path, key, secret)
        if ok:
            self.hits += 1
            self._derive(value, key)
            return value
        if value is not None:
            warnings.warn(CacheEntryWarning(f"report cache entry {str(path)!r} not used: "
                                            f"{value}; recomputed"), stacklevel=2)
        value = compute()
        self.misses += 1
        if self._store(name, key, path, value, secret):
            self._derive(value, key)
        return value

    def _derive(self, value, key: str) -> None:
        """Name ``value`` (and the items of a tuple of it) by ``key`` in :attr:`derived`."""
        self.derived[id(value)] = (value, key)
        if isinstance(value, tuple):
            for i, item in enumerate(value):
                if item is not None and not isinstance(item, bool | int | float | str):
                    self.derived[id(item)] = (item, f"{key}[{i}]")
