"""The ``Examples`` sections of the docstrings, run as doctests.

Every module of ``toolkit`` and ``theory`` is searched, so an example added anywhere runs
here; the modules in ``DOCUMENTED`` must keep at least one example, so that the test
cannot pass by finding nothing. Examples print rounded or formatted numbers, so their
output is deterministic across platforms.
"""

from __future__ import annotations

import doctest
import importlib
import pkgutil

import pytest

import theory
import toolkit
from toolkit.compat import MOVED

#: modules whose public entry points carry examples (the test fails if they lose them)
DOCUMENTED = {
    "toolkit.core.units", "toolkit.friction.karnopp", "toolkit.friction.dither",
    "toolkit.friction.formulas",
    "toolkit.linear.plant", "toolkit.simulation.simulator", "toolkit.analysis.limitcycle",
    "toolkit.models.telescope",
    "toolkit.design.selection", "toolkit.design.settings", "toolkit.design.predictor",
    "toolkit.design.choice", "theory.smooth_image", "theory.linearisation", "theory.breakaway",
}


def _modules() -> list[str]:
    names = []
    for package in (toolkit, theory):
        for info in pkgutil.walk_packages(package.__path__, package.__name__ + "."):
            if info.name.endswith("__main__"):
                continue  # running it would start the command line
            if info.name in MOVED:
                continue  # an old path: the module is searched at its new place
            names.append(info.name)
    return sorted(names)


MODULES = _modules()


def test_documented_modules_exist():
    assert DOCUMENTED <= set(MODULES), sorted(DOCUMENTED - set(MODULES))


@pytest.mark.parametrize("name", MODULES)
def test_docstring_examples(name):
    module = importlib.import_module(name)
    finder = doctest.DocTestFinder(exclude_empty=True)
    runner = doctest.DocTestRunner(
        optionflags=doctest.ELLIPSIS | doctest.NORMALIZE_WHITESPACE, verbose=False)
    tests = [t for t in finder.find(module, name) if t.examples]
    report: list[str] = []
    for test in tests:
        runner.run(test, out=report.append)
    result = runner.summarize(verbose=False)
    assert result.failed == 0, (f"{result.failed} of {result.attempted} examples failed in "
                                f"{name}:\n" + "".join(report))
    if name in DOCUMENTED:
        assert result.attempted > 0, f"{name} lost its docstring examples"
