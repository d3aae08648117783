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

import pytest

import toolkit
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


def _public_modules() -> list[str]:
    names = []
    for info in pkgutil.walk_packages(toolkit.__path__, "toolkit."):
        parts = info.name.split(".")
        if info.name in MOVED or any(p.startswith("_") for p in parts):
            continue
        if parts[:2] == ["toolkit", "cli"] and len(parts) > 2:
            continue  # the command line's own modules: its API is its arguments and toolkit.cli
        names.append(info.name)
    return names


PUBLIC = _public_modules()


@pytest.mark.parametrize("name", PUBLIC)
def test_every_public_module_declares_its_api(name):
    mod = importlib.import_module(name)
    assert hasattr(mod, "__all__"), f"{name} has no __all__"
    missing = [n for n in mod.__all__ if not hasattr(mod, n)]
    assert not missing, f"{name}.__all__ names what it lacks: {missing}"


def _public_objects():
    seen = {}
    for name in PUBLIC:
        mod = importlib.import_module(name)
        for n in getattr(mod, "__all__", ()):
            obj = getattr(mod, n, None)
            if (callable(obj) and getattr(obj, "__module__", "").startswith("toolkit")
                    and id(obj) not in seen):
                seen[id(obj)] = (f"{obj.__module__}.{n}", obj)
    return sorted(seen.values(), key=lambda t: t[0])


OBJECTS = _public_objects()
FUNCTIONS = [(q, o) for q, o in OBJECTS if inspect.isfunction(o)]
CLASSES = [(q, o) for q, o in OBJECTS
           if inspect.isclass(o) and not issubclass(o, (BaseException, Warning, enum.Enum))]


def test_the_walk_finds_the_api():
    assert len(FUNCTIONS) > 50 and len(CLASSES) > 20


@pytest.mark.parametrize("qualname,func", FUNCTIONS, ids=[q for q, _ in FUNCTIONS])
def test_options_are_keyword_only(qualname, func):
    if func.__name__ in CONVENTION_EXEMPT:
        return
    sig = inspect.signature(func)
    positional_options = [p.name for p in sig.parameters.values()
                          if p.default is not p.empty and p.name not in SYSTEM_PARTS
                          and p.kind in (p.POSITIONAL_ONLY, p.POSITIONAL_OR_KEYWORD)]
    assert not positional_options, f"{qualname}: options not keyword-only: {positional_options}"


def _accepts_any_keyword(obj) -> bool:
    target = obj.__init__ if inspect.isclass(obj) else obj
    try:
        sig = inspect.signature(target)
    except (TypeError, ValueError):
        return False
    return any(p.kind is p.VAR_KEYWORD for p in sig.parameters.values())


@pytest.mark.parametrize("qualname,obj", FUNCTIONS + CLASSES,
                         ids=[q for q, _ in FUNCTIONS + CLASSES])
def test_an_unknown_keyword_is_a_parameter_error(qualname, obj):
    if obj.__module__ == "toolkit.friction.generated":
        return  # sympy's formulas, positional symbols and no options; toolkit.friction checks
    if obj.__name__ in CONVENTION_EXEMPT or _accepts_any_keyword(obj):
        return  # a **kw callable hands its options on; they are checked where used
    if inspect.isclass(obj) and not dataclasses.is_dataclass(obj) and \
            obj.__init__ is object.__init__:
        return  # no constructor of its own
    with pytest.raises(ParameterError) as err:
        obj(no_such_option=1)
    assert err.value.parameter == "no_such_option"
    assert "no_such_option" in str(err.value)


@pytest.mark.parametrize("qualname,func", FUNCTIONS, ids=[q for q, _ in FUNCTIONS])
def test_an_analysis_that_takes_inputs_takes_rate_too(qualname, func):
    params = inspect.signature(func).parameters
    if func.__name__ in INPUT_BUILDERS:
        return
    if "inputs" in params:
        assert "rate" in params or "rate_input" in params, \
            f"{qualname} takes inputs= but not rate="
