"""The test processes run numpy's BLAS with one thread, set by tests/conftest.py
without any prepared environment (a count set by the user is kept)."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from threadpoolctl import threadpool_info

ROOT = Path(__file__).resolve().parents[1]
_VARS = ("OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS", "OMP_NUM_THREADS")


def test_numpys_blas_runs_one_thread_here():
    if os.environ.get("OPENBLAS_NUM_THREADS", "1") != "1":
        pytest.skip("the user chose another BLAS thread count")
    np.linalg.solve(np.eye(3), np.ones(3))
    blas = [i["num_threads"] for i in threadpool_info() if i["user_api"] == "blas"]
    assert blas and all(n == 1 for n in blas), blas


@pytest.mark.slow
@pytest.mark.parametrize("workers", [["-p", "no:xdist"], ["-n", "1"]],
                         ids=["one-process", "xdist-worker"])
def test_a_pytest_started_without_the_variables_gets_one_blas_thread(workers):
    env = {k: v for k, v in os.environ.items() if k not in _VARS}
    here = f"{Path(__file__).relative_to(ROOT)}::test_numpys_blas_runs_one_thread_here"
    out = subprocess.run(
        [sys.executable, "-m", "pytest", "-q", "-p", "no:cacheprovider", *workers, here],
        capture_output=True, text=True, env=env, cwd=ROOT)
    assert out.returncode == 0 and "1 passed" in out.stdout, out.stdout + out.stderr
