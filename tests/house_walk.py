"""The public modules, functions and classes of a package, found from its source alone.

tests/test_house.py parametrises over them; reading the source (``ast``) rather than
importing every module keeps the suite's collection from loading python-control,
scipy.signal, matplotlib and numba. The walk follows what an import would do:

- modules: the order of ``pkgutil.walk_packages`` (each directory's entries sorted,
  a package's submodules right after it; a directory without ``__init__.py`` is no
  package);
- a module's API: its ``__all__`` (list or tuple literals, ``+=`` and ``*NAME`` of a
  module-level tuple);
- a name: a ``def`` or ``class`` of the module, an ``import`` from another module
  (followed to where it is defined), an alias ``a = b``, or a name a module-level
  ``__getattr__`` hands on to another module (``if name in NAMES: from P import M``);
- a qualified name: ``<module>.<exported name>`` with the module an object's
  ``__module__`` names (the defining module, unless it sets ``X.__module__``);
- a ``def`` decorated by numba or a cache is not a function (``inspect.isfunction`` is
  false for a dispatcher or an ``lru_cache`` wrapper); a class is left out when it
  derives an exception, a warning or an enum, as the import walk leaves it out.

test_house.test_the_walk_finds_the_api checks that this walk and the import walk agree.
"""

from __future__ import annotations

import ast
import builtins
import dataclasses
from functools import cache
from pathlib import Path

__all__ = ["modules", "public_objects", "Found"]

#: decorators whose result is no plain function
NOT_FUNCTION = {"njit", "jit", "vectorize", "guvectorize", "cache", "lru_cache",
                "cached_property", "property"}
#: bases (outside the package) that make a class an exception, a warning or an enum
EXCLUDED_BASES = {n for n, v in vars(builtins).items()
                  if isinstance(v, type) and issubclass(v, BaseException)}
EXCLUDED_BASES |= {"Enum", "IntEnum", "StrEnum", "Flag", "IntFlag", "enum.Enum",
                   "enum.IntEnum", "enum.StrEnum", "enum.Flag", "enum.IntFlag"}


@dataclasses.dataclass(frozen=True)
class Found:
    """A public callable: where it is defined, where it is exported and what it is."""

    qualname: str  #: ``<defining module>.<exported name>``, as the import walk names it
    module: str  #: the module whose ``__all__`` exports it first
    name: str  #: the name it is exported under
    kind: str  #: "function", "class" or "other"


def modules(path: Path, prefix: str) -> list[str]:
    """Module names under the package at ``path`` in ``pkgutil.walk_packages`` order."""
    out = []
    for entry in sorted(p.name for p in path.iterdir()):
        full = path / entry
        if full.is_dir():
            if "." in entry or not (full / "__init__.py").exists():
                continue
            out.append(f"{prefix}.{entry}")
            out.extend(modules(full, f"{prefix}.{entry}"))
        elif entry.endswith(".py") and entry != "__init__.py" and entry.count(".") == 1:
            out.append(f"{prefix}.{entry[:-3]}")
    return out


def _header_end(lines: list[str], start: int) -> int:
    """The index of the line that ends the ``def``/``class`` header starting at ``start``."""
    depth = 0
    for i in range(start, len(lines)):
        code = lines[i].split("#", 1)[0].rstrip()
        depth += sum(code.count(c) for c in "([{") - sum(code.count(c) for c in ")]}")
        if depth <= 0 and code.endswith(":"):
            return i
    return len(lines) - 1


def skeleton(text: str) -> str:
    """The module's source with the bodies of its top-level functions and classes cut to
    ``...`` (``__getattr__`` kept whole): what the walk reads, parsed in a fraction of the
    time the whole source takes (a function body is most of a module)."""
    lines = text.splitlines()
    out, i = [], 0
    while i < len(lines):
        line = lines[i]
        head = line.startswith(("def ", "class ", "async def "))
        if not head or line.startswith("def __getattr__"):
            out.append(line)
            i += 1
            continue
        end = _header_end(lines, i)
        out.extend(lines[i:end + 1])
        out.append("    ...")
        i = end + 1
        while i < len(lines) and (not lines[i].strip() or lines[i][0] in " \t#"):
            i += 1  # the body: every line up to the next one at the margin
    return "\n".join(out) + "\n"


