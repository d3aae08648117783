"""The shape of the package: its floors, the size of its rooms, its calling convention.

- The import-linter contracts of pyproject.toml hold (imports inside functions count).
- No module over 800 lines, no function over 80 lines of code (docstring, blank and
  comment lines not counted), in toolkit/, reports/ and theory/.
- Every public module has ``__all__``; every public function takes its system
  positionally and every option (a parameter with a default) keyword-only; an unknown
  keyword to any public function or class is a ``ParameterError`` naming it.
"""

from __future__ import annotations

import ast
import dataclasses
import enum
import importlib
import inspect
import pkgutil
from pathlib import Path

import toolkit
from tests import house_walk
from toolkit.compat import MOVED
from toolkit.errors import ParameterError

ROOT = Path(__file__).resolve().parents[1]
MAX_MODULE_LINES = 800
MAX_FUNCTION_CODE_LINES = 80
#: public callables whose positional defaults follow another convention than the toolkit's
CONVENTION_EXEMPT = {
    "main",  # a command line's entry point: main(argv=None), as argparse has it
    "keywords", "alias",  # the convention's own machinery: each takes one object
}
#: functions that build a loop or an input program from ``inputs`` (the analyses that call
#: them take ``rate=`` and merge it first), or whose ``inputs`` are names, not values
INPUT_BUILDERS = {"loop_from_plant", "split_loop", "plant_matrices", "count_array_inputs",
                  "input_program", "input_samples"}
#: parts of the system that may follow it positionally although they have a default: a
#: plant's friction (None when the first argument is a model, which carries its own), or
#: the plant of a function that has a meaning without one (the undithered step)
SYSTEM_PARTS = {"plant", "friction"}


def test_the_import_contracts_hold():
    from importlinter.cli import lint_imports

    assert lint_imports(config_filename=str(ROOT / "pyproject.toml")) == 0


def _code_lines(lines: list[str], node) -> int:
    skip = set()
    body = node.body
    if body and isinstance(body[0], ast.Expr) and isinstance(
            getattr(body[0], "value", None), ast.Constant) and isinstance(
            body[0].value.value, str):
        skip = set(range(body[0].lineno, body[0].end_lineno + 1))
    return sum(1 for i in range(node.lineno, node.end_lineno + 1)
               if i not in skip and lines[i - 1].strip()
               and not lines[i - 1].strip().startswith("#"))


def _sources():
    for top in ("toolkit", "reports", "theory"):
        yield from sorted((ROOT / top).rglob("*.py"))


def test_no_module_over_800_lines():
    long = {str(f.relative_to(ROOT)): n for f in _sources()
            if (n := len(f.read_text().splitlines())) > MAX_MODULE_LINES}
    assert not long, f"modules over {MAX_MODULE_LINES} lines: {long}"


def test_no_function_over_80_lines_of_code():
    long = {}
    for f in _sources():
        text = f.read_text()
        lines = text.splitlines()
        for node in ast.walk(ast.parse(text)):
            if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef)):
                n = _code_lines(lines, node)
                if n > MAX_FUNCTION_CODE_LINES:
                    long[f"{f.relative_to(ROOT)}:{node.lineno} {node.name}"] = n
    assert not long, f"functions over {MAX_FUNCTION_CODE_LINES} lines of code: {long}"


def test_the_size_checks_can_fail(tmp_path):
    """The counter counts code, not the docstring, blank lines or comments."""
    src = 'def f():\n    """doc\n\n    more"""\n    # note\n\n    a = 1\n    return a\n'
    node = ast.parse(src).body[0]
    assert _code_lines(src.splitlines(), node) == 3


def _import_walk_modules() -> list[str]:
    """The public modules as an import finds them (pkgutil imports each package)."""
    names = []
    for info in pkgutil.walk_packages(toolkit.__path__, "toolkit."):
        if _is_public(info.name):
            names.append(info.name)
    return names


def _is_public(name: str) -> bool:
    parts = name.split(".")
    if name in MOVED or any(p.startswith("_") for p in parts):
        return False
    # the command line's own modules: its API is its arguments and toolkit.cli
    return not (parts[:2] == ["toolkit", "cli"] and len(parts) > 2)


def _import_walk_objects(modules):
    """``(qualname, object)`` of every public callable, found by importing each module."""
    seen = {}
    for name in modules:
        mod = importlib.import_module(name)
        for n in getattr(mod, "__all__", ()):
            obj = getattr(mod, n, None)
            if (callable(obj) and getattr(obj, "__module__", "").startswith("toolkit")
                    and id(obj) not in seen):
                seen[id(obj)] = (f"{obj.__module__}.{n}", obj)
    return sorted(seen.values(), key=lambda t: t[0])


# The parametrisations below are found from the source (tests/house_walk.py), so that
# collecting this module imports none of toolkit's modules; each test imports the object
# it checks, and test_the_walk_finds_the_api proves the source walk finds exactly what
# the import walk finds.
PUBLIC = [m for m in house_walk.modules(ROOT / "toolkit", "toolkit") if _is_public(m)]
_WALK = house_walk.public_objects(ROOT, PUBLIC)
#: (qualname, (module that exports it, the name it is exported as))
FUNCTIONS = [(o.qualname, (o.module, o.name)) for o in _WALK if o.kind == "function"]
CLASSES = [(o.qualname, (o.module, o.name)) for o in _WALK if o.kind == "class"]


