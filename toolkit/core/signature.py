"""One calling convention at the public boundary, refused in the toolkit's own words.

Every public function takes the system it works on first (a model, a plant or a law),
then its required quantities by name (``rate=``), and every option keyword-only. The
decorator :func:`keywords` makes a wrong call a :class:`~toolkit.errors.ParameterError`
that names the keyword and lists the ones allowed, instead of Python's ``TypeError``
about an internal ``__init__``.
"""

from __future__ import annotations

import functools
import inspect

from toolkit.errors import ParameterError, ParameterTypeError

__all__ = ["keywords"]


def _refuser(func, label: str):
    """A check of a call's keywords and positional count against ``func``'s signature."""
    sig = inspect.signature(func)
    params = list(sig.parameters.values())
    if params and params[0].name == "self":
        params = params[1:]
    if any(p.kind is p.VAR_KEYWORD for p in params):
        named = None  # a **kw function hands its options on: the callee checks them
    else:
        named = frozenset(p.name for p in params
                          if p.kind in (p.POSITIONAL_OR_KEYWORD, p.KEYWORD_ONLY))
    positional = [p.name for p in params
                  if p.kind in (p.POSITIONAL_ONLY, p.POSITIONAL_OR_KEYWORD)]
    varargs = any(p.kind is p.VAR_POSITIONAL for p in params)
    allowed = ", ".join(p.name for p in params if p.kind is not p.VAR_KEYWORD)

    def check(args, kwargs):
        if named is not None:
            unknown = [k for k in kwargs if k not in named]
            if unknown:
                raise ParameterError(
                    unknown[0], f"{label}() has no parameter {unknown[0]!r}; its "
                                f"parameters are: {allowed}")
        if not varargs and len(args) > len(positional):
            raise ParameterTypeError(
                positional[-1] if positional else label,
                f"{label}() takes {len(positional)} positional argument"
                f"{'s' if len(positional) != 1 else ''} ({', '.join(positional) or 'none'}) "
                f"but was given {len(args)}; pass the others by name")

    return check


def keywords(obj):
    """Refuse an unknown keyword, or too many positional arguments, with a
    :class:`~toolkit.errors.ParameterError` naming it (a decorator for public functions
    and for classes, whose ``__init__`` it checks).

    The signature, docstring and name are kept; a function with ``**kw`` checks only
    the positional count (its options are checked where they are used). A method
    (first parameter ``self`` or ``cls``) is checked without its instance.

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
    if inspect.isclass(obj):
        init = obj.__init__
        check = _refuser(init, obj.__name__)

        @functools.wraps(init)
        def __init__(self, *args, **kwargs):
            check(args, kwargs)
            init(self, *args, **kwargs)

        obj.__init__ = __init__
        return obj
    check = _refuser(obj, obj.__name__)
    first = next(iter(inspect.signature(obj).parameters), None)
    bound = 1 if first in ("self", "cls") else 0  # a method: its instance is not counted

    @functools.wraps(obj)
    def wrapper(*args, **kwargs):
        check(args[bound:], kwargs)
        return obj(*args, **kwargs)

    return wrapper
