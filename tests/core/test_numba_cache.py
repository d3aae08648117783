"""The compiled kernels cache per user, not in the package folder, and importing the
toolkit leaves the environment alone (toolkit.core.numba_cache)."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

from toolkit.errors import ParameterError

ROOT = Path(__file__).resolve().parents[2]

# A fresh process: import the toolkit and a kernel, compile the smallest kernel (one
# friction step), and load a numba function of its own, outside the toolkit.
_CHILD = r"""
import json, os, sys
import toolkit
after_toolkit = "NUMBA_CACHE_DIR" in os.environ
import toolkit.simulation.kernel as k
import toolkit.linear.freqresp_kernel

k.friction_step(0.0, 0.0, 1.0, 1.0, 1.3, 1e-6, 1.0)
sys.path.insert(0, sys.argv[1])
from mine import mine
print(json.dumps({
    "after_toolkit": after_toolkit,
    "after_kernels": "NUMBA_CACHE_DIR" in os.environ,
    "kernel_cache": k.friction_step._cache._cache_path,
    "own_locator": type(mine._cache._impl.locator).__name__,
}))
"""


_MINE = """from numba import njit


@njit(cache=True)
def mine(x):
    return x + 1
"""


def _run(tmp_path, **env_extra):
    env = {k: v for k, v in os.environ.items()
           if k not in ("NUMBA_CACHE_DIR", "NUMBA_CACHE_LOCATOR_CLASSES")}
    env.update(XDG_CACHE_HOME=str(tmp_path / "xdg"), **env_extra)
    (tmp_path / "mine.py").write_text(_MINE)
    out = subprocess.run([sys.executable, "-c", _CHILD, str(tmp_path)], capture_output=True,
                         text=True, check=True, env=env, cwd=ROOT)
    return json.loads(out.stdout.strip().splitlines()[-1])


def _cache_files(folder: Path, name: str):
    return sorted(p.suffix for p in folder.rglob(f"kernel.{name}-*"))


@pytest.mark.slow
def test_importing_the_toolkit_leaves_the_environment_alone(tmp_path):
    r = _run(tmp_path)
    assert not r["after_toolkit"] and not r["after_kernels"]


@pytest.mark.slow
def test_a_kernel_caches_in_the_user_cache_folder(tmp_path):
    r = _run(tmp_path)
    home = tmp_path / "xdg" / "dither-toolkit" / "numba"
    assert Path(r["kernel_cache"]).parent == home
    assert _cache_files(home, "friction_step") == [".nbc", ".nbi"]
    # not under the package (a read-only installation caches too)
    assert not Path(r["kernel_cache"]).resolve().is_relative_to(ROOT / "toolkit")
    # a numba function outside the toolkit keeps numba's own locator
    assert r["own_locator"] != "ToolkitCacheLocator"


@pytest.mark.slow
def test_a_cache_folder_set_by_the_user_wins(tmp_path):
    mine = tmp_path / "mine"
    r = _run(tmp_path, NUMBA_CACHE_DIR=str(mine))
    assert Path(r["kernel_cache"]).parent == mine
    assert _cache_files(mine, "friction_step") == [".nbc", ".nbi"]
    assert not (tmp_path / "xdg" / "dither-toolkit").exists()


def test_the_stamp_covers_every_kernel_source_not_only_the_kernels_own(tmp_path):
    """A kernel inlines compiled helpers of other files: its cache entry must go stale
    when one of them changes, and only then (a file without numba changes nothing)."""
    from toolkit.core import numba_cache as nc

    (tmp_path / "sub").mkdir()
    helper = tmp_path / "sub" / "helper.py"
    plain = tmp_path / "plain.py"
    helper.write_text("from numba import njit\n")
    plain.write_text("X = 1\n")
    first = nc._digest_of(tmp_path)
    plain.write_text("X = 2\n")
    assert nc._digest_of(tmp_path) == first
    helper.write_text("from numba import njit  # changed\n")
    assert nc._digest_of(tmp_path) != first

    import toolkit.simulation.kernel as k

    stamp = nc.ToolkitCacheLocator(k.friction_step.py_func, k.__file__).get_source_stamp()
    assert stamp[1] == nc.kernel_sources_digest() == nc._digest_of(nc.PACKAGE_DIR)


def test_two_checkouts_of_the_same_sources_share_their_compiled_kernels(tmp_path):
    """The subfolder is named after the package folder and the kernels' digest, not the
    installation's path: a second checkout of the same sources loads the first one's
    kernels (numba's stamp, the file contents, is the same too)."""
    import shutil

    from toolkit.core import numba_cache as nc

    copy = tmp_path / "copy"
    shutil.copytree(ROOT / "toolkit", copy / "toolkit",
                    ignore=shutil.ignore_patterns("__pycache__"))
    here = nc.ToolkitCacheLocator.get_suitable_cache_subpath(
        str(ROOT / "toolkit" / "simulation" / "kernel.py"))
    assert here == f"simulation-{nc.kernel_sources_digest()[:16]}"
    assert nc._digest_of(copy / "toolkit") == nc.kernel_sources_digest()
    # compiled in one checkout, loaded (not compiled) in the other
    env = {k: v for k, v in os.environ.items()
           if k not in ("NUMBA_CACHE_DIR", "NUMBA_CACHE_LOCATOR_CLASSES")}
    env["XDG_CACHE_HOME"] = str(tmp_path / "xdg")
    probe = ("import toolkit.simulation.kernel as k;"
             "k.friction_step(0.0, 0.0, 1.0, 1.0, 1.3, 1e-6, 1.0);"
             "print(k.__file__, sum(k.friction_step.stats.cache_hits.values()))")
    for where, hits in ((ROOT, "0"), (copy, "1")):
        out = subprocess.run([sys.executable, "-c", probe], capture_output=True, text=True,
                             check=True, env={**env, "PYTHONPATH": str(where)},
                             cwd=where).stdout.split()
        assert Path(out[-2]).is_relative_to(where) and out[-1] == hits, (where, out)


def test_prune_deletes_only_other_versions_unused_for_the_kept_days(tmp_path):
    """A version's subfolders go once unused for KEEP_DAYS; this version's, a recently
    used one's and anything that is not a version subfolder stay; this version's are
    marked as used."""
    from toolkit.core import numba_cache as nc

    now = 1.0e9
    day = 86400.0
    mine = f"simulation-{nc.kernel_sources_digest()[:16]}"
    folders = {mine: 400, "simulation-0123456789abcdef": 40, "linear-0123456789abcdef": 40,
               "simulation-fedcba9876543210": 5, "notes": 400, "simulation-xyz": 400}
    for name, age in folders.items():
        (tmp_path / name).mkdir()
        f = tmp_path / name / "k.nbi"
        f.write_text("x")
        for p in (f, tmp_path / name):
            os.utime(p, (now - age * day, now - age * day))
    # a file used recently inside an old folder keeps it
    (tmp_path / "linear-0123456789abcdef" / "k.nbi").touch()
    os.utime(tmp_path / "linear-0123456789abcdef" / "k.nbi", (now - day, now - day))
    assert nc.prune(folder=tmp_path, now=now) == ["simulation-0123456789abcdef"]
    assert sorted(p.name for p in tmp_path.iterdir()) == sorted(
        set(folders) - {"simulation-0123456789abcdef"})
    assert (tmp_path / mine).stat().st_mtime == now
    assert nc.prune(folder=tmp_path / "missing", now=now) == []
    with pytest.raises(ParameterError, match="keep_days"):
        nc.prune(folder=tmp_path, keep_days=0)
