"""An elevation axis: pinions on a bull gear, elevation bearings with friction, gravity
unbalance, the structure's elevation modes and the same servo as the azimuth axis.

:func:`elevation100` is a representative 100-m class elevation axis
(``toolkit/models/data/elevation100.toml``, every parameter's provenance and source in
the file); :func:`from_toml` loads an axis file with ``kind = "elevation"``;
:func:`load_axis` loads an axis file of either kind. The model is a
:class:`toolkit.models.telescope.TelescopeModel` of another topology: its closed loop
has the inputs and outputs of the plant convention (``friction``, ``rate``, ``dither``;
``velocity``, ``elevation_error``, ``cross_elevation_error``, ``encoder_error``,
``pinion_torque``, ``pinion_angle``, ``pinion_rate``), its declared error output is
``elevation_error`` (:attr:`ElevationModel.error_output`), so that the dither design
minimises the elevation error, and the limit-cycle analyses, the simulator and the
design take it as they take an azimuth model.

The model, in the elevation coordinate (angles and rates of the elevation axis; a
pinion turns ``bull_gear_radius / pinion_radius`` times as fast, a motor ``gear_ratio``
times as fast as its pinion):

- *Motors* (all ``pinions`` lumped, inertia ``Jm = pinions motor_inertia N^2`` with
  ``N = gear_ratio bull_gear_radius / pinion_radius``) drive the elevation structure
  through the pinion meshes on the bull gear, a spring ``pinions gear_stiffness
  (bull_gear_radius / pinion_radius)^2`` with damping (``gear_stiffness`` is one
  drive's, at its pinion).
- *Structure*: the rigid tipping structure ``elevation_inertia``, on the elevation
  bearings, which carry the friction (Karnopp law, ``Tc = mu bearing_radius
  elevating_mass gravity``, ``Ts = a Tc``, read at the bearing rate, the elevation rate),
  plus flexible modes driven at the bull gear as the azimuth model's are at the trucks:
  mode i adds ``q_i`` to the bull gear's rotation, with effective modal inertia
  ``elevation_inertia / mode_participation_i``.
- *Gravity unbalance*: the elevating mass's centre of gravity lies ``unbalance_offset``
  from the elevation axis along the boresight, a load torque ``-m g r cos(el)`` of
  constant sign over a run (it biases the drive: the meshes stay loaded on one flank).
  Linearised about the operating ``elevation`` el0: the constant part
  ``-m g r cos(el0)`` is carried by the servo's integrators in steady state and reported
  as the drive's gravity bias (:attr:`ElevationModel.gravity_bias`, per drive at the
  pinion; ``pinion_torque`` is the torque beside it); its variation ``m g r sin(el0)
  delta`` acts as a negative spring on the rigid structure (destabilising above the
  horizon). Assumption: a tracking run moves the elevation by millidegrees, over which
  ``cos`` changes by a relative 1e-8; the torque's drift over a run, ``m g r sin(el0)``
  times the angle tracked, is a slow ramp the integrators follow and is left out.
- *Outputs*: encoder (on the elevation axle) ``structure + sum mode_encoder_gain_i q_i``;
  beam elevation error ``structure + sum mode_elevation_gain_i q_i`` (the axis's error
  output); beam cross-elevation ``sum mode_cross_elevation_gain_i q_i`` (its
  cross-coupling: the elevation modes that move the beam sideways); ``pinion_torque``
  the mesh torque per drive at its pinion; ``pinion_angle``, ``pinion_rate`` the
  motor-side pinion angle (relative to the commanded one) and rate, pinion coordinate.
- *Control*: the azimuth model's (continuous): position PI on the encoder error,
  ``u = rate + Kp e + Kpi int(e)`` with the rate feedforward; rate PI on the motor
  tachometers (elevation coordinate), ``T_motor = Kv (u + dither - w_motor) + Kvi
  int(...)``, ``Kv = 2 pi rate_bandwidth J_total`` (motors + structure), ``Kvi = Kv 2 pi
  rate_integral``, ``Kp = 2 pi position_bandwidth``, ``Kpi = Kp 2 pi position_integral``.
  The servo of :mod:`toolkit.models.servo` (sampling, sensors, wind) is not modelled for
  this kind: the servo keys keep their ideal defaults.

The backlash of the pinion meshes is not in this model (every mesh closed, loaded by
the gravity bias); :mod:`toolkit.analysis.backlash` treats drives with backlash.
"""

