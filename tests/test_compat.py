"""The old import paths of the modules that moved into the subpackages."""

from __future__ import annotations

import importlib
import subprocess
import sys

import pytest

from toolkit.compat import LEFT, MOVED


@pytest.mark.slow
@pytest.mark.parametrize("old", sorted(MOVED))
def test_an_old_path_warns_and_gives_the_module_at_its_new_place(old):
    code = (
        "import importlib, warnings\n"
        "from toolkit.compat import LEFT\n"
        "with warnings.catch_warnings(record=True) as w:\n"
        "    warnings.simplefilter('always')\n"
        f"    old = importlib.import_module({old!r})\n"
        f"new = importlib.import_module({MOVED[old]!r})\n"
        f"assert old is new or {old!r} in LEFT, (old, new)\n"
        "for name in [n for n in vars(new) if not n.startswith('_')]:\n"
        "    assert getattr(old, name) is getattr(new, name), name\n"
        "assert [x for x in w if issubclass(x.category, DeprecationWarning)\n"
        f"        and {MOVED[old]!r} in str(x.message)], [str(x.message) for x in w]\n"
    )
    run = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert run.returncode == 0, run.stderr


def test_every_new_place_exists():
    for new in MOVED.values():
        assert importlib.util.find_spec(new) is not None, new


@pytest.mark.parametrize("old", sorted(LEFT))
def test_a_name_that_left_its_module_is_found_at_the_old_path(old):
    code = (
        "import importlib, warnings\n"
        "warnings.simplefilter('ignore')\n"
        f"old = importlib.import_module({old!r})\n"
        f"for name, home in {LEFT[old]!r}.items():\n"
        "    assert getattr(old, name) is getattr(importlib.import_module(home), name)\n"
    )
    run = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert run.returncode == 0, run.stderr
