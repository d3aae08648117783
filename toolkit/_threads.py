"""One BLAS thread for the analyses, unless the user chose otherwise.

The analyses (limit cycles, the design, the validation, the calibration) work on
matrices of tens to a few hundred states, in many small LAPACK calls. Multi-threaded
BLAS gains nothing at these sizes and loses a great deal when the cores are shared:
on a 2-core machine with other work running, ``select_dither`` took 2.5 x longer at
16 states and up to 60 x longer at 128 states with the default two OpenBLAS threads
than with one (the threads spin waiting for each other). So the entry points run with
one BLAS thread (:func:`single_blas`), through ``threadpoolctl``, and give the previous
setting back on return. A user who sets ``OPENBLAS_NUM_THREADS``, ``MKL_NUM_THREADS``
or ``OMP_NUM_THREADS`` keeps that choice: the limit is then not applied.
"""

from __future__ import annotations

import functools
import os

_USER_SET = ("OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS", "OMP_NUM_THREADS")
_controller = None


def _limit():
    global _controller
    if _controller is None:
        from threadpoolctl import ThreadpoolController

        _controller = ThreadpoolController()
    return _controller.limit(limits=1, user_api="blas")


def single_blas(fn):
    """Run ``fn`` with one BLAS thread (see the module), unless the user set one."""
    if any(os.environ.get(k) for k in _USER_SET):
        return fn

    @functools.wraps(fn)
    def run(*args, **kwargs):
        with _limit():
            return fn(*args, **kwargs)

    return run