from __future__ import annotations

import math
import os
from collections.abc import Mapping
from pathlib import Path
from types import MappingProxyType

import numpy as np

from toolkit.core import checks as check
from toolkit.core.signature import keywords
from toolkit.friction.karnopp import Karnopp
from toolkit.models import axisfile
from toolkit.models.schema import OPTIONAL, PROVENANCES, Parameter, default_parameter
from toolkit.models.telescope import TelescopeModel

__all__ = ["ElevationModel", "ELEVATION_SCHEMA", "ELEVATION_TOML", "elevation100",
           "from_toml", "load_axis", "axis_kind", "template", "KINDS"]

#: the built-in 100-m class elevation axis
ELEVATION_TOML = Path(__file__).resolve().parent / "data" / "elevation100.toml"

#: the kinds of axis an axis file's ``kind`` may name; ``"azimuth"`` is the default
KINDS = ("azimuth", "elevation")

#: name a ``base`` of an elevation file may use for the built-in example
BUILTIN_BASE = "elevation100"

#: parameter -> (SI unit, what it may be: "positive", "nonnegative", "count",
#: "damping" in [0, 1), "angle" in [0, 90 deg], "ratio" > 0; ``"*..."`` one per mode,
#: ``"*real"`` any finite number), coordinate and description
ELEVATION_SCHEMA: Mapping[str, tuple[str, str, str, str]] = MappingProxyType({
    "elevating_mass": ("kg", "positive", "none",
                       "mass of the tipping structure (dish, counterweight, bull gear)"),
    "gravity": ("m/s^2", "positive", "none", "gravitational acceleration"),
    "bearing_radius": ("m", "positive", "none",
                       "radius at which the elevation bearings' friction acts"),
    "mu": ("1", "positive", "none", "friction coefficient of the elevation bearings"),
    "a": ("1", "ratio", "none", "stiction / Coulomb friction ratio (>= 1)"),
    "vc": ("rad/s", "positive", "elevation", "Karnopp stick band of the bearing rate"),
    "elevation_inertia": ("kg m^2", "positive", "elevation",
                          "inertia of the tipping structure about the elevation axis"),
    "bull_gear_radius": ("m", "positive", "none", "pitch radius of the bull gear (or rack)"),
    "pinion_radius": ("m", "positive", "none", "pitch radius of one drive's pinion"),
    "pinions": ("1", "count", "none", "number of drives (pinions on the bull gear)"),
    "motor_inertia": ("kg m^2", "positive", "motor", "one drive motor's rotor and brake"),
    "gear_ratio": ("1", "positive", "none", "motor rate per pinion rate"),
    "gear_stiffness": ("N m/rad", "positive", "pinion",
                       "one drive's gearbox and mesh stiffness at its pinion"),
    "gear_damping": ("1", "damping", "none", "damping ratio of the mesh compliance"),
    "unbalance_offset": ("m", "nonnegative", "none",
                         "centre of gravity's offset from the elevation axis"),
    "elevation": ("rad", "angle", "elevation", "operating elevation (linearisation point)"),
    "mode_frequency": ("Hz", "*positive", "none", "structural elevation modes' frequencies"),
    "mode_damping": ("1", "*damping", "none", "their damping ratios"),
    "mode_participation": ("1", "*positive", "none",
                           "rigid inertia / effective modal inertia, per mode"),
    "mode_encoder_gain": ("1", "*real", "none", "encoder rotation per modal rotation"),
    "mode_elevation_gain": ("1", "*real", "none", "beam elevation per modal rotation"),
    "mode_cross_elevation_gain": ("1", "*real", "none",
                                  "beam cross-elevation per modal rotation (cross-coupling)"),
    "rate_bandwidth": ("Hz", "positive", "none", "proportional rate-loop gain / (2 pi J)"),
    "rate_integral": ("Hz", "positive", "none", "corner of the rate-loop PI"),
    "position_bandwidth": ("Hz", "positive", "none", "proportional position-loop gain / 2 pi"),
    "position_integral": ("Hz", "positive", "none", "corner of the position-loop PI"),
    "sample_rate": ("Hz", "positive", "none", "controller sample rate (bounds the dither)"),
})

