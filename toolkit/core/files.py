"""Files the toolkit writes and the identity of the code that wrote them.

:func:`atomic_write` is how every result file (CSV tables, sweep cache records, the
report's cache entries, benchmark records) reaches the disk, so that a reader never sees
a half-written file; :func:`code_identity` is what the sweep's and the report's caches
put in their keys, so that a record written by other code is never reused.
"""

from __future__ import annotations

import functools
import hashlib
import os
import tempfile
from pathlib import Path

from toolkit.core.signature import keywords

__all__ = ["ROOT", "atomic_write", "code_identity"]

#: The checkout (or installation) holding the packages ``toolkit``, ``theory``, ...
ROOT = Path(__file__).resolve().parents[2]


def _umask() -> int:
    mask = os.umask(0o022)
    os.umask(mask)
    return mask


@keywords
def atomic_write(path: Path, text: str | bytes) -> None:
    """Write ``text`` to ``path`` through a temporary file in the same folder and
    ``os.replace``, so that a reader never sees a half-written file. The file gets the
    usual permissions (0666 less the umask), not the temporary file's 0600; on any
    failure the temporary file is removed and the old file, if any, is left as it was.

    Parameters
    ----------
    path : path-like
        The file written.
    text : str or bytes
        Its new contents.
    """
    path = Path(path)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
    try:
        with os.fdopen(fd, "wb" if isinstance(text, bytes) else "w") as fh:
            fh.write(text)
        os.chmod(tmp, 0o666 & ~_umask())
        os.replace(tmp, path)
    except BaseException:
        try:
            os.unlink(tmp)
        except FileNotFoundError:
            pass
        raise


@functools.lru_cache(maxsize=8)
@keywords
def code_identity(*, packages: tuple[str, ...] = ("toolkit", "theory")) -> str:
    """The installed distribution's version plus a digest of every Python source of
    ``packages`` (folders beside ``toolkit``), e.g. ``"0.1.0+3f2a9c0d1e4b5a67"``.

    Any edit to those sources changes it, as a version number alone would not during
    development; a file added or removed changes it too.

    Parameters
    ----------
    packages : tuple of str
        The packages digested.
    """
    try:
        # lazy: importlib.metadata scans the installed distributions, which only a digest needs
        from importlib.metadata import version

        ver = version("dither-toolkit")
    except Exception:  # not installed: the source digest still identifies the code
        ver = "unknown"
    h = hashlib.sha256()
    for pkg in packages:
        for path in sorted((ROOT / pkg).rglob("*.py")):
            h.update(str(path.relative_to(ROOT)).encode())
            h.update(path.read_bytes())
    return f"{ver}+{h.hexdigest()[:16]}"
