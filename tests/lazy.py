"""Heavy libraries for the test modules, imported when a test first uses them.

``from tests.lazy import ct`` stands for ``import control as ct`` at the top of a test
module: the name is bound when the module is imported (at collection), python-control
(about 1.6 s with the scipy submodules it loads) only when a test first reads a public
attribute of it (``ct.ss``, ``ct.StateSpace``; a private or special name read before
that, as pytest's collection probes every module-level object for, is missing and
loads nothing). ``LazyModule(name)`` does the same for any module (sympy and the
derivations of ``theory/``, the figures' module with matplotlib). The collection of the
suite then loads none of them, and a test run that selects none of their users never
does. Attribute access, assignment (``monkeypatch.setattr(ct, ...)``) and deletion go
to the real module, so a test sees exactly what the import gives it;
:data:`sys.modules` holds the real module only once it is loaded, so a test that checks
what an import loaded is not fooled.

``deferred(module, name)`` does the same for one callable that a test module names at
its top (a friction element's class, to build its parametrize cases with
``functools.partial``): calling it imports ``module`` and calls ``module.name``, so
the test gets what the real callable returns (an instance of the real class).
"""

from __future__ import annotations

import importlib
import sys
import types

__all__ = ["LazyModule", "ct", "deferred"]


class LazyModule(types.ModuleType):
    """A stand-in for the module ``name`` that imports it on first attribute access."""

    def __init__(self, name: str):
        super().__init__(name)

    def _module(self) -> types.ModuleType:
        return importlib.import_module(self.__name__)

    def __getattr__(self, attr: str):  # only for names the stand-in does not have itself
        if attr.startswith("_") and self.__name__ not in sys.modules:
            # a probe (pytest's ``_mock_name``, inspect's ``__wrapped__``) loads nothing
            raise AttributeError(attr)
        return getattr(self._module(), attr)

    def __setattr__(self, attr: str, value) -> None:
        if attr.startswith("__") and attr.endswith("__"):
            super().__setattr__(attr, value)
        else:
            setattr(self._module(), attr, value)

    def __delattr__(self, attr: str) -> None:
        delattr(self._module(), attr)

    def __dir__(self):
        if self.__name__ not in sys.modules:
            return super().__dir__()
        return dir(self._module())

    def __repr__(self) -> str:
        return f"<lazy module {self.__name__!r}>"


#: python-control, as the test modules name it
ct = LazyModule("control")


def deferred(module: str, name: str):
    """``module.name``, imported when first called: ``deferred(m, n)(*a, **k)`` is
    ``getattr(importlib.import_module(m), n)(*a, **k)``."""

    def call(*args, **kwargs):
        return getattr(importlib.import_module(module), name)(*args, **kwargs)

    call.__name__ = call.__qualname__ = name
    call.__doc__ = f"``{module}.{name}``, imported on the first call."
    return call
