"""A representative GBT-like azimuth axis: structure, drives, friction and servo loops.

The paper [1]_ rests on a model of the Green Bank Telescope (GBT) azimuth servo that it
never publishes. This module builds a representative one from published GBT facts, from
Gawronski's standard antenna servo [2]_ and from assumptions stated parameter by
parameter; six free parameters are calibrated (:mod:`toolkit.calibration.paper`) so that the
paper's headline numbers come out of the reference simulator. The parameters live in
``toolkit/models/data/gbt.toml``; :func:`from_toml` loads a user's model of the same schema.

The closed loop (structure, drives and both controllers) is one continuous
``control.StateSpace`` with the inputs and outputs of the plant convention
(docs/conventions.md):

================================  ==============================================  =====
signal                            meaning                                         unit
================================  ==============================================  =====
input ``friction``                total friction torque at the 16 wheels, wheel   N m
                                  coordinate (the Karnopp law :attr:`friction`)
input ``rate``                    azimuth rate command, azimuth coordinate        rad/s
input ``dither``                  added to the rate command at the drives'        rad/s
                                  rate loop, azimuth coordinate (paper eq. 8)
output ``velocity``               wheel angular rate, the rate the law reads      rad/s
output ``elevation_error``        beam elevation error                            rad
output ``cross_elevation_error``  beam cross-elevation error, actual - commanded  rad
output ``encoder_error``          encoder azimuth minus commanded azimuth         rad
output ``pinion_torque``          torque one drive's pinion puts on its wheel     N m
                                  (per drive, wheel coordinate)
output ``pinion_angle``           pinion angle minus the commanded pinion angle   rad
                                  (pinion = wheel coordinate)
output ``pinion_rate``            pinion rate (= wheel rate), absolute            rad/s
================================  ==============================================  =====

The model, in the wheel coordinate (angles of the wheels' rolling; an azimuth angle is
``wheel_ratio = track_radius / wheel_radius`` times smaller, a torque on the azimuth
axis ``wheel_ratio`` times larger):

- *Motors* (all 16 lumped, inertia ``Jm = 16 motor_inertia gear_ratio^2``) drive the
  *wheels* through the gearbox and pinion, a spring ``16 gear_stiffness`` with damping.
- *Wheels* (with the trucks and the local base of the alidade, inertia
  ``wheel_inertia``) carry the friction and push the structure through the local truck
  compliance ``truck_stiffness``.
- *Structure*: the rigid azimuth body ``azimuth_inertia / wheel_ratio^2`` plus flexible
  modes, driven at the truck attachment: mode i adds ``q_i`` to the attachment rotation,
  ``q_i'' + 2 zeta_i w_i q_i' + w_i^2 q_i = T_truck / J_i`` with effective modal inertia
  ``J_i = J_structure / mode_participation_i``, so the driving-point receptance is
  ``1 / (J s^2) + sum 1 / (J_i (s^2 + 2 zeta_i w_i s + w_i^2))`` (passive).
- *Outputs*: encoder angle ``(structure + sum mode_encoder_gain_i q_i) / wheel_ratio``;
  beam cross-elevation ``cos(elevation) (structure + sum mode_cross_elevation_gain_i
  q_i) / wheel_ratio``; beam elevation ``sum mode_elevation_gain_i q_i / wheel_ratio``
  (the offset dish couples azimuth motion into elevation, paper Fig. 10).
- *Control* (continuous; the simulator holds inputs over each step, zero-order hold):
  position PI on the encoder error ``e``, ``u = rate + Kp e + Kpi int(e)`` with the rate
  feedforward; rate PI on the motor tachometers,
  ``T_motor = Kv (wheel_ratio (u + dither) - w_motor) + Kvi int(...)``, with
  ``Kv = 2 pi rate_bandwidth J_total`` (J_total = motors + wheels + rigid body),
  ``Kvi = Kv 2 pi rate_integral``, ``Kp = 2 pi position_bandwidth``,
  ``Kpi = Kp 2 pi position_integral``.

State coordinates are relative to the commanded trajectory (see :func:`state_names`):
under a constant rate command every state stays bounded, with no free integrator of
absolute angle, so a limit cycle is a truly periodic orbit of the state. The absolute
angle of anything given relative to the command is
``commanded_angle(t, rate) + output`` (:meth:`TelescopeModel.commanded_angle`).

Notes
-----
Assumptions and readings, each also stated in the parameter file:

- The 16 wheel drives (4 trucks of 4, published) are lumped into one equivalent drive:
  at tracking rates the trucks move together (the alidade is far stiffer between trucks
  than the local compliances) and the paper's friction law is written for the total
  wheel torque. ``pinion_torque`` is reported per drive (total / 16), the quantity the
  paper bounds by 5642 N m (50,000 lb-in); the pinion is taken in the wheel coordinate
  (its gear ratio to the wheel folded into ``gear_ratio``).
- Friction (paper eq. 2-3): ``Tc = mu wheel_radius moving_mass gravity`` for all wheels
  together, ``Ts = a Tc``; ``vc`` = 0.67 mdeg/s is a wheel rate (docs/paper.md, units
  and coordinates).
- The dither is an azimuth rate command added to the rate command at the drives (the
  paper: "added to the feed-forward command generated by the controller computer"). At
  30 Hz the rate loop passes it as a motor torque ``Kv wheel_ratio d``; most of it
  shakes the motors against the gear compliance (the motors-against-axis mode near
  26 Hz), the rest reaches the wheels, which the stiff truck attachment (local mode near
  75 Hz) holds to the dish, so a small part of the dither leaks to the beam: the error
  the paper's dither leaves (docs/guide/dither-error.md; :func:`gbt_soft_drive` is the
  compliant variant whose dish barely moves).
- No controller sampling in the closed loop of :attr:`plant`: the loops are
  continuous; ``sample_rate`` (assumed 1 kHz) bounds the dither frequency a design may
  choose (Nyquist). ``controller = "sampled"`` runs them sampled at ``sample_rate``
  instead, with a computation delay and a zero-order hold, and an encoder resolution,
  rate-sensor noise and wind may be set (:mod:`toolkit.models.servo`): the margins and
  :meth:`TelescopeModel.track` then use that servo, the built-in model keeps the
  paper's continuous, ideal one.

References
----------
.. [1] W. Gawronski and B. Parvin, "Radiotelescope low rate tracking using dither",
   JPL / AIAA 1997: eq. 1-3 (friction), eq. 4-7 (plant and stick torque), eq. 8
   (dither), section IV (30 Hz, 0.18 deg/s, headline results).
.. [2] W. Gawronski, "Modeling and Control of Antennas and Telescopes", Springer 2008,
   ch. 2-4 (modal structure, drives, PI rate and position loops).
.. [3] D. Ranka et al., "Structural model of the Green Bank Telescope", JATIS 2(1)
   014001 (2016): reduced FE model keeping modes up to 2 Hz.
"""