class _Source:
    def __init__(self, root: Path):
        self.root = root

    def file(self, module: str) -> Path | None:
        base = self.root.joinpath(*module.split("."))
        if (base / "__init__.py").exists():
            return base / "__init__.py"
        return base.with_suffix(".py") if base.with_suffix(".py").exists() else None

    @cache  # noqa: B019 (one walk per process)
    def tree(self, module: str):
        f = self.file(module)
        if f is None:
            return None
        text = f.read_text()
        try:
            return ast.parse(skeleton(text))
        except SyntaxError:  # a layout the skeleton does not know: the whole source
            return ast.parse(text)

    def is_package(self, module: str) -> bool:
        f = self.file(module)
        return f is not None and f.name == "__init__.py"


def _absolute(module: str, node: ast.ImportFrom, package: bool) -> str:
    if not node.level:
        return node.module
    parts = module.split(".")
    base = parts if package else parts[:-1]
    base = base[:len(base) - node.level + 1]
    return ".".join(base + ([node.module] if node.module else []))


def _literal_names(node, consts) -> list[str]:
    if isinstance(node, (ast.List, ast.Tuple)):
        out = []
        for e in node.elts:
            if isinstance(e, ast.Starred):
                out.extend(consts[e.value.id])
            else:
                out.append(e.value)
        return out
    if isinstance(node, ast.BinOp):
        return _literal_names(node.left, consts) + _literal_names(node.right, consts)
    raise ValueError(f"__all__ not a literal: {ast.dump(node)}")


def _all(tree) -> list[str]:
    consts, names = {}, None
    for node in tree.body:
        if isinstance(node, (ast.Assign, ast.AnnAssign)):
            targets = node.targets if isinstance(node, ast.Assign) else [node.target]
            for t in targets:
                if isinstance(t, ast.Name) and t.id == "__all__":
                    names = _literal_names(node.value, consts)
                elif isinstance(t, ast.Name) and isinstance(node.value, (ast.List, ast.Tuple)):
                    try:
                        consts[t.id] = _literal_names(node.value, consts)
                    except (ValueError, KeyError, AttributeError):
                        pass
        elif isinstance(node, ast.AugAssign) and getattr(node.target, "id", "") == "__all__":
            names = names + _literal_names(node.value, consts)
    return names or []


def _decorator_name(d) -> str:
    d = d.func if isinstance(d, ast.Call) else d
    return d.attr if isinstance(d, ast.Attribute) else getattr(d, "id", "")


def _dotted(node) -> str:
    if isinstance(node, ast.Attribute):
        return f"{_dotted(node.value)}.{node.attr}"
    if isinstance(node, ast.Subscript):
        return _dotted(node.value)
    return getattr(node, "id", "?")


