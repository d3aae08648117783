"""The drives of an axis file: several drives, their gears, backlash and
counter-torque pairs (the ``[[drives]]`` tables).

An axis file (azimuth, or ``kind = "elevation"``) may describe its drives one group at a
time::

    [[drives]]
    name = "east"                 # a name, unique in the file
    count = 8                     # identical drives (wheels) of this group, >= 1
    gear_stiffness = "4.5e8 N m/rad"   # one drive's, at the wheel (default: the axis')
    backlash = "3 mdeg"           # the whole play of one mesh, at the wheel (an angle)
    bias = "800 N m"              # counter-torque per drive at the pinion (sign: flank)
    pair = "west"                 # the group whose drives each one is paired with
    bias_schedule = "constant"    # or "linear": the bias falls to 0 at bias_release
    bias_release = "3000 N m"     # per-drive servo torque at which the bias is released
    torque_limit = "9000 N m"     # one motor's torque limit, at the pinion
    mu = 0.0015                   # rolling friction of its wheels (default: the axis')

Every value is a plain number in the SI unit (N m/rad, rad, N m, 1), a text with any
unit of the right dimension (``backlash`` must carry its unit: it is an angle), or a
table ``{ value = ..., unit = ..., provenance = ..., source = ..., reason = ... }`` as
the ``[parameters]`` are (:mod:`toolkit.models.axisfile`); a value without provenance is
``assumed``. A file without ``[[drives]]`` inherits its base's (a file base); without any,
the axis has today's single lumped drive, and every number of the model is what it was.

What the model does with them (assumptions, stated here where they are made):

- The counts must add up to the axis' ``wheels`` (one drive per wheel, as the model has;
  an elevation axis's ``pinions``, whose ``gear_stiffness`` and torques are at the
  pinion, and whose groups give no ``mu``: its friction is the bearings').
- The motors of every drive move together (one lumped motor inertia, as the model's):
  every mesh has the same deflection, so the lumped gear stiffness is the drives' total
  (``gear_stiffness`` of the model becomes their mean, origin ``drives``) and drive
  ``i`` carries the share ``k_i / sum k`` of the total gear torque.
- The wheels carry equal loads: the axis' friction coefficient becomes the drives'
  count-weighted mean ``mu`` when a group gives its own (not with a ``mu`` range).
- The servo's torque is shared equally; each drive adds its bias. A pair's biases are
  of opposite sign and equal counts: with every mesh closed the biases cancel on the
  axis (they do not enter the linear loop) and keep each pinion on its flank.
- ``bias_schedule = "linear"``: the bias is ``bias (1 - |u| / bias_release)`` (0 beyond),
  ``u`` the drive's share of the servo torque; the margins take it at the largest
  ``|u|`` of their bound (:mod:`toolkit.design.drives`).
- The backlash is the play crossed once a mesh's torque changes sign; the linear model
  and the margins hold while every mesh stays closed, which is what the design checks.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import KW_ONLY, dataclass
from pathlib import Path

from toolkit.core import checks as check
from toolkit.core.checks import ParameterError
from toolkit.core.signature import keywords
from toolkit.models import axisfile
from toolkit.models.schema import PROVENANCES, Parameter

__all__ = ["DRIVE_KEYS", "SCHEDULES", "DriveGroup", "DriveArrangement", "read_drives",
           "apply_drives", "TEMPLATE"]

#: key -> (SI unit, description) of the quantities of a ``[[drives]]`` table
DRIVE_KEYS = {
    "gear_stiffness": ("N m/rad", "one drive's gearbox and pinion stiffness, at the wheel"),
    "backlash": ("rad", "the whole play of one mesh, at the wheel"),
    "bias": ("N m", "counter-torque bias per drive, at the pinion"),
    "bias_release": ("N m", "per-drive servo torque at which a linear schedule releases "
                            "the bias"),
    "torque_limit": ("N m", "one motor's torque limit, at the pinion"),
    "mu": ("1", "rolling friction coefficient of the group's wheels"),
}
#: the other keys of a ``[[drives]]`` table
_TEXT_KEYS = ("name", "count", "pair", "bias_schedule")
#: bias schedules
SCHEDULES = ("constant", "linear")
_ENTRY = ("value", "unit", "provenance", "source", "reason")

#: the commented example ``dither config template`` writes
TEMPLATE = (
    "# Drives (optional): several drives, their backlash and counter-torque pairs,",
    "# one [[drives]] table per group of identical drives; the counts add up to",
    "# `wheels`. Without it the axis has one lumped drive. For example:",
    "# [[drives]]",
    '#   name = "east"',
    "#   count = 8",
    '#   gear_stiffness = "4.5e8 N m/rad"   # one drive\'s, at the wheel',
    '#   backlash = { value = "3 mdeg", provenance = "measured", source = "feeler gauge" }',
    '#   bias = "4e4 N m"                   # counter-torque at the pinion; sign = flank',
    '#   pair = "west"',
    '#   bias_schedule = "constant"         # or "linear", with bias_release',
    '#   torque_limit = "4e5 N m"           # one motor, at the pinion',
    "# [[drives]]",
    '#   name = "west"',
    "#   count = 8",
    '#   backlash = "3 mdeg"',
    '#   bias = "-4e4 N m"',
    '#   pair = "east"',
    '#   torque_limit = "4e5 N m"',
)


@keywords
@dataclass(frozen=True)
class DriveGroup:
    """One ``[[drives]]`` table: ``count`` identical drives.

    Parameters
    ----------
    name : str
        Its name, unique in the arrangement.
    count : int
        Drives in the group, >= 1.
    gear_stiffness : Parameter
        One drive's stiffness at the wheel, N m/rad.
    backlash : Parameter or None
        One mesh's whole play at the wheel, rad (None: not given).
    bias : Parameter
        Bias torque per drive at the pinion, N m (0: none).
    torque_limit : Parameter or None
        One motor's torque limit at the pinion, N m (None: none).
    mu : Parameter
        Rolling friction coefficient of its wheels.
    pair : str
        The paired group's name ("": unpaired).
    schedule : str
        ``"constant"`` or ``"linear"`` (module text).
    release : Parameter or None
        The linear schedule's release torque, N m.
    """

    name: str
    count: int
    _: KW_ONLY
    gear_stiffness: Parameter
    backlash: Parameter | None
    bias: Parameter
    torque_limit: Parameter | None
    mu: Parameter
    pair: str = ""
    schedule: str = "constant"
    release: Parameter | None = None

    @property
    def limit(self) -> float:
        """The torque limit, N m (inf: none)."""
        return math.inf if self.torque_limit is None else float(self.torque_limit.value)

    def scheduled_bias(self, torque: float) -> float:
        """The bias (N m, signed) when the drive's share of the servo torque is ``torque``.

        Parameters
        ----------
        torque : float
            The drive's share of the servo torque, N m (its magnitude is used).
        """
        b = float(self.bias.value)
        if self.schedule == "constant":
            return b
        return b * max(0.0, 1.0 - abs(torque) / float(self.release.value))


@keywords
@dataclass(frozen=True)
class DriveArrangement:
    """The drives of an axis (``[[drives]]`` tables), as read and checked.

    Parameters
    ----------
    groups : tuple of DriveGroup
        The groups in file order.
    origin : str
        The file they were read from.
    """

    groups: tuple
    _: KW_ONLY
    origin: str = ""

    @property
    def count(self) -> int:
        """Number of drives."""
        return sum(g.count for g in self.groups)

    @property
    def total_stiffness(self) -> float:
        """The drives' gear stiffnesses added up (all meshes in parallel), N m/rad."""
        return sum(g.count * float(g.gear_stiffness.value) for g in self.groups)

    def share(self, i: int) -> float:
        """The share of the total gear torque one drive of group ``i`` carries.

        Parameters
        ----------
        i : int
            The group.
        """
        return float(self.groups[i].gear_stiffness.value) / self.total_stiffness

    @property
    def paired(self) -> bool:
        """Whether some group is in a counter-torque pair."""
        return any(g.pair for g in self.groups)

    def describe(self) -> str:
        """One line: the groups, their counts and pairs."""
        parts = []
        for g in self.groups:
            text = f"{g.name} x{g.count}"
            if g.pair:
                text += f" (paired with {g.pair})"
            parts.append(text)
        return f"{self.count} drives: " + ", ".join(parts)


