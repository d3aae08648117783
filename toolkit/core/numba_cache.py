"""Where the toolkit's compiled kernels (numba, ``cache=True``) keep their cache.

The kernels are cached per user, in ``$XDG_CACHE_HOME/dither-toolkit/numba``
(``~/.cache/dither-toolkit/numba`` when ``XDG_CACHE_HOME`` is not set), not next to
their source files: a read-only installation caches too. numba checks each entry
against a hash of the source file's contents and compiles afresh when they differ; the
toolkit adds to that hash one of every toolkit source file that uses numba
(:func:`kernel_sources_digest`), because a kernel inlines the compiled helpers of other
modules and numba alone would keep a kernel compiled with an older helper when only the
helper's file changed. Under the folder each source folder of the toolkit has its own
subfolder named after the folder and that digest, not after where the toolkit is
installed: another checkout or environment of the same sources loads the kernels
compiled by the first (numba's index still checks its own version and the processor),
and two installations of different sources never overwrite each other's entries. Each
version of the kernels adds its own subfolders (5-15 MB): a process that loads the
kernels marks its version's subfolders as used (their time), and deletes those of other
versions unused for :data:`KEEP_DAYS` days (:func:`prune`). Deleting the folder is always
safe.

This is done without touching the environment: :func:`install` adds
:class:`ToolkitCacheLocator` to numba's list of cache locators, and that locator answers
only for functions whose source file lies inside the toolkit package; every other
numba function in the process keeps numba's own choice. A ``NUMBA_CACHE_DIR`` set by
the user still wins (numba's own locator for it comes first), and so does a
``NUMBA_CACHE_LOCATOR_CLASSES`` list. When the folder cannot be created or written,
numba falls back to its own locators.

numba chooses a function's locator when the function is decorated, so each kernel
module imports this one (which installs the locator) before its first ``@njit``.
"""

from __future__ import annotations

import functools
import hashlib
import os
import re
import shutil
import time
from pathlib import Path

from numba.core.caching import CacheImpl, UserProvidedCacheLocator, UserWideCacheLocator
from numba.core.cpu import CPUTargetOptions

from toolkit.core import checks as check
from toolkit.core.signature import keywords

__all__ = ["ToolkitCacheLocator", "cache_dir", "install", "kernel_sources_digest", "prune",
           "KEEP_DAYS", "LOOP_OPTIONS"]

#: a version's cache subfolders unused for this many days are deleted (:func:`prune`)
KEEP_DAYS = 30
#: the name of a version's subfolder: the source folder, a dash, 16 digits of the digest
_SUBFOLDER = re.compile(r"^(?P<folder>[A-Za-z0-9_-]+)-(?P<digest>[0-9a-f]{16})$")

#: compile options of the step loops that allocate nothing and only use arrays their
#: caller owns for the length of the call: without numba's reference counts
#: (``_nrt=False``; with them every array handed to an inlined helper is counted up and
#: down at every step). ``_nrt`` is an option of numba's CPU target, not of its public
#: interface: where a numba release no longer has it, the loops compile with the
#: reference counts (the same results, slower).
LOOP_OPTIONS = {"_nrt": False} if hasattr(CPUTargetOptions, "_nrt") else {}

#: the toolkit package folder: the functions defined below it are cached by the locator
PACKAGE_DIR = Path(__file__).resolve().parents[1]


@keywords
def cache_dir() -> str:
    """The toolkit's numba cache folder, ``$XDG_CACHE_HOME/dither-toolkit/numba``.

    ``XDG_CACHE_HOME`` is read at each call; when it is not set (or empty) the folder is
    ``~/.cache/dither-toolkit/numba``.

    Returns
    -------
    str
        The folder (it need not exist yet).

    See Also
    --------
    ToolkitCacheLocator : caches the toolkit's kernels in this folder.
    """
    base = os.environ.get("XDG_CACHE_HOME") or os.path.join(
        os.path.expanduser("~"), ".cache")
    return os.path.join(base, "dither-toolkit", "numba")


@functools.cache
def kernel_sources_digest() -> str:
    """SHA-256 of the contents of every toolkit source file that mentions numba, in the
    order of their paths: the compiled kernels and every compiled helper they inline.

    Computed once per process (the files of an installation do not change while it
    runs). A module-level constant that a kernel reads from a file without numba is
    frozen into the compiled code too and is not covered: the kernels take their
    parameters as arguments.

    Returns
    -------
    str
        The hexadecimal digest.
    """
    return _digest_of(PACKAGE_DIR)


def _digest_of(folder: Path) -> str:
    digest = hashlib.sha256()
    for path in sorted(folder.rglob("*.py")):
        text = path.read_bytes()
        if b"numba" in text:
            digest.update(path.relative_to(folder).as_posix().encode() + b"\0" + text + b"\0")
    return digest.hexdigest()


def _inside_package(py_file: str) -> bool:
    try:
        Path(py_file).resolve().relative_to(PACKAGE_DIR)
    except (OSError, ValueError):
        return False
    return True


