"""Files the toolkit writes and the identity of the code that wrote them.

:func:`atomic_write` is how every result file (CSV tables, sweep cache records, the
report's cache entries, benchmark records) reaches the disk, so that a reader never sees
a half-written file; :func:`code_identity` is what the sweep's and the report's caches
put in their keys, so that a record written by other code is never reused.

:func:`check_output_path` is the guard every writer of a file the user names (``--out``,
``--plot``, the report's folder, :func:`toolkit.calibration.writer.write_axis_file`)
applies first: nothing of the user's is written inside the distribution's own packages
(:data:`PACKAGE_DIRS`), whose model files the default commands read.
"""

from __future__ import annotations

import errno
import functools
import os
from pathlib import Path

from toolkit.core.signature import keywords
from toolkit.errors import ParameterError, WriteError

__all__ = ["ROOT", "PACKAGE_DIRS", "OUTPUT_DIRS", "atomic_write", "check_output_path",
           "code_identity"]

#: The checkout (or installation) holding the packages ``toolkit``, ``theory``, ...
ROOT = Path(__file__).resolve().parents[2]

#: The distribution's packages: the folders ``toolkit``, ``theory`` and ``reports`` beside
#: each other under :data:`ROOT` that hold an ``__init__.py`` (found on disk, so that the
#: toolkit protects the report's package without importing it). No output goes inside one.
PACKAGE_DIRS = tuple(ROOT / name for name in ("toolkit", "theory", "reports")
                     if (ROOT / name / "__init__.py").is_file())

#: Folders inside a package that exist for output: the report's default output folder
#: ``reports/out`` (its PDF and cache), which the checks of :func:`check_output_path` allow.
OUTPUT_DIRS = (ROOT / "reports" / "out",)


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

    Raises
    ------
    toolkit.errors.WriteError
        The file could not be written (the system's reason in the message; an
        ``OSError``).
    """
    path = Path(path)
    try:
        special = path.exists() and not path.is_file() and not path.is_dir()
    except (OSError, ValueError) as exc:  # a name too long, a NUL byte, a symlink loop
        raise WriteError(path, exc if isinstance(exc, OSError) else OSError(
            errno.EINVAL, str(exc))) from None
    if special:  # a device, a FIFO or a socket: os.replace would put a file in its place
        raise WriteError(path, OSError(errno.EEXIST, "it exists and is not a regular file "
                                                     "(a device, a FIFO or a socket is never "
                                                     "replaced)"))
    try:
        import tempfile  # lazy: the command line's start does not need it

        fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
    except (OSError, ValueError) as exc:  # a folder that takes no files (/proc), ...
        if not isinstance(exc, OSError):
            exc = OSError(errno.EINVAL, str(exc))
        elif exc.errno == errno.ENOENT and path.parent.is_dir():
            exc = OSError(exc.errno, f"the folder {str(path.parent)!r} takes no new files")
        raise WriteError(path, exc) from None
    try:
        with os.fdopen(fd, "wb" if isinstance(text, bytes) else "w") as fh:
            fh.write(text)
        os.chmod(tmp, 0o666 & ~_umask())
        os.replace(tmp, path)
    except BaseException as exc:
        try:
            os.unlink(tmp)
        except OSError:
            pass
        if isinstance(exc, OSError) and not isinstance(exc, WriteError):
            raise WriteError(path, exc) from None  # a full disk, a quota, ...
        raise


def _inside(path: Path, folder: Path) -> bool:
    return path == folder or folder in path.parents


@keywords
def check_output_path(path, *, parameter: str, protected=(), allowed=()) -> Path:
    """Refuse an output path inside the distribution's own packages.

    The path is resolved as the write would see it: relative to the working directory,
    through every symbolic link (of its folders and of the file itself), ``..`` removed.
    It is refused when it is, or lies inside, one of :data:`PACKAGE_DIRS` or
    ``protected``, unless it lies inside one of :data:`OUTPUT_DIRS` or ``allowed``.
    A path that names a folder to write into (the report's ``--out``) is checked the
    same way.

    Parameters
    ----------
    path : path-like
        The file (or folder) to be written; it need not exist.
    parameter : str
        What named it (``"--out"``, ``"out"``): the error's parameter and the head of
        its message.
    protected : iterable of path-like
        More folders to refuse.
    allowed : iterable of path-like
        More folders inside a protected one to allow.

    Returns
    -------
    pathlib.Path
        ``path``, as a :class:`~pathlib.Path`.

    Raises
    ------
    toolkit.errors.ParameterError
        Naming ``parameter``, the path, what it resolves to and the package folder.
    """
    path = Path(path)
    try:
        resolved = path.resolve()
    except (OSError, RuntimeError) as exc:  # a symlink loop: nothing could be written
        raise ParameterError(parameter, f"{parameter}: cannot resolve {str(path)!r}: "
                                        f"{exc}") from None
    if any(_inside(resolved, Path(d).resolve()) for d in (*OUTPUT_DIRS, *allowed)):
        return path
    for root in (*PACKAGE_DIRS, *protected):
        root = Path(root).resolve()
        if _inside(resolved, root):
            where = ("" if resolved == path.absolute()
                     else f" (it resolves to {str(resolved)!r})")
            raise ParameterError(
                parameter, f"{parameter}: {str(path)!r}{where} is inside the package folder "
                           f"{str(root)!r}, which is never written; choose a path outside it")
    return path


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
    import hashlib  # lazy: the command line's start does not need it

    h = hashlib.sha256()
    for pkg in packages:
        for path in sorted((ROOT / pkg).rglob("*.py")):
            h.update(str(path.relative_to(ROOT)).encode())
            h.update(path.read_bytes())
    return f"{ver}+{h.hexdigest()[:16]}"
