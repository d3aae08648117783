"""Design and analysis of dither for low-rate tracking of wheel-and-track telescopes.

Submodules are imported on demand; ``import toolkit`` stays cheap, does not load sympy
or numba, and changes nothing in the process (no environment variable is set).

The compiled simulator and frequency-response kernels (numba) are cached per user, in
``$XDG_CACHE_HOME/dither-toolkit/numba`` (``~/.cache/dither-toolkit/numba`` by
default), so that a read-only installation caches too; the location applies to the
toolkit's own kernels only (:mod:`toolkit.core.numba_cache`). A ``NUMBA_CACHE_DIR`` set
by the user wins. The first use of each kernel compiles it once (a few seconds:
``compile_cost_s`` of ``benchmarks/bench_startup.py``, on the documentation's
performance page); later processes load it from the cache.
"""

__version__ = "0.1.0"