class _Resolver:
    def __init__(self, root: Path, package: str):
        self.src = _Source(root)
        self.package = package

    def resolve(self, module: str, name: str, depth: int = 0):
        """``(defining module, name, node)`` of ``module.name``; node None outside."""
        if not module.startswith(self.package) or depth > 20:
            return (module, name, None)
        tree = self.src.tree(module)
        if tree is None:  # a submodule, not an attribute
            return (module, name, None)
        for node in reversed(tree.body):  # the last binding wins
            found = self._binding(module, node, name, depth)
            if found is not None:
                return found
        getattr_ = next((n for n in tree.body if isinstance(n, ast.FunctionDef)
                         and n.name == "__getattr__"), None)
        if getattr_ is not None:
            found = self._lazy(module, tree, getattr_, name, depth)
            if found is not None:
                return found
        if self.src.file(f"{module}.{name}") is not None:
            return (f"{module}.{name}", None, "module")
        return (module, name, None)

    def _binding(self, module, node, name, depth):
        if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef, ast.ClassDef)) \
                and node.name == name:
            return (module, name, node)
        if isinstance(node, ast.ImportFrom):
            for a in node.names:
                if (a.asname or a.name) == name:
                    src = _absolute(module, node, self.src.is_package(module))
                    return self.resolve(src, a.name, depth + 1)
        if isinstance(node, ast.Import):
            for a in node.names:
                if (a.asname or a.name.split(".")[0]) == name:
                    return (a.name, None, "module")
        if isinstance(node, ast.Assign) and any(
                isinstance(t, ast.Name) and t.id == name for t in node.targets):
            if isinstance(node.value, ast.Name):
                return self.resolve(module, node.value.id, depth + 1)
            return (module, name, node)
        return None

    def _lazy(self, module, tree, getattr_, name, depth):
        consts = {}
        for node in tree.body:
            if isinstance(node, ast.Assign) and isinstance(node.value, (ast.List, ast.Tuple)):
                for t in node.targets:
                    if isinstance(t, ast.Name):
                        try:
                            consts[t.id] = _literal_names(node.value, consts)
                        except (ValueError, KeyError, AttributeError):
                            pass
        for node in ast.walk(getattr_):
            if not (isinstance(node, ast.If) and isinstance(node.test, ast.Compare)
                    and isinstance(node.test.ops[0], ast.In)):
                continue
            names = consts.get(getattr(node.test.comparators[0], "id", ""), ())
            if name not in names:
                continue
            for stmt in node.body:
                if isinstance(stmt, ast.ImportFrom) and len(stmt.names) == 1:
                    src = _absolute(module, stmt, self.src.is_package(module))
                    return self.resolve(f"{src}.{stmt.names[0].name}", name, depth + 1)
        return None

    def kind(self, module, node) -> str:
        if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef)):
            if any(_decorator_name(d) in NOT_FUNCTION for d in node.decorator_list):
                return "other"
            return "function"
        if isinstance(node, ast.ClassDef):
            return "excluded" if self._excluded(module, node) else "class"
        return "other"

    def _excluded(self, module, node, depth=0) -> bool:
        for base in node.bases:
            dotted = _dotted(base)
            if dotted in EXCLUDED_BASES:
                return True
            head, _, attr = dotted.rpartition(".")
            if head:  # module.Class: resolve the module name, then the class in it
                mod, _, kind = self.resolve(module, head.split(".")[0])
                if kind != "module":
                    continue
                where = mod + head[len(head.split(".")[0]):]
                defmod, name, bnode = self.resolve(where, attr)
                if bnode is None and attr in {n.split(".")[-1] for n in EXCLUDED_BASES}:
                    return True
            else:
                defmod, name, bnode = self.resolve(module, dotted)
                if bnode is None and name in EXCLUDED_BASES:
                    return True
            if isinstance(bnode, ast.ClassDef) and depth < 20 and \
                    self._excluded(defmod, bnode, depth + 1):
                return True
        return False


def _module_overrides(tree) -> dict[str, str]:
    """Names whose ``__module__`` the module sets (``X.__module__ = "..."``, also in a
    ``for X in (A, B): ...`` loop), and the module each is given."""
    out = {}
    for node in tree.body:
        loop = isinstance(node, ast.For) and isinstance(node.iter, (ast.Tuple, ast.List))
        for stmt in (node.body if loop else [node]):
            if not isinstance(stmt, ast.Assign) or not isinstance(stmt.value, ast.Constant):
                continue
            for t in stmt.targets:
                if isinstance(t, ast.Attribute) and t.attr == "__module__" and \
                        isinstance(t.value, ast.Name):
                    if loop and t.value.id == getattr(node.target, "id", None):
                        out.update({e.id: stmt.value.value for e in node.iter.elts
                                    if isinstance(e, ast.Name)})
                    elif not loop:
                        out[t.value.id] = stmt.value.value
    return out


def public_objects(root: Path, public: list[str], package: str = "toolkit") -> list[Found]:
    """Every callable the public modules export, once each, sorted by qualified name.

    Parameters
    ----------
    root : Path
        The directory that holds the package.
    public : list of str
        The public modules, in the walk's order (the first module to export an object
        names it).
    package : str
        The package's name: objects defined outside it are left out.
    """
    resolver = _Resolver(root, package)
    seen = {}
    for module in public:
        tree = resolver.src.tree(module)
        for n in _all(tree):
            defmod, name, node = resolver.resolve(module, n)
            if not isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef, ast.ClassDef)):
                continue  # a constant, a submodule or an object from outside the package
            key = (defmod, name)
            if key not in seen:
                named = _module_overrides(resolver.src.tree(defmod)).get(name, defmod)
                seen[key] = Found(f"{named}.{n}", module, n, resolver.kind(defmod, node))
    return sorted(seen.values(), key=lambda f: f.qualname)