_MODE_KEYS = tuple(k for k, s in ELEVATION_SCHEMA.items() if s[1].startswith("*"))
_TOP_KEYS = ("name", "kind", "base", "description", "parameters", "drives")
_ENTRY_KEYS = ("value", "unit", "provenance", "source", "reason", "target")
_ANGULAR = ("rad", "rad/s")


def _check(key: str, value, kind: str):
    """A value of the schema's ``kind``, checked (SI); a ParameterError names ``key``."""
    if kind.startswith("*"):
        vals = tuple(_check(f"{key}[{i}]", v, kind[1:]) for i, v in enumerate(value))
        if not vals:
            raise check.ParameterError(key, f"{key} must list one value per mode, got none")
        return vals
    if kind == "real":
        return check.real_scalar(key, value)
    v = check.real_scalar(key, value)
    bad = {"positive": v <= 0, "nonnegative": v < 0, "ratio": v < 1,
           "count": v < 1 or v != int(v), "damping": not 0 <= v < 1,
           "angle": not 0 <= v <= math.pi / 2}[kind]
    if bad:
        allowed = {"positive": "> 0", "nonnegative": ">= 0", "ratio": ">= 1",
                   "count": "a whole number >= 1", "damping": "in [0, 1)",
                   "angle": "in [0, 90] deg"}[kind]
        raise check.ParameterError(key, f"{key} must be {allowed}, got {value!r} (SI)")
    return float(v)


def _si(key: str, raw, unit, si_unit: str) -> float:
    """One number of a file in SI; an angle or rate without its unit is refused."""
    if si_unit in _ANGULAR and unit is None and not isinstance(raw, str):
        example = '"45 deg"' if si_unit == "rad" else '"0.01 mdeg/s"'
        raise check.ParameterError(key, f"{key} = {raw!r}: an angle or angular rate needs its "
                                        f"unit, e.g. {key} = {example}")
    return axisfile.quantity_in_si(key, raw, unit, si_unit)


def _entry(key: str, entry, origin: str) -> Parameter:
    """One parameter of an elevation file -> Parameter (value in SI, checked)."""
    si_unit, kind, coord, _ = ELEVATION_SCHEMA[key]
    if isinstance(entry, Mapping):
        extra = sorted(set(entry) - set(_ENTRY_KEYS))
        if extra or "value" not in entry:
            raise check.ParameterError(
                key, f"{key}: a table needs 'value' and may hold {', '.join(_ENTRY_KEYS)}, "
                     f"got {sorted(entry)}")
        raw, unit = entry["value"], entry.get("unit")
        provenance = check.choice(f"{key}.provenance", entry.get("provenance", "assumed"),
                                  PROVENANCES)
        notes = [str(entry[k]) for k in ("source", "reason", "target") if k in entry]
    else:
        raw, unit, provenance, notes = entry, None, "assumed", []
    if kind.startswith("*"):
        if not isinstance(raw, list):
            raise check.ParameterError(key, f"{key} = {raw!r}: must be a list, one entry per "
                                            f"structural mode")
        value = [_si(f"{key}[{i}]", r, unit, si_unit) for i, r in enumerate(raw)]
    else:
        value = _si(key, raw, unit, si_unit)
    given = raw if isinstance(raw, str) else f"{raw!r}" + (f" {unit}" if unit else "")
    return Parameter(_check(key, value, kind), si_unit, coord, provenance,
                     "; ".join(notes) or f"set in {origin}", origin=origin, given=str(given))


