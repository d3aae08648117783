"""The report cache's data format: values as JSON plus raw array bytes, never code.

:func:`dumps` turns a value into bytes: a JSON document describing its structure, a
newline, then the bytes of its numpy arrays one after the other. :func:`loads` turns
them back. What can be stored is fixed:

- ``None``, ``bool``, ``int``, ``float`` (NaN and infinities included), ``complex``,
  ``str``, ``bytes``;
- ``list``, ``tuple`` and ``dict`` (any storable keys, insertion order kept);
- numpy arrays and scalars of boolean, integer, float and complex types (never
  ``object``), bit for bit, with their byte order and shape;
- the dataclasses and enums of the toolkit listed in :data:`REGISTRY`, by qualified
  name: a dataclass is rebuilt from its fields (each field set, nothing called), an enum
  from its value.

Anything else (another class, a function, an object array) cannot be stored
(:class:`NotStorable`), and a document naming anything else, or not of this form, is
refused (:class:`NotLoadable`): reading a record builds only these types, so a record
cannot run code whatever it holds.
"""

from __future__ import annotations

import base64
import dataclasses
import enum
import json
import math

import numpy as np

from toolkit.analysis.results import CriticalRate, LimitCycle, Motion, Orbit
from toolkit.analysis.simulated import SimulatedCycle
from toolkit.design.law_validation import LawCheck
from toolkit.design.results import (
    Conflict,
    Constraint,
    DitherDesign,
    Relaxation,
    WaveformVerdict,
)
from toolkit.design.validation import Validation
from toolkit.friction.karnopp import Karnopp
from toolkit.friction.laws import LuGre, Stribeck
from toolkit.models.budget import BudgetPart, ErrorBudget
from toolkit.simulation.results import BatchSummary, SimulationResult, WindowSummary
from toolkit.studies.sweeps import Robustness
from toolkit.studies.table import Table

__all__ = ["REGISTRY", "NotStorable", "NotLoadable", "qualified_name", "dumps", "loads"]


def qualified_name(cls: type) -> str:
    """``module.QualName`` of a class, as :data:`REGISTRY` names it."""
    return f"{cls.__module__}.{cls.__qualname__}"


#: the classes a record may name: qualified name -> class (dataclasses and enums only)
REGISTRY: dict[str, type] = {qualified_name(c): c for c in (
    Motion, Orbit, LimitCycle, CriticalRate, SimulatedCycle, SimulationResult, WindowSummary,
    BatchSummary, Constraint, Relaxation, Conflict, WaveformVerdict, DitherDesign, Validation,
    LawCheck, Karnopp, Stribeck, LuGre, Robustness, Table, BudgetPart, ErrorBudget)}

#: numpy kinds stored: boolean, signed and unsigned integer, float, complex
_KINDS = "biufc"


class NotStorable(TypeError):
    """A value the format cannot represent (the report then computes it each build)."""


class NotLoadable(ValueError):
    """A document that is not of this format or names a type outside :data:`REGISTRY`."""


class _Writer:
    def __init__(self):
        self.chunks: list[bytes] = []
        self.size = 0

    def array(self, a: np.ndarray) -> list:
        if a.dtype.kind not in _KINDS or a.dtype.hasobject or a.dtype.fields is not None:
            raise NotStorable(f"an array of dtype {a.dtype} cannot be stored")
        raw = np.ascontiguousarray(a).tobytes()
        ref = [a.dtype.str, list(a.shape), self.size, len(raw)]
        self.chunks.append(raw)
        self.size += len(raw)
        return ref

    def dataclass(self, obj) -> dict:
        cls = type(obj)
        name = qualified_name(cls)
        if REGISTRY.get(name) is not cls:
            raise NotStorable(f"an object of class {name} cannot be stored")
        fields = [f.name for f in dataclasses.fields(obj)]
        extra = set(getattr(obj, "__dict__", {})) - set(fields)
        if extra:  # state beyond the fields would be lost
            raise NotStorable(f"{name} holds attributes beyond its fields: {sorted(extra)}")
        return {"$dc": [name, [[f, self.value(getattr(obj, f))] for f in fields]]}

    def value(self, v):
        t = type(v)
        if v is None or t in (bool, int, str):
            return v
        if t is float:
            return v if math.isfinite(v) else {"$float": repr(v)}
        if t is complex:
            return {"$complex": [self.value(v.real), self.value(v.imag)]}
        if t is bytes:
            return {"$bytes": base64.b64encode(v).decode("ascii")}
        if t is list:
            return [self.value(x) for x in v]
        if t is tuple:
            return {"$tuple": [self.value(x) for x in v]}
        if t is dict:
            return {"$dict": [[self.value(k), self.value(x)] for k, x in v.items()]}
        if t is np.ndarray:
            return {"$nd": self.array(v)}
        if isinstance(v, np.generic):
            return {"$np": self.array(np.asarray(v))}
        if isinstance(v, enum.Enum):
            name = qualified_name(t)
            if REGISTRY.get(name) is not t:
                raise NotStorable(f"an enum of class {name} cannot be stored")
            return {"$enum": [name, self.value(v.value)]}
        if dataclasses.is_dataclass(v) and not isinstance(v, type):
            return self.dataclass(v)
        raise NotStorable(f"an object of type {qualified_name(t)} cannot be stored")