def _violations(items, check) -> list[str]:
    """What ``check(*item)`` says of each item (None: nothing), every item checked: one
    test per house rule, which names every object that breaks it."""
    return [msg for item in items if (msg := check(*item)) is not None]


def _declares_its_api(name):
    mod = importlib.import_module(name)
    if not hasattr(mod, "__all__"):
        return f"{name} has no __all__"
    missing = [n for n in mod.__all__ if not hasattr(mod, n)]
    return f"{name}.__all__ names what it lacks: {missing}" if missing else None


def test_every_public_module_declares_its_api():
    assert len(PUBLIC) > 50
    bad = _violations([(name,) for name in PUBLIC], _declares_its_api)
    assert not bad, "\n".join(bad)


def _load(where):
    module, name = where
    return getattr(importlib.import_module(module), name)


def test_the_walk_finds_the_api():
    assert len(FUNCTIONS) > 50 and len(CLASSES) > 20
    # the source walk finds the modules, functions and classes an import walk finds, as
    # the same objects under the same names, in the same order
    assert PUBLIC == _import_walk_modules()
    objects = _import_walk_objects(PUBLIC)
    functions = [(q, o) for q, o in objects if inspect.isfunction(o)]
    classes = [(q, o) for q, o in objects if inspect.isclass(o)
               and not issubclass(o, (BaseException, Warning, enum.Enum))]
    assert [q for q, _ in FUNCTIONS] == [q for q, _ in functions]
    assert [q for q, _ in CLASSES] == [q for q, _ in classes]
    for (q, where), (_, obj) in zip(FUNCTIONS + CLASSES, functions + classes, strict=True):
        assert _load(where) is obj, q


def _keyword_only(qualname, where):
    func = _load(where)
    if func.__name__ in CONVENTION_EXEMPT:
        return None
    sig = inspect.signature(func)
    positional_options = [p.name for p in sig.parameters.values()
                          if p.default is not p.empty and p.name not in SYSTEM_PARTS
                          and p.kind in (p.POSITIONAL_ONLY, p.POSITIONAL_OR_KEYWORD)]
    return (f"{qualname}: options not keyword-only: {positional_options}"
            if positional_options else None)


def test_options_are_keyword_only():
    bad = _violations(FUNCTIONS, _keyword_only)
    assert not bad, "\n".join(bad)


def _accepts_any_keyword(obj) -> bool:
    target = obj.__init__ if inspect.isclass(obj) else obj
    try:
        sig = inspect.signature(target)
    except (TypeError, ValueError):
        return False
    return any(p.kind is p.VAR_KEYWORD for p in sig.parameters.values())


def _refuses_an_unknown_keyword(qualname, where):
    obj = _load(where)
    if obj.__module__ == "toolkit.friction.generated":
        return None  # sympy's formulas, positional symbols, no options; toolkit.friction checks
    if obj.__name__ in CONVENTION_EXEMPT or _accepts_any_keyword(obj):
        return None  # a **kw callable hands its options on; they are checked where used
    if inspect.isclass(obj) and not dataclasses.is_dataclass(obj) and \
            obj.__init__ is object.__init__:
        return None  # no constructor of its own
    try:
        obj(no_such_option=1)
    except ParameterError as err:
        if err.parameter != "no_such_option" or "no_such_option" not in str(err):
            return f"{qualname}: the error names {err.parameter!r}: {err}"
        return None
    except Exception as err:  # noqa: BLE001 - the rule's breach, reported with the rest
        return f"{qualname}: {type(err).__name__} instead of a ParameterError: {err}"
    return f"{qualname}: accepted no_such_option=1"


def test_an_unknown_keyword_is_a_parameter_error():
    bad = _violations(FUNCTIONS + CLASSES, _refuses_an_unknown_keyword)
    assert not bad, "\n".join(bad)


def _takes_rate_with_inputs(qualname, where):
    func = _load(where)
    params = inspect.signature(func).parameters
    if func.__name__ in INPUT_BUILDERS or "inputs" not in params:
        return None
    if "rate" in params or "rate_input" in params:
        return None
    return f"{qualname} takes inputs= but not rate="


def test_an_analysis_that_takes_inputs_takes_rate_too():
    bad = _violations(FUNCTIONS, _takes_rate_with_inputs)
    assert not bad, "\n".join(bad)


def _breaks_every_rule(x, y=1, inputs=None):  # an object for the rules' own test
    return x, y, inputs


def test_the_rules_can_fail():
    """Each rule names an object that breaks it, and the module that lacks its API."""
    where = ("tests.test_house", "_breaks_every_rule")
    assert "not keyword-only: ['y', 'inputs']" in _keyword_only("bad", where)
    assert "instead of a ParameterError" in _refuses_an_unknown_keyword("bad", where)
    assert "takes inputs= but not rate=" in _takes_rate_with_inputs("bad", where)
    assert _declares_its_api("tests.cli_helpers") == "tests.cli_helpers has no __all__"