from __future__ import annotations

import math
import os
import warnings
from collections.abc import Mapping
from pathlib import Path
from types import MappingProxyType
from typing import TYPE_CHECKING

import numpy as np

from toolkit.core import checks as check
from toolkit.core.signature import keywords
from toolkit.friction.karnopp import Karnopp
from toolkit.linear.freqresp import frequency_response
from toolkit.linear.plant import plant_matrices
from toolkit.models import axisfile, drives, servo, servo_response  # noqa: F401 (registers the loop)
from toolkit.models.margins import Margins, closure_poles, loop_margins
from toolkit.models.schema import (  # noqa: F401 (SCHEMA and the rest re-exported)
    BUILT_IN_FILES,
    COORDINATES,
    DESCRIPTIONS,
    FULL_SCHEMA,
    GBT_SOFT_DRIVE_TOML,
    GBT_TOML,
    INPUTS,
    OPTIONAL,
    OUTPUTS,
    SCHEMA,
    TEXT_CHOICES,
    Parameter,
    check_modes,
    check_value,
    default_parameter,
    is_built_in,
    state_names,
)

if TYPE_CHECKING:
    import control as ct

# SCHEMA, Parameter, GBT_TOML and the other names of the schema live in
# toolkit.models.schema; they stay importable from here.
# the annotated starter file is toolkit.models.starter.template
__all__ = ["TelescopeModel", "Margins", "gbt", "gbt_soft_drive", "gbt_dithered", "from_toml"]


