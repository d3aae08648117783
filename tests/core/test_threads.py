"""The analyses' BLAS thread limit (toolkit.core.threads)."""

from __future__ import annotations

import subprocess
import sys

import numpy as np
import pytest

from toolkit.core import threads as _threads

# In a fresh process with none of the thread variables set, an analysis entry point runs
# with one BLAS thread and gives the library's own setting back afterwards; a user's
# OPENBLAS_NUM_THREADS is kept. On a non-GBT plant (the two-mass example).
_CHILD = r"""
import json
from threadpoolctl import ThreadpoolController
import toolkit.analysis.limitcycle as lcm
from toolkit.models.examples import two_mass
from toolkit.friction.karnopp import Karnopp

seen = []
solve = lcm.np.linalg.solve
def spy(*a, **k):
    seen.append([i["num_threads"] for i in ThreadpoolController().info()
                 if i["user_api"] == "blas"])
    return solve(*a, **k)
lcm.np.linalg.solve = spy
before = [i["num_threads"] for i in ThreadpoolController().info() if i["user_api"] == "blas"]
lc = lcm.predict_limit_cycle(two_mass(), Karnopp(1.0, 1.3, 1e-6), rate=1e-4)
after = [i["num_threads"] for i in ThreadpoolController().info() if i["user_api"] == "blas"]
print(json.dumps({"before": before, "inside": seen, "after": after, "exists": lc.exists}))
"""


# The command line imports numpy and scipy only as it needs them; the limit must reach
# the BLAS of both (scipy's loads after the command has started). A 70-m axis file.
_CLI_CHILD = r"""
import json, sys
import numpy as np
from threadpoolctl import ThreadpoolController
from toolkit.cli import commands as cli

seen = []
eigvals = np.linalg.eigvals
def spy(*a, **k):
    seen.append({i["filepath"]: i["num_threads"] for i in ThreadpoolController().info()
                 if i["user_api"] == "blas"})
    return eigvals(*a, **k)
np.linalg.eigvals = spy
status = cli.main(["limit-cycle", "--config", sys.argv[1], "--method", "exact"])
print(json.dumps({"inside": seen, "status": status}))
"""


def _run(env, child=_CHILD, *args):
    import json
    import os

    base = {k: v for k, v in os.environ.items() if k not in _threads._USER_SET}
    out = subprocess.run([sys.executable, "-c", child, *args], env={**base, **env},
                         capture_output=True, text=True, check=True)
    return json.loads(out.stdout.strip().splitlines()[-1])


@pytest.mark.slow
def test_entry_points_use_one_blas_thread_and_restore_it():
    r = _run({})
    assert r["inside"], "the spy saw no solve: the test would prove nothing"
    assert all(n == 1 for call in r["inside"] for n in call)
    assert r["after"] == r["before"]


@pytest.mark.slow
def test_the_command_lines_analyses_use_one_blas_thread_in_every_library(tmp_path):
    from tests.example_axes import AXIS_70M

    path = tmp_path / "axis70.toml"
    path.write_text(AXIS_70M)
    r = _run({}, _CLI_CHILD, str(path))
    assert r["status"] == 0 and r["inside"]
    assert any(len(call) >= 2 for call in r["inside"])  # numpy's and scipy's BLAS
    assert all(n == 1 for call in r["inside"] for n in call.values())


@pytest.mark.slow
def test_a_users_thread_setting_is_kept():
    r = _run({"OPENBLAS_NUM_THREADS": "2"})
    assert r["inside"] and all(n == 2 for call in r["inside"] for n in call)


def test_wrapper_keeps_name_signature_and_result(monkeypatch):
    for k in _threads._USER_SET:
        monkeypatch.delenv(k, raising=False)

    def f(a, b=2):
        """Doc."""
        return np.add(a, b)

    g = _threads.single_blas(f)
    assert g is not f and g.__name__ == "f" and g.__doc__ == "Doc." and g(1) == 3
    monkeypatch.setenv("OPENBLAS_NUM_THREADS", "1")
    assert _threads.single_blas(f) is f