def _read(path: Path) -> dict:
    """The file's table, through the axis files' own reader: its size, nesting and
    encoding limits, each refused naming the limit."""
    return axisfile._read_toml(str(path.resolve()), path.stat().st_mtime)


@keywords
def axis_kind(path) -> str:
    """The ``kind`` an axis file declares (``"azimuth"`` when it declares none).

    Parameters
    ----------
    path : str or os.PathLike
        The axis file.
    """
    p = _existing(path)
    kind = _read(p).get("kind", "azimuth")
    return check.choice("kind", kind, KINDS)


def _existing(path) -> Path:
    if not isinstance(path, str | os.PathLike):
        raise check.ParameterTypeError("path", f"path must be a file path, got {path!r}")
    p = Path(path)
    if not p.is_file():
        raise check.ParameterError("path", f"path must be an existing TOML file, got "
                                           f"{str(path)!r}")
    return p


def _load(p: Path, chain: tuple[str, ...]) -> tuple[str, dict, str]:
    p = p.resolve()
    if str(p) in chain or len(chain) >= axisfile.MAX_BASE_CHAIN:
        raise check.ParameterError("base", f"base: {p.name} is its own base or the chain "
                                           f"of bases is too long")
    table = _read(p)
    unknown = sorted(set(table) - set(_TOP_KEYS))
    if unknown:
        raise check.ParameterError(unknown[0], f"unknown key {unknown[0]!r} at the top level; "
                                               f"allowed: {', '.join(_TOP_KEYS)}")
    if table.get("kind") != "elevation":
        raise check.ParameterError(
            "kind", f"kind = {table.get('kind', 'azimuth')!r} in {p.name}: an elevation file "
                    f"says kind = \"elevation\" (azimuth files load with "
                    f"toolkit.models.telescope.from_toml)")
    name = table.get("name", p.stem)
    if not isinstance(name, str) or not name.strip():
        raise check.ParameterError("name", f"name must be a non-empty text, got {name!r}")
    description = table.get("description", "")
    label = f"{BUILTIN_BASE} (built-in)" if p == ELEVATION_TOML else p.name
    params: dict[str, Parameter] = {}
    if "base" in table:
        base = table["base"]
        if not isinstance(base, str) or not base.strip():
            raise check.ParameterError("base", f"base must be \"{BUILTIN_BASE}\" or a path, "
                                               f"got {base!r}")
        bpath = ELEVATION_TOML if base.strip() == BUILTIN_BASE else p.parent / base.strip()
        if not bpath.is_file():
            raise check.ParameterError("base", f"base = {base!r}: no such file {str(bpath)!r}")
        blabel = f"{BUILTIN_BASE} (built-in)" if bpath == ELEVATION_TOML else base
        for k, par in _load(bpath, (*chain, str(p)))[1].items():
            origin = par.origin if par.origin.startswith("base ") else f"base {blabel}"
            params[k] = Parameter(par.value, par.unit, par.coordinate, par.provenance,
                                  par.note, origin=origin, given=par.given)
    body = table.get("parameters", {})
    if not isinstance(body, Mapping):
        raise check.ParameterError("parameters", f"parameters must be a table, got {body!r}")
    stray = sorted(set(body) - set(ELEVATION_SCHEMA))
    if stray:
        raise check.ParameterError(stray[0], f"unknown parameter {stray[0]!r} of an elevation "
                                             f"axis; allowed: {', '.join(ELEVATION_SCHEMA)}")
    for k in ELEVATION_SCHEMA:
        if k in body:
            params[k] = _entry(k, body[k], label)
    missing = [k for k in ELEVATION_SCHEMA if k not in params]
    if missing:
        raise check.ParameterError(missing[0], f"missing parameter {missing[0]!r} (a file "
                                               f"without base gives every parameter; or "
                                               f"start from base = \"{BUILTIN_BASE}\")")
    _check_modes(params)
    return name.strip(), {k: params[k] for k in ELEVATION_SCHEMA}, description


