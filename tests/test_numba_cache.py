"""The compiled kernels cache per user, not in the package folder."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def _cache_dir(env_extra: dict) -> str:
    env = {k: v for k, v in os.environ.items() if k not in ("NUMBA_CACHE_DIR",)}
    env.update(env_extra)
    out = subprocess.run(
        [sys.executable, "-c", "import toolkit, numba.core.config as c; print(c.CACHE_DIR)"],
        capture_output=True, text=True, check=True, env=env, cwd=ROOT)
    return out.stdout.strip()


def test_cache_goes_to_the_user_cache_folder(tmp_path):
    got = _cache_dir({"XDG_CACHE_HOME": str(tmp_path)})
    assert Path(got) == tmp_path / "dither-toolkit" / "numba"


def test_a_cache_folder_set_by_the_user_wins(tmp_path):
    mine = tmp_path / "mine"
    assert Path(_cache_dir({"NUMBA_CACHE_DIR": str(mine)})) == mine
