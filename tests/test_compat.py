"""The old import paths of the modules that moved into the subpackages."""

from __future__ import annotations

import importlib
import subprocess
import sys

import pytest

from toolkit.compat import MOVED


@pytest.mark.parametrize("old", sorted(MOVED))
def test_an_old_path_warns_and_gives_the_module_at_its_new_place(old):
    code = (
        "import importlib, warnings\n"
        "with warnings.catch_warnings(record=True) as w:\n"
        "    warnings.simplefilter('always')\n"
        f"    old = importlib.import_module({old!r})\n"
        f"new = importlib.import_module({MOVED[old]!r})\n"
        "assert old is new, (old, new)\n"
        "assert [x for x in w if issubclass(x.category, DeprecationWarning)\n"
        f"        and {MOVED[old]!r} in str(x.message)], [str(x.message) for x in w]\n"
    )
    run = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert run.returncode == 0, run.stderr


def test_every_new_place_exists():
    for new in MOVED.values():
        assert importlib.util.find_spec(new) is not None, new