def _check_modes(params: Mapping[str, Parameter]) -> None:
    lengths = {k: len(params[k].value) for k in _MODE_KEYS}
    if len(set(lengths.values())) != 1:
        raise check.ParameterError(
            "mode_frequency", f"the per-mode lists must have one length (one entry per "
                              f"mode), got {lengths}")


@keywords
class ElevationModel(TelescopeModel):
    """The elevation closed loop of a telescope: bull gear, bearings, gravity, modes, servo.

    Build it with :func:`elevation100` or :func:`from_toml`; the constructor takes the
    validated parameters (:data:`ELEVATION_SCHEMA`). Every method of
    :class:`~toolkit.models.telescope.TelescopeModel` applies, in the elevation
    coordinate (its ``wheel_ratio`` is 1: the mechanics' states are elevation angles).

    Attributes
    ----------
    kind : str
        ``"elevation"``.
    error_output : str
        ``"elevation_error"``: the output the dither design minimises.
    gravity_bias : float
        The constant gravity unbalance torque per drive at its pinion, N m, that the
        drives carry at the operating elevation (``m g r cos(el0)`` shared by the
        pinions).
    gravity_stiffness : float
        ``m g r sin(el0)``, N m/rad on the elevation axis: the negative spring of the
        linearised unbalance.
    pinion_ratio : float
        Pinion rate per elevation rate, ``bull_gear_radius / pinion_radius``.

    Parameters
    ----------
    params : Mapping[str, Parameter]
        Every parameter of :data:`ELEVATION_SCHEMA`, by name.
    name, path, description
        The axis's name (not empty), the file it was read from and its description.
    """

    kind = "elevation"
    error_output = "elevation_error"

    def __init__(self, params: Mapping[str, Parameter], *, name: str = "unnamed elevation axis",
                 path: Path | None = None, description: str = ""):
        if not isinstance(name, str) or not name.strip():
            raise check.ParameterError("name", f"name must be a non-empty text, got {name!r}")
        self.name, self.description = name.strip(), description
        self.path = None if path is None else Path(path)
        self.params = MappingProxyType({k: params[k] for k in ELEVATION_SCHEMA})
        self.servo_params = MappingProxyType({k: default_parameter(k) for k in OPTIONAL})
        self.all_params = MappingProxyType({**self.params, **self.servo_params})
        v = {k: p.value for k, p in self.params.items()}
        self.wheel_ratio = 1.0  # the mechanics' coordinate is the elevation axis
        self.pinion_ratio = v["bull_gear_radius"] / v["pinion_radius"]
        self.sample_rate = v["sample_rate"]
        self.controller = "continuous"
        self.drives = int(v["pinions"])
        self.normal_force = v["elevating_mass"] * v["gravity"]
        self.friction = Karnopp.from_rolling(v["mu"], v["bearing_radius"], self.normal_force,
                                             a=v["a"], vc=v["vc"])
        unbalance = self.normal_force * v["unbalance_offset"]
        self.gravity_bias = unbalance * math.cos(v["elevation"]) / (self.drives
                                                                     * self.pinion_ratio)
        self.gravity_stiffness = unbalance * math.sin(v["elevation"])
        with np.errstate(all="ignore"):
            try:
                self._build(v)
            except (OverflowError, ZeroDivisionError):
                self._refuse_overflow(["matrices"])
        self._check_finite()
        self.delay_samples = 0

    def _build(self, v):
        n_p = self.pinion_ratio
        nm = len(v["mode_frequency"])
        N = v["gear_ratio"] * n_p  # motor rate per elevation rate
        Jm = v["motor_inertia"] * N**2 * self.drives
        Js = v["elevation_inertia"]
        kg = v["gear_stiffness"] * n_p**2 * self.drives
        cg = 2 * v["gear_damping"] * math.sqrt(kg * Jm * Js / (Jm + Js))
        wi = 2 * math.pi * np.asarray(v["mode_frequency"])
        zi = np.asarray(v["mode_damping"])
        Ji = Js / np.asarray(v["mode_participation"])
        self.inertias = {"motor": Jm, "structure": Js}
        self.stiffnesses = {"gear": kg, "gravity": -self.gravity_stiffness}
        Kv = 2 * math.pi * v["rate_bandwidth"] * (Jm + Js)
        Kvi = Kv * 2 * math.pi * v["rate_integral"]
        Kp = 2 * math.pi * v["position_bandwidth"]
        Kpi = Kp * 2 * math.pi * v["position_integral"]
        self.gains = {"rate_p": Kv, "rate_i": Kvi, "position_p": Kp, "position_i": Kpi}

        nx = 6 + 2 * nm
        iE, iZ, iDm, iWm, iDs, iWs = range(6)
        iq = 6 + 2 * np.arange(nm)
        iqd = iq + 1
        Tg = np.zeros(nx)  # mesh torque on the bull gear (all drives), elevation coord
        Tg[[iDm, iDs, iWm, iWs]] = [kg, -kg, cg, -cg]
        Tg[iq] -= kg
        Tg[iqd] -= cg
        enc = np.zeros(nx)
        enc[iDs] = 1.0
        enc[iq] = np.asarray(v["mode_encoder_gain"])
        eps = -Kp * enc  # rate-loop error: u - motor rate, u = rate + Kp e + Kpi E
        eps[iE] += Kpi
        eps[iWm] -= 1.0
        Tm = Kv * eps
        Tm[iZ] += Kvi

        A = np.zeros((nx, nx))
        B = np.zeros((nx, 3))  # friction, rate, dither
        A[iE] = -enc
        A[iZ] = eps
        B[iZ, 1] = B[iZ, 2] = 1.0
        for iang, irate in ((iDm, iWm), (iDs, iWs)):
            A[iang, irate] = 1.0
            B[iang, 1] = -1.0  # relative to the commanded elevation
        A[iWm] = (Tm - Tg) / Jm
        B[iWm, 1] = B[iWm, 2] = Kv / Jm
        A[iWs] = Tg / Js
        A[iWs, iDs] += self.gravity_stiffness / Js  # linearised unbalance (negative spring)
        B[iWs, 0] = 1.0 / Js
        for k in range(nm):
            A[iq[k], iqd[k]] = 1.0
            A[iqd[k]] = Tg / Ji[k]
            A[iqd[k], iq[k]] -= wi[k] ** 2
            A[iqd[k], iqd[k]] -= 2 * zi[k] * wi[k]

        from toolkit.models.schema import OUTPUTS

        C = np.zeros((len(OUTPUTS), nx))
        C[0, iWs] = 1.0  # bearing rate
        C[1, iDs] = 1.0
        C[1, iq] = np.asarray(v["mode_elevation_gain"])
        C[2, iq] = np.asarray(v["mode_cross_elevation_gain"])
        C[3] = enc
        C[4] = Tg / (self.drives * n_p)
        C[5, iDm] = n_p
        C[6, iWm] = n_p
        self._A, self._B, self._C = A, B, C
        self._D = np.zeros((len(OUTPUTS), 3))
        self._idx = {"motor_rate": iWm, "motor_torque_row": Tm, "enc": enc,
                     "angles": (iDm, iDs)}
        self._states = ["position_integral", "rate_integral", "motor_angle", "motor_rate",
                        "structure_angle", "structure_rate"]
        for k in range(nm):
            self._states += [f"mode{k + 1}", f"mode{k + 1}_rate"]
        self._matrices = self._plant = None

    @property
    def plant_matrices(self):
        """The closed loop as checked arrays and labels, its error output declared."""
        if self._matrices is None:
            from toolkit.linear.plant import plant_matrices
            from toolkit.models.schema import INPUTS, OUTPUTS

            self._matrices = plant_matrices(self._A, self._B, self._C, self._D, INPUTS,
                                            OUTPUTS, self._states, name="elevation",
                                            error_output=self.error_output)
        return self._matrices

    def __reduce__(self):
        return (_rebuild, (dict(self.params), self.name, self.path, self.description))

    def __repr__(self):
        return (f"ElevationModel({self.name!r}, {self.plant_matrices.n} states, "
                f"Tc={self.friction.Tc:.5g} N m, Ts={self.friction.Ts:.5g} N m at the "
                f"bearings, gravity bias {self.gravity_bias:.4g} N m per pinion)")

    def with_values(self, **values) -> ElevationModel:
        """This model with some parameters replaced (SI), each marked assumed.

        Parameters
        ----------
        **values
            SI values by parameter name (:data:`ELEVATION_SCHEMA`); a servo key of
            :data:`toolkit.models.schema.OPTIONAL` only at its ideal default.
        """
        params = dict(self.params)
        for key, val in values.items():
            if key in OPTIONAL and key not in ELEVATION_SCHEMA:
                if val == OPTIONAL[key]:
                    continue  # the ideal servo this kind has (an error budget's stages)
                raise check.ParameterError(
                    key, f"{key}={val!r}: the servo's sampling, sensors and wind are not "
                         f"modelled for an elevation axis; allowed: {OPTIONAL[key]!r}")
            if key not in ELEVATION_SCHEMA:
                raise check.ParameterError(key, f"unknown parameter {key!r} of an elevation "
                                                f"axis; allowed: {', '.join(ELEVATION_SCHEMA)}")
            old = params[key]
            params[key] = Parameter(_check(key, val, ELEVATION_SCHEMA[key][1]), old.unit,
                                    old.coordinate, "assumed", "set by the caller",
                                    origin="caller")
        _check_modes(params)
        model = ElevationModel(params, name=self.name, path=self.path,
                               description=self.description)
        if not {"pinions", "gear_stiffness"} & set(values):  # the drives still hold
            model.drive_arrangement = self.drive_arrangement
        return model

    #: the azimuth model's names of the friction body's geometry, answered by
    #: :meth:`value` with this kind's: the friction laws built from a model
    #: (:func:`toolkit.friction.laws.stribeck_gbt_like`, ``lugre_gbt_like``) read the
    #: contact radius and the inertia that carries the friction by those names
    FRICTION_BODY = MappingProxyType({"wheel_radius": "bearing_radius",
                                      "wheel_inertia": "elevation_inertia"})

    def value(self, name: str):
        """The SI value of parameter ``name`` (``wheel_radius`` and ``wheel_inertia``
        answer with the bearing radius and the elevation inertia, :data:`FRICTION_BODY`).

        Parameters
        ----------
        name : str
            The parameter's name, a key of ``params``.
        """
        return super().value(self.FRICTION_BODY.get(name, name))

    def parameter_rows(self, *, servo: bool = False) -> list[dict]:
        """One dict per parameter (see :meth:`TelescopeModel.parameter_rows`); the
        servo's keys are not modelled for this kind and never listed.

        Parameters
        ----------
        servo : bool
            Accepted for the azimuth model's signature; the rows are the same.
        """
        return [{"name": k, "value": p.value, "unit": p.unit, "coordinate": p.coordinate,
                 "provenance": p.provenance, "note": p.note} for k, p in self.params.items()]

    @property
    def pinion_friction(self) -> tuple[float, float]:
        """(Coulomb, stiction) bearing friction per drive at its pinion, N m."""
        s = self.drives * self.pinion_ratio
        return self.friction.Tc / s, self.friction.Ts / s

    def motor_torque_output(self) -> tuple[np.ndarray, np.ndarray]:
        """The rows of the total motor torque, referred to the pinions (all drives, N m),
        on the plant's states and on its inputs ``friction``, ``rate``, ``dither``.

        Returns
        -------
        c : numpy.ndarray
            Its coefficients on the state.
        d : numpy.ndarray
            Its feedthrough from the three inputs.
        """
        c = np.array(self._idx["motor_torque_row"], dtype=float) / self.pinion_ratio
        k = self.gains["rate_p"] / self.pinion_ratio
        return c, np.array([0.0, k, k])