def _quantity(key: str, raw, where: str, origin: str) -> Parameter:
    """One quantity of a drive table -> Parameter (SI), provenance kept."""
    si_unit = DRIVE_KEYS[key][0]
    label = f"{where}.{key}"
    unit, provenance, notes = None, "assumed", []
    if isinstance(raw, Mapping):
        extra = sorted(set(raw) - set(_ENTRY))
        if extra:
            raise ParameterError(label, f"{label}: unknown field {extra[0]!r}; allowed: "
                                        f"{', '.join(_ENTRY)}")
        if "value" not in raw:
            raise ParameterError(label, f"{label}: missing 'value'")
        unit = raw.get("unit")
        if unit is not None and not isinstance(unit, str):
            raise ParameterError(label, f"{label}: unit must be a text, got {unit!r}")
        provenance = check.choice(f"{label}.provenance", raw.get("provenance", "assumed"),
                                  PROVENANCES)
        notes = [str(raw[k]) for k in ("source", "reason") if k in raw]
        raw = raw["value"]
    if si_unit == "rad" and not isinstance(raw, str) and unit is None:
        raise ParameterError(label, f"{label} = {raw!r}: an angle needs its unit, e.g. "
                                    f"\"{raw} mdeg\" or \"{raw} urad\"")
    value = axisfile.quantity_in_si(label, raw, unit, si_unit)
    if key == "bias":
        value = check.real_scalar(label, value)
    elif not (math.isfinite(value) and value > 0):
        raise ParameterError(label, f"{label} must be > 0 {si_unit}, got {raw!r}")
    given = raw if isinstance(raw, str) else f"{raw!r}" + (f" {unit}" if unit else "")
    return Parameter(float(value), si_unit, "wheel" if key != "mu" else "wheel", provenance,
                     "; ".join(notes) or f"set in {origin}", origin=origin, given=given)