@keywords
class TelescopeModel:
    """The azimuth closed loop of a wheel-and-track telescope, with its friction law.

    Build it with :func:`gbt` or :func:`from_toml`; the constructor takes the validated
    parameter mapping.

    Attributes
    ----------
    params : Mapping[str, Parameter]
        Every parameter of the axis's structure, drives, friction and loops with value
        (SI), unit, coordinate and provenance.
    servo_params : Mapping[str, Parameter]
        The parameters of its real servo (:data:`toolkit.models.schema.OPTIONAL`: the
        controller's sampling and delay, the sensors, the wind), the same way.
    all_params : Mapping[str, Parameter]
        Both.
    plant : control.StateSpace
        The closed loop with inputs ``friction``, ``rate``, ``dither`` and the outputs
        listed in the module docstring (built on first use).
    plant_matrices : toolkit.linear.plant.PlantMatrices
        The same loop as checked arrays and labels: what the analyses use, so that a
        design or a limit-cycle prediction of the model needs no python-control object.
    friction : toolkit.friction.karnopp.Karnopp
        The total wheel friction law (paper eq. 1-3), wheel coordinate, all wheels.
    wheel_ratio : float
        Wheel rate per azimuth rate, ``track_radius / wheel_radius``.
    sample_rate : float
        Controller sample rate, Hz: the rate of the sampled loops with ``controller =
        "sampled"`` (:mod:`toolkit.models.servo`); for a continuous controller only the
        bound a design keeps its dither below (Nyquist).
    controller : str
        ``"continuous"`` (the paper's loops, the default) or ``"sampled"``.
    delay_samples : int
        The computation delay of the sampled controller, samples (0 when continuous).
    name : str
        The axis's name (an axis file's ``name``; ``"GBT-like azimuth"`` for the
        built-in model).
    path : pathlib.Path or None
        The file the model was read from (None when built in Python).
    description : str
        The file's ``description`` ("" when none).
    drive_arrangement : toolkit.models.drives.DriveArrangement or None
        The drives of the file's ``[[drives]]`` tables (None: one lumped drive).

    Parameters
    ----------
    params : Mapping[str, Parameter]
        Every parameter of the model, by name.
    name, path, description
        The axis's name (not empty), the file the model was read from (optional) and
        the file's ``description``.
    """

    #: the drives of an axis file's ``[[drives]]`` tables (:mod:`toolkit.models.drives`)
    drive_arrangement = None

    def __init__(self, params: Mapping[str, Parameter], *, name: str = "unnamed axis",
                 path: Path | None = None, description: str = ""):
        if not isinstance(name, str) or not name.strip():
            raise check.ParameterError("name", f"name must be a non-empty text, got {name!r}")
        self.name = name.strip()
        self.path = None if path is None else Path(path)
        self.description = description
        # the servo's sensors, sampling and wind apart (servo_params): the parameters
        # every analysis, report and calibration has read stay those they were
        self.params = MappingProxyType({k: p for k, p in params.items() if k not in OPTIONAL})
        self.servo_params = MappingProxyType({k: params.get(k) or default_parameter(k)
                                              for k in OPTIONAL})
        self.all_params = MappingProxyType({**self.params, **self.servo_params})
        v = {k: p.value for k, p in self.all_params.items()}
        self.wheel_ratio = v["track_radius"] / v["wheel_radius"]
        self.sample_rate = v["sample_rate"]
        self.controller = v.get("controller", "continuous")
        self.drives = int(v["wheels"])
        self.normal_force = v["moving_mass"] * v["gravity"]
        self.friction = Karnopp.from_rolling(v["mu"], v["wheel_radius"], self.normal_force,
                                             a=v["a"], vc=v["vc"])
        with np.errstate(all="ignore"):  # an overflow is reported below, by name
            try:
                self._build(v)
            except (OverflowError, ZeroDivisionError):  # float arithmetic of Python
                self._refuse_overflow(["matrices"])
        self._check_finite()
        self.delay_samples = servo.delay_samples(self) if "computation_delay" in v else 0
        if "wind_spectrum" in v:
            servo.check_wind(self)

    def _check_finite(self) -> None:
        """Refuse parameters whose model overflows: the loop gains or the state-space
        matrices hold inf or NaN (e.g. ``gbt(rate_bandwidth=1e300)``)."""
        bad = [k for k, g in self.gains.items() if not math.isfinite(g)]
        bad += [nm for nm, M in (("A", self._A), ("B", self._B), ("C", self._C))
                if not np.all(np.isfinite(M))]
        if bad:
            self._refuse_overflow(bad)

    def _refuse_overflow(self, bad: list[str]) -> None:
        largest = max(((k, p.value) for k, p in self.params.items()
                       if isinstance(p.value, float) and k != "gravity"),
                      key=lambda kv: abs(math.log10(abs(kv[1]))) if kv[1] else 0.0)
        raise check.ParameterError(
            largest[0],
            f"the model's {', '.join(bad)} are not finite (overflow): parameters of no "
            f"physical scale, the most extreme being {largest[0]}={largest[1]!r}; every "
            f"gain and matrix entry must be a finite float (below 1.8e308)")

    # ------------------------------------------------------------------ structure
    def _build(self, v):
        n = self.wheel_ratio
        nm = len(v["mode_frequency"])
        Js = v["azimuth_inertia"] / n**2  # rigid azimuth body at the wheel
        Jw = v["wheel_inertia"]
        Jm = v["motor_inertia"] * v["gear_ratio"] ** 2 * self.drives
        kg = v["gear_stiffness"] * self.drives
        kt = v["truck_stiffness"]
        # Damping ratios of the two local compliances, each taken on its own two-mass
        # oscillator (motor against wheel, wheel against the rigid body).
        cg = 2 * v["gear_damping"] * math.sqrt(kg * Jm * Jw / (Jm + Jw))
        ct_ = 2 * v["truck_damping"] * math.sqrt(kt * Jw * Js / (Jw + Js))
        wi = 2 * math.pi * np.asarray(v["mode_frequency"])
        zi = np.asarray(v["mode_damping"])
        Ji = Js / np.asarray(v["mode_participation"])  # effective modal inertias
        self.inertias = {"motor": Jm, "wheel": Jw, "structure": Js}
        self.stiffnesses = {"gear": kg, "truck": kt}
        Jtot = Jm + Jw + Js
        Kv = 2 * math.pi * v["rate_bandwidth"] * Jtot
        Kvi = Kv * 2 * math.pi * v["rate_integral"]
        Kp = 2 * math.pi * v["position_bandwidth"]
        Kpi = Kp * 2 * math.pi * v["position_integral"]
        self.gains = {"rate_p": Kv, "rate_i": Kvi, "position_p": Kp, "position_i": Kpi}

        nx = 8 + 2 * nm
        iE, iZ, iDm, iWm, iDw, iWw, iDs, iWs = range(8)
        iq = 8 + 2 * np.arange(nm)
        iqd = iq + 1
        # Mechanics without the controllers: M x'' + ... in first-order form.
        # Torque rows (coefficients on the state vector):
        Tg = np.zeros(nx)  # gear torque on the wheel (total)
        Tg[[iDm, iDw, iWm, iWw]] = [kg, -kg, cg, -cg]
        Tt = np.zeros(nx)  # truck torque from wheel on the structure attachment
        Tt[[iDw, iDs, iWw, iWs]] = [kt, -kt, ct_, -ct_]
        Tt[iq] -= kt
        Tt[iqd] -= ct_
        cos_el = math.cos(v["elevation"])
        genc = np.asarray(v["mode_encoder_gain"])
        gx = np.asarray(v["mode_cross_elevation_gain"])
        gel = np.asarray(v["mode_elevation_gain"])
        enc = np.zeros(nx)  # encoder angle minus commanded, azimuth rad
        enc[iDs] = 1.0 / n
        enc[iq] = genc / n
        # Controller: u = rate + Kp e + Kpi E (azimuth), e = -enc;
        # rate-loop error eps = n u + dither - motor_rate; motor torque Kv eps + Kvi Z.
        eps = -n * (Kp * enc)
        eps[iE] += n * Kpi
        eps[iWm] -= 1.0
        eps_rate, eps_dither = n, n
        Tm = Kv * eps
        Tm[iZ] += Kvi

        A = np.zeros((nx, nx))
        B = np.zeros((nx, 3))  # friction, rate, dither
        A[iE] = -enc
        A[iZ] = eps
        B[iZ, 1], B[iZ, 2] = eps_rate, eps_dither
        for iang, irate in ((iDm, iWm), (iDw, iWw), (iDs, iWs)):
            A[iang, irate] = 1.0
            B[iang, 1] = -n  # relative to the commanded wheel angle
        A[iWm] = (Tm - Tg) / Jm
        B[iWm, 1], B[iWm, 2] = Kv * eps_rate / Jm, Kv * eps_dither / Jm
        A[iWw] = (Tg - Tt) / Jw
        B[iWw, 0] = 1.0 / Jw
        A[iWs] = Tt / Js
        for k in range(nm):
            A[iq[k], iqd[k]] = 1.0
            A[iqd[k]] = Tt / Ji[k]
            A[iqd[k], iq[k]] -= wi[k] ** 2
            A[iqd[k], iqd[k]] -= 2 * zi[k] * wi[k]

        C = np.zeros((len(OUTPUTS), nx))
        C[0, iWw] = 1.0
        C[1, iq] = gel / n
        C[2, iDs] = cos_el / n
        C[2, iq] = cos_el * gx / n
        C[3] = enc
        C[4] = Tg / self.drives
        C[5, iDw] = 1.0
        C[6, iWw] = 1.0
        D = np.zeros((len(OUTPUTS), 3))
        self._A, self._B, self._C = A, B, C
        self._idx = {"motor_rate": iWm, "motor_torque_row": Tm, "enc": enc,
                     "angles": (iDm, iDw, iDs)}
        self._D, self._states = D, state_names(nm)
        self._matrices = self._plant = None

    @property
    def plant_matrices(self):
        """The closed loop as checked arrays and labels (made on first use, after the
        model's own finiteness check has named any parameter that overflows)."""
        if self._matrices is None:
            self._matrices = plant_matrices(self._A, self._B, self._C, self._D, INPUTS,
                                            OUTPUTS, self._states, name="gbt_azimuth")
        return self._matrices

    @property
    def plant(self):
        """The closed loop as a ``control.StateSpace`` (built from
        :attr:`plant_matrices` on first use)."""
        if self._plant is None:
            self._plant = self.plant_matrices.statespace()
        return self._plant

    # ------------------------------------------------------------------ API
    def __reduce__(self):
        # rebuilt from its parameters (the mapping proxy itself does not pickle)
        return (_rebuild, (dict(self.all_params), self.name, self.path, self.description))

    def parameter_rows(self, *, servo: bool = False) -> list[dict]:
        """One dict per parameter: name, value (SI, as in the file's order), unit,
        coordinate, provenance and note (source, reason or calibration target).

        Parameters
        ----------
        servo : bool
            Add the servo's parameters (:attr:`servo_params`) after the others.
        """
        params = self.all_params if servo else self.params
        return [{"name": k, "value": p.value, "unit": p.unit, "coordinate": p.coordinate,
                 "provenance": p.provenance, "note": p.note} for k, p in params.items()]

    def __repr__(self):
        cal = [k for k, p in self.params.items() if p.provenance == "calibrated"]
        return (f"TelescopeModel({self.name!r}, {self.plant_matrices.n} states, wheel_ratio="
                f"{self.wheel_ratio:.4g}, Tc={self.friction.Tc:.5g} N m, "
                f"Ts={self.friction.Ts:.5g} N m, calibrated={cal})")

    def with_values(self, **values) -> TelescopeModel:
        """This model with some parameters replaced, each marked assumed and set by the
        caller; name, path and description kept.

        Parameters
        ----------
        **values
            SI values by parameter name (:data:`~toolkit.models.schema.SCHEMA`; a sequence
            per mode for the per-mode parameters).

        Examples
        --------
        >>> from toolkit.models.telescope import gbt
        >>> stiff = gbt().with_values(truck_stiffness=2e10)
        >>> stiff.value("truck_stiffness"), stiff.params["truck_stiffness"].provenance
        (20000000000.0, 'assumed')
        """
        model = _make(self.all_params, values, name=self.name, path=self.path,
                      description=self.description)
        if not {"wheels", "gear_stiffness", "mu"} & set(values):  # the drives still hold
            model.drive_arrangement = self.drive_arrangement
        return model

    def value(self, name: str):
        """The SI value of parameter ``name``.

        Parameters
        ----------
        name : str
            The parameter's name, a key of ``params``.
        """
        if name not in self.all_params:
            raise check.ParameterError(
                "name", f"name must be one of {', '.join(self.all_params)}, got {name!r}")
        return self.all_params[name].value

    def motor_torque_output(self) -> tuple[np.ndarray, np.ndarray]:
        """The rows of the total motor torque (all drives, wheel coordinate, N m) on the
        plant's states and on its inputs ``friction``, ``rate``, ``dither``.

        Returns
        -------
        c : numpy.ndarray
            Its coefficients on the state.
        d : numpy.ndarray
            Its feedthrough from the three inputs (the rate loop's proportional gain on
            the rate command and the dither).
        """
        c = np.array(self._idx["motor_torque_row"], dtype=float)
        k = self.gains["rate_p"] * self.wheel_ratio
        return c, np.array([0.0, k, k])

    @property
    def pinion_friction(self) -> tuple[float, float]:
        """(Coulomb, stiction) friction torque per drive at the pinion, N m (wheel coord).

        The paper (section IV) bounds the friction torque at the pinion by 5642 N m
        (50,000 lb-in).
        """
        return self.friction.Tc / self.drives, self.friction.Ts / self.drives

    def linear_loop(self) -> ct.StateSpace:
        """The friction-free closed loop: the plant with its ``friction`` input removed."""
        return self.plant[:, ["rate", "dither"]]

    def steady_state(self, rate: float) -> np.ndarray:
        """State of steady sliding at a constant azimuth ``rate`` (rad/s), friction = -Tc sgn.

        With both integrators the equilibrium is unique: all rates equal
        ``wheel_ratio * rate``, no encoder error, the gear twisted by the Coulomb torque.

        Parameters
        ----------
        rate : float
            Azimuth rate, rad/s (azimuth coordinate).
        """
        rate = check.real_scalar("rate", rate)
        u = np.array([-self.friction.Tc * np.sign(rate), rate, 0.0])
        return np.linalg.solve(self._A, -self._B @ u)

    def track(self, rate: float, *, dither=None, duration: float = 40.0,
              dt: float | None = None, x0=None, start: str = "rest", seed: int = 0,
              **kw):
        """Simulate tracking at a constant azimuth rate with the reference simulator.

        Parameters
        ----------
        rate : float
            Azimuth rate command, rad/s (azimuth coordinate), e.g. ``0.3 * MDEG``.
        dither : toolkit.friction.dither.Dither or None
            Signal added to the rate command at the drives, azimuth rate, rad/s (the
            paper's 30 Hz, 0.18 deg/s, switched on at t = 0, is
            ``toolkit.simulation.protocol.PAPER_RUN.dither()``).
        duration, dt : float
            Simulated time and step, s. The default step is
            :func:`toolkit.simulation.steps.resolving_step`: 1 ms without dither (it resolves the
            undithered stick-slip; halving it moves the peak-to-peak error by 0.03 %),
            and with a dither a step that resolves it (0.1016 ms for a 30.7 Hz dither
            on this model: at 1 ms, 33 steps per period, the residual error carries a
            step artefact of several times its size). A longer step given with a dither
            gets a :class:`toolkit.simulation.steps.StepWarning`; ``result.dt`` is the step used.
        x0 : array_like or None
            Initial state; overrides ``start``.
        start : {"rest", "steady"}
            ``"rest"`` (default, as in the paper): the axis stands still at t = 0 on the
            commanded angle with every state zero, and tracking starts then.
            ``"steady"``: start from steady sliding (:meth:`steady_state`). Below the
            stick-slip onset both attract: from rest the axis limit-cycles, from steady
            sliding it keeps sliding (the law has no Stribeck drop).
        seed : int
            Seed of the rate-sensor noise and the wind (their runs are reproducible:
            the same seed gives the same run, bit for bit); unused without them.
        **kw
            Passed to :func:`toolkit.simulation.simulator.simulate` (``states=True``,
            ``breakaway=...``).

        Returns
        -------
        toolkit.simulation.simulator.SimulationResult
            With a sampled controller, an encoder resolution, rate noise or wind
            (:func:`toolkit.models.servo.uses_servo`), a
            :class:`toolkit.simulation.servo.ServoResult` of the servo's run
            (:func:`toolkit.models.servo_track.track_servo`): the mechanics' states, the
            controller's readings and drive besides.
        """
        # the simulator is imported on first use: a model built for design or analysis
        # (``dither select``, ``dither limit-cycle``) does not load it
        from toolkit.simulation.simulator import simulate
        from toolkit.simulation.steps import StepWarning, given_steps, step_for

        rate = check.real_scalar("rate", rate)
        check.choice("start", start, ("rest", "steady"))
        if x0 is None:
            x0 = self.steady_state(rate) if start == "steady" else np.zeros(self.plant_matrices.n)
        inputs = {"rate": rate}
        if dither is not None:
            inputs["dither"] = dither
        if servo.uses_servo(self):  # a sampled controller, sensors or wind
            from toolkit.models.servo_track import track_servo

            return track_servo(self, rate, inputs=inputs, duration=duration, dt=dt,
                                     x0=np.asarray(x0, float), steady=start == "steady",
                                     seed=seed, **kw)
        dt = step_for(self.plant, self.friction, dt=dt, inputs=inputs,  # warns at the caller's line
                      events=kw.get("events"))
        # the step is checked: simulate takes it as it is (no second check)
        with warnings.catch_warnings(), given_steps():
            warnings.simplefilter("ignore", StepWarning)
            return simulate(self.plant, self.friction, duration, dt=dt, inputs=inputs, x0=x0,
                            **kw)

    def commanded_angle(self, t, rate: float, *, coordinate: str = "azimuth"):
        """Commanded angle at times ``t`` (s) for a constant ``rate`` (rad/s, azimuth).

        The absolute angle of anything whose output is given relative to the command
        (``pinion_angle``, ``encoder_error``) is ``commanded_angle(t) + output``;
        ``coordinate="wheel"`` gives the commanded wheel (pinion) angle.

        Parameters
        ----------
        t : array_like
            Times, s.
        rate : float
            The constant azimuth rate command, rad/s (azimuth coordinate).
        coordinate : {"azimuth", "wheel"}
            The coordinate of the angle: the azimuth or the wheel (pinion).
        """
        t = check.finite_array("t", t)
        rate = check.real_scalar("rate", rate)
        check.choice("coordinate", coordinate, ("azimuth", "wheel"))
        scale = self.wheel_ratio if coordinate == "wheel" else 1.0
        return scale * rate * t

    def absolute(self, result, output: str, rate: float) -> np.ndarray:
        """Absolute angle from a run's relative output, for plots (rad).

        ``output`` is ``"pinion_angle"`` (wheel coordinate: commanded wheel angle plus the
        deviation) or ``"encoder_error"`` (azimuth: commanded azimuth plus the error);
        ``rate`` is the run's constant azimuth rate (rad/s), the command starting at 0.

        Parameters
        ----------
        result : toolkit.simulation.simulator.SimulationResult
            A run of this model.
        output : {"pinion_angle", "encoder_error"}
            The relative output.
        rate : float
            The run's constant azimuth rate, rad/s.
        """
        coord = {"pinion_angle": "wheel", "encoder_error": "azimuth"}
        check.choice("output", output, tuple(coord))
        return self.commanded_angle(result.t, rate, coordinate=coord[output]) + result[output]

    def margins(self) -> Margins:
        """Stability verdict, gain and phase margins of the rate and position loops, and
        the closed-loop poles.

        The rate loop is opened at the motor torque with the position loop open; the
        position loop is opened at the position-PI output with the rate loop closed.
        Friction is removed (its input held at zero). The margins of a loop whose closure
        is unstable are None, and the result names that loop and the unstable poles
        (:class:`~toolkit.models.margins.Margins`). With ``controller = "sampled"`` these
        are the sampled loop's (:func:`toolkit.models.servo.sampled_margins`).
        """
        if self.controller == "sampled":
            return servo.sampled_margins(self)
        f = np.logspace(-3, math.log10(300.0), 6000)  # 0.2 % steps in frequency
        L_rate, L_pos = self.loop_responses(f)
        return loop_margins(f, L_rate, L_pos, np.linalg.eigvals(self._A),
                            self._rate_loop_poles())

    def _rate_loop_poles(self) -> np.ndarray:
        """Poles of the rate loop closed alone (position loop open), rad/s, without the
        zero pole of the common angle of the bodies (no rate feedback holds it)."""
        Am, b, c_motor, _, mech = self._mechanics()
        Kv, Kvi = self.gains["rate_p"], self.gains["rate_i"]
        n = len(mech)
        A = np.zeros((n + 1, n + 1))  # states: rate-PI integral, then the mechanics
        A[0, 1:] = -c_motor  # its error: -motor rate (no command with the position open)
        A[1:, 0] = Kvi * b
        A[1:, 1:] = Am - Kv * np.outer(b, c_motor)
        free = np.zeros(n + 1)  # all angles together (relative to the command)
        free[[1 + mech.index(i) for i in self._idx["angles"]]] = 1.0
        return closure_poles(A, free=free)

    def _mechanics(self):
        """The mechanics without the controllers: state matrix, motor-torque input,
        motor-rate and encoder rows, and the indices of their states in the loop."""
        A = self._A
        nx = A.shape[0]
        iE, iZ, iWm = 0, 1, 3
        mech = [i for i in range(nx) if i not in (iE, iZ)]
        # mechanics alone (the controller's motor torque row taken out)
        Jm = self.inertias["motor"]
        Am = A.copy()
        Am[iWm] = A[iWm] - self._idx["motor_torque_row"] / Jm
        Am = Am[np.ix_(mech, mech)]
        b = np.zeros(len(mech))
        b[mech.index(iWm)] = 1.0 / Jm
        c_motor = np.zeros(len(mech))
        c_motor[mech.index(iWm)] = 1.0
        return Am, b, c_motor, self._idx["enc"][mech], mech

    def loop_responses(self, f) -> tuple[np.ndarray, np.ndarray]:
        """Open-loop frequency responses of the rate and position loops at ``f`` (Hz).

        Two complex arrays: ``L_rate = C_rate G_motor`` (motor torque to motor rate, wheel
        coordinate) opened at the motor torque; ``L_pos = C_pos wheel_ratio T`` (``T``: rate
        command to encoder angle) at the position-PI output; friction removed; sampled: z-plane.

        Parameters
        ----------
        f : array_like
            Frequencies, Hz, > 0.
        """
        if self.controller == "sampled":  # :func:`toolkit.models.servo.sampled_responses`
            return servo.sampled_responses(self, f)
        f = check.finite_array("f", f, positive_=True)
        Kv, Kvi = self.gains["rate_p"], self.gains["rate_i"]
        Kp, Kpi = self.gains["position_p"], self.gains["position_i"]
        Am, b, c_motor, c_enc, _ = self._mechanics()
        s = 2j * math.pi * f.reshape(-1)
        G = frequency_response(Am, b, np.vstack([c_motor, c_enc]), s.imag)[:, :, 0]
        G_motor, G_enc = G[:, 0], G[:, 1]
        C_rate = Kv + Kvi / s
        L_rate = C_rate * G_motor
        T = C_rate * G_enc / (1.0 + L_rate)
        L_pos = (Kp + Kpi / s) * self.wheel_ratio * T
        return L_rate.reshape(f.shape), L_pos.reshape(f.shape)


