"""Design and analysis of dither for low-rate tracking of wheel-and-track telescopes.

Submodules are imported on demand; ``import toolkit`` stays cheap and does not load
sympy.

The compiled simulator and frequency-response kernels (numba) are cached per user, in
``$XDG_CACHE_HOME/dither-toolkit/numba`` (``~/.cache/dither-toolkit/numba`` by
default), so that a read-only installation caches too and every installation of the same
version shares one cache. A ``NUMBA_CACHE_DIR`` set by the user wins. The first use of
each kernel compiles it once (a few seconds: ``compile_cost_s`` of
``benchmarks/bench_startup.py``, on the documentation's performance page); later
processes load it from the cache.
"""

import os as _os


def _numba_cache_dir() -> str:
    base = _os.environ.get("XDG_CACHE_HOME") or _os.path.join(
        _os.path.expanduser("~"), ".cache")
    return _os.path.join(base, "dither-toolkit", "numba")


if "NUMBA_CACHE_DIR" not in _os.environ:
    _os.environ["NUMBA_CACHE_DIR"] = _numba_cache_dir()

__version__ = "0.1.0"