def _group(table, n: int, origin: str, params: Mapping) -> DriveGroup:
    """One ``[[drives]]`` table -> DriveGroup (its pair checked later)."""
    where = f"drives[{n}]"
    if not isinstance(table, Mapping):
        raise ParameterError(where, f"{where} must be a table, got {table!r}")
    extra = sorted(set(table) - set(DRIVE_KEYS) - set(_TEXT_KEYS))
    if extra:
        raise ParameterError(f"{where}.{extra[0]}",
                             f"{where}: unknown key {extra[0]!r}; allowed: "
                             f"{', '.join((*_TEXT_KEYS, *DRIVE_KEYS))}")
    name = table.get("name", f"drive {n + 1}")
    if not isinstance(name, str) or not name.strip():
        raise ParameterError(f"{where}.name", f"{where}.name must be a non-empty text, got "
                                              f"{name!r}")
    count = table.get("count", 1)
    if isinstance(count, bool) or not isinstance(count, int) or count < 1:
        raise ParameterError(f"{where}.count", f"{where}.count must be an integer >= 1, got "
                                               f"{count!r}")
    q = {k: _quantity(k, table[k], where, origin) for k in DRIVE_KEYS if k in table}
    pair = table.get("pair", "")
    if not isinstance(pair, str):
        raise ParameterError(f"{where}.pair", f"{where}.pair must be a group's name, got "
                                              f"{pair!r}")
    schedule = check.choice(f"{where}.bias_schedule", table.get("bias_schedule", "constant"),
                            SCHEDULES)
    if schedule == "linear" and "bias_release" not in q:
        raise ParameterError(f"{where}.bias_release", f"{where}: bias_schedule = \"linear\" "
                                                      f"needs bias_release (a torque)")
    zero = Parameter(0.0, "N m", "wheel", "assumed", "no bias", origin=origin)
    return DriveGroup(name=name.strip(), count=count,
                      gear_stiffness=q.get("gear_stiffness", params["gear_stiffness"]),
                      backlash=q.get("backlash"), bias=q.get("bias", zero),
                      torque_limit=q.get("torque_limit"), mu=q.get("mu", params["mu"]),
                      pair=pair.strip(), schedule=schedule, release=q.get("bias_release"))


def _check_pairs(groups: tuple) -> None:
    names = [g.name for g in groups]
    for i, g in enumerate(groups):
        if names.count(g.name) > 1:
            raise ParameterError(f"drives[{i}].name", f"drives[{i}].name = {g.name!r} is "
                                                      f"given twice; names must be unique")
    by_name = dict(zip(names, groups, strict=True))
    for i, g in enumerate(groups):
        if g.pair and (g.pair not in by_name or by_name[g.pair] is g):
            key = f"drives[{i}].pair"
            raise ParameterError(key, f"{key} = {g.pair!r}: no other group of that name; "
                                      f"groups: {', '.join(names)}")
    for i, g in enumerate(groups):
        if not g.pair:
            continue
        key = f"drives[{i}].pair"
        other = by_name[g.pair]
        if other.pair != g.name:
            raise ParameterError(key, f"{key} = {g.pair!r}, but {g.pair!r} is paired with "
                                      f"{other.pair or 'nothing'!r}; a pair names each other")
        if other.count != g.count:
            raise ParameterError(key, f"{key}: a pair's groups need equal counts, got "
                                      f"{g.count} and {other.count}")
        b1, b2 = float(g.bias.value), float(other.bias.value)
        if not (b1 * b2 < 0):
            raise ParameterError(f"drives[{i}].bias",
                                 f"drives[{i}].bias: the paired groups {g.name!r} and "
                                 f"{other.name!r} need biases of opposite signs, got "
                                 f"{b1:g} N m and {b2:g} N m")