def dumps(value) -> bytes:
    """The bytes of ``value`` in this format.

    Raises
    ------
    NotStorable
        For a value (or a part of it) outside what the format holds.
    """
    w = _Writer()
    try:
        doc = json.dumps(w.value(value), separators=(",", ":"), allow_nan=False)
    except RecursionError:
        raise NotStorable("the value is nested too deeply") from None
    return doc.encode() + b"\n" + b"".join(w.chunks)


class _Reader:
    def __init__(self, blob: bytes):
        self.blob = blob

    def array(self, ref) -> np.ndarray:
        if not (isinstance(ref, list) and len(ref) == 4 and isinstance(ref[0], str)
                and isinstance(ref[1], list)
                and all(type(n) is int and n >= 0 for n in [*ref[1], ref[2], ref[3]])):
            raise NotLoadable("malformed array reference")
        try:
            dtype = np.dtype(ref[0])
        except TypeError:
            raise NotLoadable(f"unknown array dtype {ref[0]!r}") from None
        if dtype.kind not in _KINDS or dtype.hasobject or dtype.fields is not None:
            raise NotLoadable(f"array dtype {ref[0]!r} is not allowed")
        shape, offset, nbytes = tuple(ref[1]), ref[2], ref[3]
        count = math.prod(shape)
        if count * dtype.itemsize != nbytes or offset + nbytes > len(self.blob):
            raise NotLoadable("array bytes out of place")
        flat = np.frombuffer(self.blob, dtype=dtype, count=count, offset=offset)
        return flat.reshape(shape).copy()

    def dataclass(self, body):
        if not (isinstance(body, list) and len(body) == 2 and isinstance(body[1], list)):
            raise NotLoadable("malformed dataclass")
        cls = REGISTRY.get(body[0]) if isinstance(body[0], str) else None
        if cls is None or not dataclasses.is_dataclass(cls):
            raise NotLoadable(f"class {body[0]!r} is not one the cache may hold")
        pairs = body[1]
        if not all(isinstance(p, list) and len(p) == 2 for p in pairs):
            raise NotLoadable("malformed dataclass fields")
        names = [f.name for f in dataclasses.fields(cls)]
        if [p[0] for p in pairs] != names:
            raise NotLoadable(f"the fields of {body[0]} do not match its class")
        obj = object.__new__(cls)
        for name, v in pairs:  # as unpickling does: no __init__, no __post_init__
            object.__setattr__(obj, name, self.value(v))
        return obj

    def enum(self, body):
        if not (isinstance(body, list) and len(body) == 2):
            raise NotLoadable("malformed enum")
        cls = REGISTRY.get(body[0]) if isinstance(body[0], str) else None
        if cls is None or not issubclass(cls, enum.Enum):
            raise NotLoadable(f"enum {body[0]!r} is not one the cache may hold")
        try:
            return cls(self.value(body[1]))
        except ValueError:
            raise NotLoadable(f"{body[1]!r} is not a value of {body[0]}") from None

    def tagged(self, tag: str, body):
        if tag == "$float" and body in ("nan", "inf", "-inf"):
            return float(body)
        if tag == "$complex" and isinstance(body, list) and len(body) == 2:
            re, im = (self.value(x) for x in body)
            if type(re) is float and type(im) is float:
                return complex(re, im)
        if tag == "$bytes" and isinstance(body, str):
            try:
                return base64.b64decode(body.encode("ascii"), validate=True)
            except ValueError:
                raise NotLoadable("malformed bytes") from None
        if tag == "$tuple" and isinstance(body, list):
            return tuple(self.value(x) for x in body)
        if tag == "$dict" and isinstance(body, list):
            if not all(isinstance(p, list) and len(p) == 2 for p in body):
                raise NotLoadable("malformed dict")
            return {self.value(k): self.value(x) for k, x in body}
        if tag == "$nd":
            return self.array(body)
        if tag == "$np":
            a = self.array(body)
            if a.shape != ():
                raise NotLoadable("a numpy scalar with a shape")
            return a[()]
        if tag == "$enum":
            return self.enum(body)
        if tag == "$dc":
            return self.dataclass(body)
        raise NotLoadable(f"unknown or malformed entry {tag!r}")

    def value(self, v):
        if v is None or type(v) in (bool, int, float, str):
            return v
        if type(v) is list:
            return [self.value(x) for x in v]
        if type(v) is dict and len(v) == 1:
            ((tag, body),) = v.items()
            return self.tagged(tag, body)
        raise NotLoadable("a JSON object that is not a tagged value")


def _no_constant(name: str):
    raise NotLoadable(f"a bare {name} in the document")


def loads(data: bytes):
    """The value whose bytes :func:`dumps` wrote.

    Raises
    ------
    NotLoadable
        For bytes not of this form, or naming a type outside :data:`REGISTRY`.
    """
    doc, sep, blob = data.partition(b"\n")
    if not sep:
        raise NotLoadable("no structure line")
    try:
        tree = json.loads(doc.decode("utf-8"), parse_constant=_no_constant)
        return _Reader(blob).value(tree)
    except (UnicodeDecodeError, json.JSONDecodeError):
        raise NotLoadable("the structure is not JSON") from None
    except RecursionError:
        raise NotLoadable("the structure is nested too deeply") from None
    except NotLoadable:
        raise
    except (TypeError, ValueError) as exc:  # an unhashable dict key, an impossible shape
        raise NotLoadable(f"malformed structure ({type(exc).__name__})") from None