@keywords
class ToolkitCacheLocator(UserWideCacheLocator):
    """numba cache locator for the toolkit's own functions, in :func:`cache_dir`.

    Answers (``from_function``) only for a function whose source file lies inside the
    toolkit package and only when ``NUMBA_CACHE_DIR`` is not set; the disambiguator is
    numba's (the line number), the source stamp numba's (a hash of the source file's
    contents) together with :func:`kernel_sources_digest`.

    Parameters
    ----------
    py_func : function
        The function compiled.
    py_file : str
        Its source file.

    See Also
    --------
    install : puts this locator in numba's list.
    cache_dir : the folder it caches in.
    """

    def __init__(self, py_func, py_file):
        super().__init__(py_func, py_file)
        self._cache_path = os.path.join(cache_dir(), self.get_suitable_cache_subpath(py_file))

    @classmethod
    def get_suitable_cache_subpath(cls, py_file):
        """The subfolder of a toolkit source folder: its path inside the package and the
        first 16 digits of :func:`kernel_sources_digest` (``simulation-<digest>``), the
        same for every installation of the same sources.

        Parameters
        ----------
        py_file : str
            A source file of the toolkit.

        Returns
        -------
        str
        """
        folder = Path(py_file).resolve().parent.relative_to(PACKAGE_DIR).as_posix()
        return f"{folder.replace('/', '-') or 'toolkit'}-{kernel_sources_digest()[:16]}"

    def get_source_stamp(self):
        """numba's stamp of the source file with the digest of every kernel source.

        Returns
        -------
        tuple
            ``(numba's stamp, kernel_sources_digest())``: an entry compiled from other
            kernel sources no longer matches and is compiled afresh.
        """
        return (super().get_source_stamp(), kernel_sources_digest())

    def ensure_cache_path(self):
        """numba's check that the folder can be written, then, once per process,
        :func:`prune` of the other versions' subfolders."""
        super().ensure_cache_path()
        _prune_once()

    @classmethod
    def from_function(cls, py_func, py_file):
        """This locator for ``py_func`` (defined in ``py_file``), or None when the file
        is outside the toolkit, ``NUMBA_CACHE_DIR`` is set or the folder cannot be
        written (numba then tries its next locator).

        Parameters
        ----------
        py_func : function
            The Python function being compiled.
        py_file : str
            The file it is defined in.

        Returns
        -------
        ToolkitCacheLocator or None
        """
        from numba.core import config  # numba: only when a kernel is compiled or loaded

        if config.CACHE_DIR or not _inside_package(py_file):
            return None
        return super().from_function(py_func, py_file)


@keywords
def prune(*, folder=None, keep_days=KEEP_DAYS, now=None) -> list:
    """Mark this version's cache subfolders as used and delete the other versions' that
    have not been used for ``keep_days`` days.

    A subfolder is one of :meth:`ToolkitCacheLocator.get_suitable_cache_subpath`'s
    (``<source folder>-<16 hexadecimal digits>``); its last use is the newest time of
    the folder and the files in it. Nothing else in ``folder`` is touched, and a
    subfolder that cannot be read or deleted is left as it is.

    Parameters
    ----------
    folder : str or Path, optional
        The cache folder (default :func:`cache_dir`).
    keep_days : float
        Days a version's subfolders are kept after their last use (finite, > 0).
    now : float, optional
        The time to compare with (seconds since the epoch; default the present).

    Returns
    -------
    list of str
        The names of the subfolders deleted.
    """
    keep_days = check.positive("keep_days", keep_days)
    root = Path(cache_dir() if folder is None else folder)
    now = time.time() if now is None else now
    mine = kernel_sources_digest()[:16]
    removed = []
    try:
        entries = list(root.iterdir())
    except OSError:
        return removed
    for path in entries:
        match = _SUBFOLDER.match(path.name)
        if match is None or not path.is_dir():
            continue
        try:
            if match["digest"] == mine:
                os.utime(path, (now, now))  # in use
                continue
            last = max([path.stat().st_mtime] + [f.stat().st_mtime for f in path.iterdir()])
        except OSError:
            continue
        if now - last > keep_days * 86400.0:
            shutil.rmtree(path, ignore_errors=True)
            if not path.exists():
                removed.append(path.name)
    return sorted(removed)


@functools.cache
def _prune_once() -> None:
    prune()


@keywords
def install() -> None:
    """Add :class:`ToolkitCacheLocator` to numba's cache locators, once, right after the
    locator of a user's ``NUMBA_CACHE_DIR`` (so that one still wins).

    Called when this module is imported; calling it again does nothing.

    See Also
    --------
    ToolkitCacheLocator : the locator installed.
    """
    locators = CacheImpl._locator_classes
    if ToolkitCacheLocator in locators:
        return
    first = locators.index(UserProvidedCacheLocator) + 1 \
        if UserProvidedCacheLocator in locators else 0
    locators.insert(first, ToolkitCacheLocator)


install()
