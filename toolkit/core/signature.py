"""One calling convention at the public boundary, refused in the toolkit's own words.

Every public function takes the system it works on first (a model, a plant or a law),
then its required quantities by name (``rate=``), and every option keyword-only. The
decorator :func:`keywords` makes a wrong call a :class:`~toolkit.errors.ParameterError`
that names the keyword and lists the ones allowed, instead of Python's ``TypeError``
about an internal ``__init__``.
"""

from __future__ import annotations

import functools

from toolkit.errors import ParameterError, ParameterTypeError

__all__ = ["keywords"]


#: flags of a code object: it takes ``*args``, ``**kwargs`` (:mod:`inspect`'s CO_VARARGS,
#: CO_VARKEYWORDS, which the language fixes)
_VARARGS, _VARKEYWORDS = 0x04, 0x08


def _parameters(func) -> list[tuple[str, str]]:
    """``func``'s parameters as ``(name, kind)``, in the order of its signature; kind one
    of ``"positional"`` (positional-only or positional-or-keyword, flagged
    ``"positional only"`` for the former), ``"varargs"``, ``"keyword"``, ``"varkw"``.

    Read from the code object (``inspect`` is not imported: it costs the command line's
    start a module it otherwise never needs); a callable without one (a builtin) goes
    through :func:`inspect.signature`, as does one that sets its ``__signature__``."""
    f = func
    while hasattr(f, "__wrapped__"):  # as inspect.signature: the wrapped function's
        f = f.__wrapped__
    code = getattr(f, "__code__", None)
    if code is None or getattr(func, "__signature__", None) is not None:
        import inspect

        kinds = {inspect.Parameter.POSITIONAL_ONLY: "positional only",
                 inspect.Parameter.POSITIONAL_OR_KEYWORD: "positional",
                 inspect.Parameter.VAR_POSITIONAL: "varargs",
                 inspect.Parameter.KEYWORD_ONLY: "keyword",
                 inspect.Parameter.VAR_KEYWORD: "varkw"}
        return [(p.name, kinds[p.kind]) for p in inspect.signature(func).parameters.values()]
    names = code.co_varnames
    n_pos, n_kw = code.co_argcount, code.co_kwonlyargcount
    out = [(n, "positional only" if i < code.co_posonlyargcount else "positional")
           for i, n in enumerate(names[:n_pos])]
    i = n_pos + n_kw
    if code.co_flags & _VARARGS:
        out.append((names[i], "varargs"))
        i += 1
    out += [(n, "keyword") for n in names[n_pos:n_pos + n_kw]]
    if code.co_flags & _VARKEYWORDS:
        out.append((names[i], "varkw"))
    return out


def _refuser(func, label: str):
    """A check of a call's keywords and positional count against ``func``'s signature:
    ``check(args, kwargs)`` returns the refusal (a :class:`~toolkit.errors.ParameterError`)
    of a wrong call, None for a right one."""
    params = _parameters(func)
    if params and params[0][0] == "self":
        params = params[1:]
    if any(kind == "varkw" for _, kind in params):
        named = None  # a **kw function hands its options on: the callee checks them
    else:
        named = frozenset(n for n, kind in params if kind in ("positional", "keyword"))
    positional = [n for n, kind in params if kind.startswith("positional")]
    varargs = any(kind == "varargs" for _, kind in params)
    allowed = ", ".join(n for n, kind in params if kind != "varkw")

    def check(args, kwargs):
        if named is not None:
            unknown = [k for k in kwargs if k not in named]
            if unknown:
                return ParameterError(
                    unknown[0], f"{label}() has no parameter {unknown[0]!r}; its "
                                f"parameters are: {allowed}")
        if not varargs and len(args) > len(positional):
            return ParameterTypeError(
                positional[-1] if positional else label,
                f"{label}() takes {len(positional)} positional argument"
                f"{'s' if len(positional) != 1 else ''} ({', '.join(positional) or 'none'}) "
                f"but was given {len(args)}; pass the others by name")
        return None

    return check


def _refused(check, args, kwargs) -> None:
    """Raise the refusal of a call that raised ``TypeError``, if the call itself was
    wrong; otherwise return (the caller raises its error again: a ``TypeError`` from
    inside the function is not the call's)."""
    refusal = check(args, kwargs)
    if refusal is not None:
        raise refusal from None


def keywords(obj):
    """Refuse an unknown keyword, or too many positional arguments, with a
    :class:`~toolkit.errors.ParameterError` naming it (a decorator for public functions
    and for classes, whose ``__init__`` it checks).

    The signature, docstring and name are kept; a function with ``**kw`` checks only
    the positional count (its options are checked where they are used). A method
    (first parameter ``self`` or ``cls``) is checked without its instance. The check
    runs only when the call raises ``TypeError`` (a call Python refuses raises it before
    the function's body runs), so that a right call costs one frame more and nothing
    else: the checked helpers are called millions of times in a design run.

    Parameters
    ----------
    obj : function or class
        What to check: a function, or a class (its ``__init__``).

    Examples
    --------
    >>> from toolkit.core.signature import keywords
    >>> from toolkit.errors import ParameterError
    >>> @keywords
    ... def track(model, *, rate, duration=40.0):
    ...     return rate * duration
    >>> try:
    ...     track("axis", rate=1e-3, durration=10)
    ... except ParameterError as err:
    ...     print(err.parameter, "|", err)
    durration | track() has no parameter 'durration'; its parameters are: model, rate, duration
    """
    if isinstance(obj, type):
        init = obj.__init__
        check = _refuser(init, obj.__name__)

        @functools.wraps(init)
        def __init__(self, *args, **kwargs):
            try:
                init(self, *args, **kwargs)
            except TypeError:
                _refused(check, args, kwargs)
                raise

        obj.__init__ = __init__
        return obj
    check = _refuser(obj, obj.__name__)
    first = next(iter(_parameters(obj)), (None, None))[0]
    bound = 1 if first in ("self", "cls") else 0  # a method: its instance is not counted

    @functools.wraps(obj)
    def wrapper(*args, **kwargs):
        try:
            return obj(*args, **kwargs)
        except TypeError:
            _refused(check, args[bound:], kwargs)
            raise

    return wrapper