def _rebuild(params, name, path, description) -> TelescopeModel:
    """A pickled model, rebuilt from its parameters."""
    return TelescopeModel(params, name=name, path=path, description=description)


def _make(params: dict[str, Parameter], overrides: Mapping, **kw) -> TelescopeModel:
    params = dict(params)
    for key, val in overrides.items():
        if key not in FULL_SCHEMA:
            raise check.ParameterError(
                key, f"unknown parameter {key!r}; allowed: {', '.join(FULL_SCHEMA)}")
        old = params[key]
        params[key] = Parameter(check_value(key, val), old.unit, old.coordinate, "assumed",
                                "set by the caller", origin="caller")
    check_modes(params)
    return TelescopeModel(params, **kw)


@keywords
def from_toml(path, **overrides) -> TelescopeModel:
    """Load a telescope model from an axis file.

    Parameters
    ----------
    path : str or os.PathLike
        The file: either an axis file (``name``, ``base``, ``[parameters]`` with units,
        see :mod:`toolkit.models.axisfile`) or a complete file of the schema of
        ``toolkit/models/data/gbt.toml`` (each top-level table one parameter of
        :data:`~toolkit.models.schema.SCHEMA` with ``value``, ``unit``, ``coordinate``,
        ``provenance`` and optionally ``source``, ``reason`` or ``target``).
    **overrides
        Parameter values in SI that replace the file's (see :func:`gbt`).

    Raises
    ------
    ValueError
        Naming the key, for an unknown or missing parameter, a unit of the wrong
        dimension, a non-finite value, a negative inertia or stiffness, a damping outside
        [0, 1), an unknown provenance, a wrong coordinate, and so on.
    """
    if not isinstance(path, str | os.PathLike):
        raise check.ParameterTypeError(
            "path", f"path must be a file path (str or os.PathLike), got {path!r} of type "
                    f"{type(path).__name__}")
    p = Path(path)
    if not p.is_file():
        raise check.ParameterError(
            "path", f"path must be an existing TOML file, got {str(path)!r}")
    name, params, description = axisfile.load(p)
    arrangement = drives.read_drives(p, params)
    model = _make(drives.apply_drives(params, arrangement), overrides, name=name,
                  path=p.resolve(), description=description)
    model.drive_arrangement = arrangement
    return model