def _tables(path: Path, depth: int = 0):
    """The ``drives`` tables of an axis file or of the nearest file base holding some,
    and the file they come from."""
    table = axisfile._read_toml(str(path.resolve()), path.stat().st_mtime)
    raw = table.get("drives")
    if raw is not None:
        if isinstance(raw, Mapping):
            raw = [raw]
        if not isinstance(raw, list) or not raw:
            raise ParameterError("drives", f"drives must be one or more [[drives]] tables, "
                                           f"got {raw!r}")
        return raw, path
    base = table.get("base")
    if (isinstance(base, str) and base.strip() not in axisfile.BUILTIN_BASES
            and depth < axisfile.MAX_BASE_CHAIN):
        bpath = path.parent / base.strip()
        if bpath.is_file():
            return _tables(bpath, depth + 1)
    return None, path


@keywords
def read_drives(path, params: Mapping, *, count_key: str = "wheels") -> DriveArrangement | None:
    """The drives of an axis file (module text), checked against its parameters.

    Parameters
    ----------
    path : str or os.PathLike
        The axis file (already read by :func:`toolkit.models.axisfile.load`).
    params : mapping of str -> Parameter
        Its resolved parameters (``wheels``, ``gear_stiffness`` and ``mu`` are the
        defaults and the check of the counts).
    count_key : str
        The parameter the counts must add up to: ``"wheels"`` (an azimuth axis, one
        drive a wheel) or ``"pinions"`` (an elevation axis, whose friction is its
        bearings': a group may not give its own ``mu``).

    Returns
    -------
    DriveArrangement or None
        None for a file (and bases) without ``[[drives]]``.
    """
    raw, where = _tables(Path(path))
    if raw is None:
        return None
    origin = where.name
    groups = tuple(_group(t, n, origin, params) for n, t in enumerate(raw))
    _check_pairs(groups)
    total = sum(g.count for g in groups)
    wheels = int(params[count_key].value)
    if total != wheels:
        raise ParameterError("drives", f"drives: the groups' counts add up to {total}, the "
                                       f"axis has {count_key} = {wheels} (one drive per "
                                       f"{count_key.removesuffix('s')}); make them agree")
    if count_key == "pinions" and any(g.mu is not params["mu"] for g in groups):
        raise ParameterError("drives", "drives: an elevation axis's friction is its "
                                       "bearings' (mu in [parameters]); a drive group "
                                       "gives no mu of its own")
    if any(g.mu is not params["mu"] for g in groups) and params["mu"].ranged:
        raise ParameterError("drives", "drives: a group's own mu cannot be combined with a "
                                       "mu range in [parameters]; give one or the other")
    return DriveArrangement(groups=groups, origin=origin)


@keywords
def apply_drives(params: Mapping, arrangement: DriveArrangement | None) -> dict:
    """The parameters of the lumped model with the drives' gears and wheels (module text).

    Parameters
    ----------
    params : mapping of str -> Parameter
        The file's resolved parameters.
    arrangement : DriveArrangement or None
        Its drives (None: the parameters are returned unchanged).

    Returns
    -------
    dict
        ``gear_stiffness`` the drives' mean and ``mu`` their count-weighted mean (each
        only where a group gives its own), origin ``drives``; the rest as given.
    """
    out = dict(params)
    if arrangement is None:
        return out
    n = arrangement.count
    for key in ("gear_stiffness", "mu"):
        own = [getattr(g, key) for g in arrangement.groups]
        if all(p is params[key] for p in own):
            continue  # no group gives its own: the axis' value, bit for bit
        mean = sum(g.count * float(getattr(g, key).value) for g in arrangement.groups) / n
        provs = {p.provenance for p in own}
        old = params[key]
        out[key] = Parameter(mean, old.unit, old.coordinate,
                             provs.pop() if len(provs) == 1 else "assumed",
                             f"mean of the drives' ({arrangement.describe()})",
                             origin=f"drives ({arrangement.origin})")
    return out
