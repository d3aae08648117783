"""One BLAS thread for the analyses, unless the user chose otherwise.

The analyses (limit cycles, the design, the validation, the calibration) work on
matrices of tens to a few hundred states, in many small LAPACK calls. Multi-threaded
BLAS gains nothing at these sizes and loses a great deal when the cores are shared:
on a 2-core machine with other work running, ``select_dither`` took 2.5 x longer at
16 states and up to 60 x longer at 128 states with the default two OpenBLAS threads
than with one (the threads spin waiting for each other). So the entry points run with
one BLAS thread (:func:`single_blas`), through ``threadpoolctl``, and give the previous
setting back on return (the outermost one, when entry points call each other, which
looks the loaded libraries up afresh: 0.3 ms). A user who sets
``OPENBLAS_NUM_THREADS``, ``MKL_NUM_THREADS`` or ``OMP_NUM_THREADS`` keeps that choice:
the limit is then not applied.
"""

from __future__ import annotations

import contextlib
import functools
import os
import threading

from toolkit.core.signature import keywords

__all__ = ["single_blas"]

_USER_SET = ("OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS", "OMP_NUM_THREADS")
_lock = threading.Lock()
_depth = 0  # entry points running; only the outermost sets and restores the limit


@contextlib.contextmanager
def _one_thread():
    """One BLAS thread for the outermost entry point. The libraries are looked up then,
    not once for all: a library loaded later (numpy's and scipy's BLAS load on first
    import, which the command line defers) must be found too."""
    global _depth
    with _lock:
        outer = _depth == 0
        _depth += 1
    try:
        if not outer:
            yield
            return
        # lazy: threadpoolctl inspects the loaded libraries, needed only inside a limit
        from threadpoolctl import ThreadpoolController

        with ThreadpoolController().limit(limits=1, user_api="blas"):
            yield
    finally:
        with _lock:
            _depth -= 1


@keywords
def single_blas(fn):
    """Run ``fn`` with one BLAS thread (see the module), unless the user set one.

    Parameters
    ----------
    fn : callable
        The function to wrap.
    """
    if any(os.environ.get(k) for k in _USER_SET):
        return fn

    @functools.wraps(fn)
    def run(*args, **kwargs):
        with _one_thread():
            return fn(*args, **kwargs)

    return run