@keywords
def gbt(**overrides) -> TelescopeModel:
    """The representative, calibrated GBT-like azimuth model.

    It meets every target of the paper (:mod:`toolkit.calibration.paper`), undithered and
    dithered: the stick-slip amplitude and onset, the undithered elevation error, the
    Fig. 8 optimum near 0.18 deg/s and the errors the paper's 30 Hz dither leaves; its
    stiff drive chain (truck attachment and gears) brings the dish into the dither's path
    (docs/guide/dither-error.md). ``toolkit/models/data/gbt.toml`` holds the parameters;
    an axis file's ``base = "gbt"`` starts from them.

    Parameters
    ----------
    **overrides
        Parameter values in SI by name (see :data:`~toolkit.models.schema.SCHEMA` and
        ``toolkit/models/data/gbt.toml``), e.g. ``gbt(mu=0.002, a=1.3)``; an overridden
        parameter's provenance becomes ``"assumed"`` with the note "set by the caller".

    Raises
    ------
    ValueError
        For an unknown parameter name (naming it) or an invalid value.

    Examples
    --------
    >>> from toolkit.models.telescope import gbt
    >>> model = gbt()
    >>> model.name, model.plant.nstates
    ('GBT-like azimuth', 16)
    >>> f"Tc = {model.friction.Tc:.0f} N m at the wheels, Ts/Tc = {model.friction.ratio:.2f}"
    'Tc = 51786 N m at the wheels, Ts/Tc = 1.25'
    >>> gbt(mu=0.002).friction.Tc > model.friction.Tc
    True
    """
    return from_toml(GBT_TOML, **overrides)