def _rebuild(params, name, path, description) -> ElevationModel:
    return ElevationModel(params, name=name, path=path, description=description)


@keywords
def from_toml(path, **overrides) -> ElevationModel:
    """Load an elevation axis from an axis file with ``kind = "elevation"``.

    The file holds ``name``, ``kind = "elevation"``, optionally ``base``
    (``"elevation100"``, the built-in example, or a path relative to the file) and
    ``description``, and a table ``[parameters]`` of :data:`ELEVATION_SCHEMA` keys, each a
    plain number (SI), a text with its unit or a table ``{ value, unit, provenance,
    source, reason, target }``; angles and rates need their unit. Without ``base`` every
    parameter must be given.

    Parameters
    ----------
    path : str or os.PathLike
        The file.
    **overrides
        SI values that replace the file's (see :meth:`ElevationModel.with_values`).

    Raises
    ------
    ValueError
        Naming the key, for an unknown or missing parameter, a unit of the wrong
        dimension, a value out of range or mode lists of unequal length.
    """
    from toolkit.models import drives

    p = _existing(path)
    name, params, description = _load(p, ())
    arrangement = drives.read_drives(p, params, count_key="pinions")
    model = ElevationModel(drives.apply_drives(params, arrangement), name=name,
                           path=p.resolve(), description=description)
    model.drive_arrangement = arrangement
    return model.with_values(**overrides) if overrides else model


