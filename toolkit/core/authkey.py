"""The user's cache key: what makes a cache record unforgeable by whoever can write the
cache folder.

Every record of the sweep cache and every entry of the report's cache carries an
HMAC-SHA256 of its payload under a random 32-byte key of the user (:func:`record_mac`).
A record is used only when its HMAC verifies (:func:`verify_mac`), so someone who can
write a cache folder but not the key cannot make a number of theirs be used: a record
they edit, even with its checksum recomputed, is refused and computed again.

The key lives outside every cache folder, in ``$XDG_CONFIG_HOME/dither-toolkit/cache.key``
(``~/.config/dither-toolkit/cache.key`` when ``XDG_CONFIG_HOME`` is not set), or in the
file named by ``DITHER_TOOLKIT_KEY_FILE`` (tests, or a key kept elsewhere). It is created
on first use, readable by its owner only (mode 0600, its folder 0700), atomically: two
processes creating it at once end up with the same key. Deleting it costs nothing but a
recomputation: every record written under the old key is then refused and rewritten.
"""

from __future__ import annotations

import hashlib
import hmac
import os
import secrets
import stat
import tempfile
from pathlib import Path

from toolkit.core.signature import keywords

__all__ = ["KEY_ENV", "KEY_BYTES", "CacheKeyError", "key_path", "load_key", "record_mac",
           "verify_mac"]

#: environment variable naming the key file (overrides the default place)
KEY_ENV = "DITHER_TOOLKIT_KEY_FILE"

#: length of the key, bytes
KEY_BYTES = 32

#: keys read in this process, by file (a key is read once, not at every record)
_KEYS: dict[str, bytes] = {}


class CacheKeyError(OSError):
    """The key file cannot be read or created, or does not hold a key: the caches are
    then neither read nor written (a warning says so), never fatal."""


@keywords
def key_path() -> Path:
    """The key file: ``$DITHER_TOOLKIT_KEY_FILE`` if set, else
    ``$XDG_CONFIG_HOME/dither-toolkit/cache.key`` (``~/.config/...`` by default).

    Returns
    -------
    pathlib.Path
        The file, read at each call from the environment.
    """
    explicit = os.environ.get(KEY_ENV)
    if explicit:
        return Path(explicit).expanduser()
    base = os.environ.get("XDG_CONFIG_HOME") or os.path.join(os.path.expanduser("~"),
                                                             ".config")
    return Path(base) / "dither-toolkit" / "cache.key"


def _read(path: Path) -> bytes:
    try:
        st = path.stat()
        if not stat.S_ISREG(st.st_mode):
            raise CacheKeyError(f"the key file {str(path)!r} is not a regular file")
        data = path.read_bytes()
    except CacheKeyError:
        raise
    except OSError as exc:
        raise CacheKeyError(f"the key file {str(path)!r} cannot be read "
                            f"({exc.strerror or exc})") from None
    if len(data) != KEY_BYTES:
        raise CacheKeyError(f"the key file {str(path)!r} does not hold a key "
                            f"({len(data)} bytes, {KEY_BYTES} expected)")
    return data


def _create(path: Path) -> None:
    """Write a new key beside ``path`` with mode 0600 and link it into place, so that a
    key created at the same time by another process is kept, never overwritten."""
    try:
        path.parent.mkdir(mode=0o700, parents=True, exist_ok=True)
        fd, tmp = tempfile.mkstemp(prefix=".cache.key.", dir=path.parent)  # mode 0600
    except OSError as exc:
        raise CacheKeyError(f"the key file {str(path)!r} cannot be created "
                            f"({exc.strerror or exc})") from None
    try:
        with os.fdopen(fd, "wb") as fh:
            fh.write(secrets.token_bytes(KEY_BYTES))
            fh.flush()
            os.fsync(fh.fileno())
        try:
            os.link(tmp, path)
        except FileExistsError:
            pass  # another process was first: its key is the one
    except OSError as exc:
        raise CacheKeyError(f"the key file {str(path)!r} cannot be created "
                            f"({exc.strerror or exc})") from None
    finally:
        try:
            os.unlink(tmp)
        except FileNotFoundError:
            pass


@keywords
def load_key() -> bytes:
    """The user's cache key, created on first use (see the module's notes).

    Returns
    -------
    bytes
        The 32-byte key.

    Raises
    ------
    CacheKeyError
        The key file cannot be read or created, or holds something else than a key.
    """
    path = key_path()
    name = str(path)
    if name not in _KEYS:
        if not os.path.lexists(path):
            _create(path)
        _KEYS[name] = _read(path)
    return _KEYS[name]


@keywords
def record_mac(payload: bytes, *, key: bytes | None = None) -> str:
    """HMAC-SHA256 of ``payload`` under the user's cache key, hex.

    Parameters
    ----------
    payload : bytes
        What the record vouches for (its key and its contents).
    key : bytes, optional
        The key (default: :func:`load_key`).

    Returns
    -------
    str
        64 hex digits.

    Raises
    ------
    CacheKeyError
        Without ``key``, when the user's key cannot be had.
    """
    secret = load_key() if key is None else key
    return hmac.new(secret, payload, hashlib.sha256).hexdigest()


@keywords
def verify_mac(payload: bytes, *, mac, key: bytes | None = None) -> bool:
    """Whether ``mac`` is the HMAC of ``payload`` under the key (compared in constant time).

    Parameters
    ----------
    payload : bytes
        The record's payload.
    mac : object
        The HMAC the record carries (anything that is not a string fails).
    key : bytes, optional
        The key (default: :func:`load_key`).

    Returns
    -------
    bool
        True only for the HMAC of exactly this payload under this key.

    Raises
    ------
    CacheKeyError
        Without ``key``, when the user's key cannot be had.
    """
    if not isinstance(mac, str):
        return False
    expected = record_mac(payload, key=key)
    return hmac.compare_digest(expected.encode(), mac.encode("utf-8", "replace"))