@keywords
def gbt_soft_drive(**overrides) -> TelescopeModel:
    """The GBT-like azimuth axis with compliant drives, calibrated to the paper's
    undithered results only.

    Its truck attachment (5e8 N m/rad) and gears (1e8 N m/rad) are compliant enough for
    the local wheel-truck mode to lie near 20 Hz, below the 30 Hz dither: the dither
    moves the wheels and barely the dish, and its dithered errors are 20 to 100 times
    below the paper's 0.08 and 0.014 mdeg, while the undithered targets are met.
    Kept for the study of what sets the error a dither leaves
    (``python -m toolkit.studies.mechanism --model gbt-soft-drive``,
    docs/guide/dither-error.md) and as one of the reference axes of the design's accuracy
    study (docs/guide/design-accuracy.md); everything else uses :func:`gbt`. The
    parameters are ``toolkit/models/data/gbt_soft_drive.toml``, an axis file on the
    built-in base.

    Parameters
    ----------
    **overrides
        Parameter values in SI by name, as for :func:`gbt`.
    """
    return from_toml(GBT_SOFT_DRIVE_TOML, **overrides)


@keywords
def gbt_dithered(**overrides) -> TelescopeModel:
    """Deprecated name of :func:`gbt`, which now meets the paper's dithered targets too.

    Warns (``DeprecationWarning``) and returns ``gbt(**overrides)``; the name goes in the
    next release.

    Parameters
    ----------
    **overrides
        Parameter values in SI by name, as for :func:`gbt`.
    """
    warnings.warn("gbt_dithered() is now gbt(), the built-in model that meets every target "
                  "of the paper; call gbt() (the old name goes in the next release)",
                  DeprecationWarning, stacklevel=2)
    return gbt(**overrides)