@keywords
def elevation100(**overrides) -> ElevationModel:
    """The representative 100-m class elevation axis (``data/elevation100.toml``).

    Parameters
    ----------
    **overrides
        SI values by parameter name, e.g. ``elevation100(mu=0.002)``.

    Examples
    --------
    >>> from toolkit.models.elevation import elevation100
    >>> model = elevation100()
    >>> model.error_output, model.plant.nstates
    ('elevation_error', 12)
    """
    return from_toml(ELEVATION_TOML, **overrides)


@keywords
def load_axis(path) -> TelescopeModel:
    """The model of an axis file of either kind (its ``kind``, azimuth by default).

    Parameters
    ----------
    path : str or os.PathLike
        The axis file.
    """
    if axis_kind(path) == "elevation":
        return from_toml(path)
    from toolkit.models.telescope import from_toml as azimuth

    return azimuth(path)


@keywords
def template() -> str:
    """An annotated starter elevation axis file: every parameter commented out at the
    built-in example's value; it loads as it stands (the example under another name).

    Returns
    -------
    str
        The file's text.
    """
    model = elevation100()
    lines = ["# Elevation axis file for the dither toolkit. Check it with",
             "# `dither config check --config FILE`.",
             "#",
             "# Give only what differs from the base; everything else comes from it.",
             "# Values take any unit of the right dimension (\"3000 t\", \"45 deg\",",
             "# \"0.01 mdeg/s\"); a plain number is in the SI unit shown. The table form",
             "# records where a value comes from:",
             "#   bearing_radius = { value = \"0.8 m\", provenance = \"measured\", "
             "source = \"drawing\" }",
             "# Changing the number of structural modes means giving all six mode_* lists.",
             "", 'name = "my elevation axis"', 'kind = "elevation"',
             f'base = "{BUILTIN_BASE}"', "", "[parameters]"]
    for key, (si_unit, _kind, coord, what) in ELEVATION_SCHEMA.items():
        par = model.params[key]
        unit, factor = axisfile.display_unit(si_unit)
        where = "" if coord == "none" else f", {coord} coordinate"
        if isinstance(par.value, tuple):
            vals = [f"{x / factor:.6g}" for x in par.value]
            val = ("[" + ", ".join(vals) + "]" if unit == "1"
                   else "[" + ", ".join(f'"{x} {unit}"' for x in vals) + "]")
        else:
            text = axisfile.format_value(par.value, si_unit)
            val = f'"{text}"' if " " in text else text
        lines += [f"# {what} [{unit}{where}]; base: {par.provenance}", f"# {key} = {val}"]
    return "\n".join(lines) + "\n"
