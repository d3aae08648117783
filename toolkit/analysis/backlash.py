"""An axis driven through gears with backlash: exact contact phases, periodic orbits.

The load (the axis, inertia ``J``) is driven by one or more drives; drive ``i`` is a motor
of inertia ``Jm_i`` whose pinion meshes with the bull gear through a mesh of stiffness
``k_i``, damping ``c_i`` and play ``b_i`` (all referred to the axis: the gear ratio is
folded into the motor's inertia, torque and angle; an assumption of the model). With
``delta_i = theta_m,i - theta`` the mesh's torque on the load is the dead zone::

    tau_i = k_i (delta_i - s_i b_i/2) + c_i (omega_m,i - omega)   in contact, s_i = sgn(delta_i),
    tau_i = 0                                                    while |delta_i| < b_i/2,

(Nordin and Gutman's dead-zone model: the damping acts only in contact, and a damped mesh
may pull for an instant before it opens; assumed). The motors follow
``Jm_i omega_m,i' = u_i - tau_i - cm_i omega_m,i`` with ``u_i = u/n + bias_i`` (a
counter-torque pair: biases of opposite signs keep the two pinions on opposite flanks);
the load ``J omega' = sum tau_i - cl omega + T_f`` with the friction torque ``T_f`` of
Coulomb friction ``Tc`` and stiction ``Ts`` (slip ``-Tc sgn omega``; stick holds
``omega = 0`` while ``|sum tau_i| <= Ts``), or none.

The servo (:class:`Servo`) is either a PI position loop on the axis angle with a motor
rate loop (``u = kp (r - theta) + ki z - kv mean(omega_m)``, ``z' = r - theta``) or a
PI rate loop on the motors' mean rate (``u = kp e + ki z``, ``e = z' = rate + d(t) -
mean(omega_m)``) with an optional sine dither ``d(t) = d0 sin(2 pi f t)`` added to the
rate command, as the toolkit's dither is (its amplitude in rad/s). The dither is carried
by a harmonic oscillator in the state, so that every phase is an autonomous affine flow
``x' = A x + w``.

Every contact mode (each mesh apart, or on its positive or negative flank) and friction
mode (slip in either sense, stick) is such a flow; it is propagated exactly by matrix
exponentials and its end found by root-finding on the exact solution
(:class:`toolkit.analysis.orbit.Flow`): there is no time stepping.
:func:`simulate_backlash` runs the hybrid system from a state;
:func:`toolkit.analysis.backlash_orbit.backlash_orbit` finds the periodic orbit (a limit
cycle of the loop with backlash) as the fixed point of the return map to the section
where drive 0's mesh closes on its positive flank, by Newton's method with the exact
Jacobian (transition and saltation matrices).

References
----------
.. [1] M. Nordin and P.-O. Gutman, "Controlling mechanical systems with backlash - a
   survey", Automatica 38(10), 2002: the dead-zone model of a mesh with backlash.
.. [2] H. Olsson and K. J. Astrom, "Friction generated limit cycles", IEEE TCST 9(4),
   2001: periodic orbits of piecewise-linear loops from the hybrid flow.
"""

from __future__ import annotations

import math
from dataclasses import KW_ONLY, dataclass, field
from itertools import product

import numpy as np

from toolkit.analysis.orbit import Flow
from toolkit.core import checks as check
from toolkit.core import summary as _summary
from toolkit.core.signature import keywords
from toolkit.errors import ParameterError

__all__ = ["Drive", "Servo", "GearedAxis", "BacklashRun", "simulate_backlash"]

_FEEDBACKS = ("position", "rate")
#: grid points per shortest period of the event search (:meth:`GearedAxis.grid_step`)
GRID_PER_PERIOD = 160


@keywords
@dataclass(frozen=True)
class Drive:
    """One drive: a motor and its pinion's mesh with the bull gear, referred to the axis.

    Parameters
    ----------
    inertia : float
        Motor and pinion inertia referred to the axis (times the gear ratio squared),
        kg m^2, > 0.
    stiffness : float
        Mesh (and pinion shaft) stiffness referred to the axis, N m/rad, > 0.
    play : float
        The whole backlash of the mesh referred to the axis, rad, > 0.
    damping : float
        Mesh damping in contact, N m s/rad, >= 0 (assumed where not measured).
    bias : float
        Bias torque added to this drive's command, N m (referred to the axis): the
        counter-torque of a pair, opposite in sign to its partner's.
    torque_limit : float
        Largest torque the motor gives, referred to the axis, N m, > 0 (``inf``: none).
    motor_damping : float
        Viscous torque of the motor per unit rate, N m s/rad, >= 0.
    """

    inertia: float
    stiffness: float
    _: KW_ONLY
    play: float
    damping: float = 0.0
    bias: float = 0.0
    torque_limit: float = math.inf
    motor_damping: float = 0.0

    def __post_init__(self):
        set_ = object.__setattr__
        set_(self, "inertia", check.magnitude("inertia", self.inertia, unit="kg m^2"))
        set_(self, "stiffness", check.magnitude("stiffness", self.stiffness, unit="N m/rad"))
        set_(self, "play", check.magnitude("play", self.play, unit="rad"))
        set_(self, "damping", check.nonnegative("damping", self.damping))
        set_(self, "bias", check.real_scalar("bias", self.bias))
        set_(self, "motor_damping", check.nonnegative("motor_damping", self.motor_damping))
        lim = self.torque_limit
        if not (isinstance(lim, int | float | np.integer | np.floating)
                and not isinstance(lim, bool | np.bool_)
                and (lim == math.inf or (math.isfinite(lim) and lim > 0))):
            raise ParameterError("torque_limit", f"torque_limit must be > 0 N m or inf (no "
                                                 f"limit), got {lim!r}")
        set_(self, "torque_limit", float(lim))


@keywords
@dataclass(frozen=True)
class Servo:
    """The axis servo: a PI position loop with a motor rate loop, or a PI rate loop.

    Parameters
    ----------
    kp : float
        Proportional gain: N m/rad (position) or N m s/rad (rate), > 0.
    ki : float
        Integral gain: N m/(rad s) (position) or N m/rad (rate), >= 0.
    kv : float
        Motor rate feedback of the position loop, N m s/rad, >= 0 (must be 0 for the
        rate loop, whose rate feedback is ``kp``).
    feedback : {"position", "rate"}
        The loop closed: the axis angle (set-point ``setpoint``) or the motors' mean rate
        (command ``rate`` plus the dither).
    setpoint : float
        Angle command of the position loop, rad.
    rate : float
        Rate command of the rate loop, rad/s.
    dither : tuple of float, optional
        ``(d0, f)``: a sine dither of amplitude ``d0`` (rad/s) and frequency ``f`` (Hz)
        added to the rate command; rate loop only.
    kpp, kip : float
        A PI position loop over the rate loop (rate loop only): the rate command is
        ``rate + d(t) + kpp e + kip int e`` with the pointing error ``e = theta_cmd -
        theta``, ``theta_cmd' = rate`` (1/s and 1/s^2, >= 0; 0 and 0: no position loop).
    """

    kp: float
    ki: float
    _: KW_ONLY
    kv: float = 0.0
    feedback: str = "position"
    setpoint: float = 0.0
    rate: float = 0.0
    dither: tuple | None = None
    kpp: float = 0.0
    kip: float = 0.0

    def __post_init__(self):
        set_ = object.__setattr__
        set_(self, "kp", check.positive("kp", self.kp))
        set_(self, "kpp", check.nonnegative("kpp", self.kpp))
        set_(self, "kip", check.nonnegative("kip", self.kip))
        if self.feedback == "position" and (self.kpp or self.kip):
            raise ParameterError("kpp", "the position loop over a rate loop needs "
                                        "feedback='rate'")
        set_(self, "ki", check.nonnegative("ki", self.ki))
        set_(self, "kv", check.nonnegative("kv", self.kv))
        set_(self, "feedback", check.choice("feedback", self.feedback, _FEEDBACKS))
        set_(self, "setpoint", check.real_scalar("setpoint", self.setpoint))
        set_(self, "rate", check.real_scalar("rate", self.rate))
        if self.feedback == "rate" and self.kv != 0.0:
            raise ParameterError("kv", f"kv must be 0 for the rate loop (its rate feedback "
                                       f"is kp), got {self.kv!r}")
        if self.dither is not None:
            if self.feedback != "rate":
                raise ParameterError("dither", "dither is added to the rate command: it "
                                               "needs feedback='rate'")
            try:
                d0, f = self.dither
            except (TypeError, ValueError):
                raise ParameterError("dither", f"dither must be (amplitude rad/s, frequency "
                                               f"Hz), got {self.dither!r}") from None
            set_(self, "dither", (check.nonnegative("dither amplitude", d0),
                                  check.positive("dither frequency", f)))


@keywords
@dataclass(frozen=True)
class GearedAxis:
    """An axis of inertia ``J`` driven through the meshes of its drives (module text).

    Parameters
    ----------
    drives : sequence of Drive
        One or more drives; the servo's torque is shared equally, each drive adding its
        bias.
    inertia : float
        The axis' inertia (structure, bull gear), kg m^2, > 0.
    servo : Servo
        The loop closed around the axis.
    damping : float
        Viscous torque of the axis per unit rate, N m s/rad, >= 0.
    coulomb, stiction : float
        Coulomb and stiction torques of the axis bearings, N m, ``0 <= Tc <= Ts``;
        ``coulomb = 0`` for an axis without dry friction (its stiction is then not
        used: the axis never sticks).
    """

    drives: tuple
    inertia: float
    _: KW_ONLY
    servo: Servo
    damping: float = 0.0
    coulomb: float = 0.0
    stiction: float = 0.0
    _flows: dict = field(default_factory=dict, init=False, repr=False, compare=False)

    def __post_init__(self):
        drives = tuple(self.drives) if not isinstance(self.drives, Drive) else (self.drives,)
        if not drives or not all(isinstance(d, Drive) for d in drives):
            raise ParameterError("drives", f"drives must be one or more Drive, got "
                                           f"{self.drives!r}")
        set_ = object.__setattr__  # frozen: the flows made from the fields are kept
        set_(self, "drives", drives)
        set_(self, "inertia", check.magnitude("inertia", self.inertia, unit="kg m^2"))
        if not isinstance(self.servo, Servo):
            raise ParameterError("servo", f"servo must be a Servo, got {self.servo!r}")
        set_(self, "damping", check.nonnegative("damping", self.damping))
        set_(self, "coulomb", check.nonnegative("coulomb", self.coulomb))
        set_(self, "stiction", check.nonnegative("stiction", self.stiction))
        if self.stiction < self.coulomb:
            raise ParameterError("stiction", f"stiction must be >= coulomb "
                                             f"({self.coulomb!r} N m), got {self.stiction!r}")

    # ------------------------------------------------------------------ layout
    @property
    def n_drives(self) -> int:
        """Number of drives."""
        return len(self.drives)

    @property
    def has_friction(self) -> bool:
        """Whether the axis has dry friction (its friction modes are switched)."""
        return self.coulomb > 0.0

    @property
    def has_dither(self) -> bool:
        """Whether the servo carries a dither (two oscillator states)."""
        return self.servo.dither is not None and self.servo.dither[0] > 0.0

    @property
    def state_names(self) -> list:
        """The states in order: ``theta_m``, ``omega_m`` of each drive (``theta_m0``,
        ``omega_m0``, ...), ``theta``, ``omega``, the rate or position integral ``z``; for
        the rate loop the pointing error ``e`` and its integral ``zp``; the dither
        oscillator's sine and cosine ``p``, ``q``."""
        names = [f"{k}{i}" for i in range(self.n_drives) for k in ("theta_m", "omega_m")]
        names += ["theta", "omega", "z"]
        if self.servo.feedback == "rate":
            names += ["e", "zp"]
        if self.has_dither:
            names += ["p", "q"]
        return names

    @property
    def n_states(self) -> int:
        """Number of states (:attr:`state_names`)."""
        return len(self.state_names)

    def index(self, name: str, i: int = 0) -> int:
        """Position of a state in the state vector.

        Parameters
        ----------
        name : str
            One of :attr:`state_names` without the drive's number (``theta_m``,
            ``omega_m``: drive ``i``).
        i : int
            The drive, for ``theta_m`` and ``omega_m``.
        """
        key = f"{name}{i}" if name in ("theta_m", "omega_m") else name
        return self.state_names.index(key)

    def modes(self):
        """Every mode: ``(contacts, slip)``, ``contacts`` a tuple of -1, 0, 1 per drive,
        ``slip`` -1, 0 (stick) or 1 (``None`` without dry friction)."""
        slips = (-1, 0, 1) if self.has_friction else (None,)
        return [(c, s) for c in product((-1, 0, 1), repeat=self.n_drives) for s in slips]

    # ------------------------------------------------------------------ affine rows
    def _row(self):
        return np.zeros(self.n_states + 1)

    def mesh_torque_row(self, i: int, contact: int) -> np.ndarray:
        """Row ``r`` with ``tau_i = r @ [x, 1]`` in the contact state ``contact``.

        Parameters
        ----------
        i : int
            The drive.
        contact : {-1, 0, 1}
            Its mesh: on the negative flank, apart, on the positive flank.
        """
        r = self._row()
        if contact == 0:
            return r
        d = self.drives[i]
        r[self.index("theta_m", i)] += d.stiffness
        r[self.index("theta")] -= d.stiffness
        r[-1] -= contact * d.stiffness * d.play / 2
        r[self.index("omega_m", i)] += d.damping
        r[self.index("omega")] -= d.damping
        return r

    def rate_command_row(self) -> np.ndarray:
        """Row of the rate loop's command ``rate + d + kpp e + kip zp`` (rate loop)."""
        sv = self.servo
        r = self._row()
        r[-1] += sv.rate
        r[self.index("e")] += sv.kpp
        r[self.index("zp")] += sv.kip
        if self.has_dither:
            r[self.index("p")] += sv.dither[0]
        return r

    def command_row(self) -> np.ndarray:
        """Row of the servo's torque ``u`` (before its share and the biases)."""
        sv, n = self.servo, self.n_drives
        r = self._row()
        r[self.index("z")] += sv.ki
        if sv.feedback == "position":
            for i in range(n):
                r[self.index("omega_m", i)] -= sv.kv / n
            r[self.index("theta")] -= sv.kp
            r[-1] += sv.kp * sv.setpoint
        else:
            err = self.rate_command_row()
            for i in range(n):
                err[self.index("omega_m", i)] -= 1.0 / n
            r += sv.kp * err
        return r

    def motor_torque_row(self, i: int) -> np.ndarray:
        """Row of drive ``i``'s motor torque ``u_i = u/n + bias_i``.

        Parameters
        ----------
        i : int
            The drive.
        """
        r = self.command_row() / self.n_drives
        r[-1] += self.drives[i].bias
        return r

    def matrices(self, mode):
        """``(A, w)`` of the affine flow ``x' = A x + w`` in ``mode``.

        Parameters
        ----------
        mode : tuple
            ``(contacts, slip)``, see :meth:`modes`.
        """
        contacts, slip = mode
        n, N = self.n_drives, self.n_states
        M = np.zeros((N, N + 1))
        total = self._row()
        for i, d in enumerate(self.drives):
            tau = self.mesh_torque_row(i, contacts[i])
            total += tau
            M[self.index("theta_m", i), self.index("omega_m", i)] = 1.0
            acc = self.motor_torque_row(i) - tau
            acc[self.index("omega_m", i)] -= d.motor_damping
            M[self.index("omega_m", i)] = acc / d.inertia
        th, om = self.index("theta"), self.index("omega")
        M[th, om] = 1.0
        if slip != 0:  # sliding (or no dry friction): the axis' own equation
            acc = total.copy()
            acc[om] -= self.damping
            if slip is not None:
                acc[-1] -= slip * self.coulomb
            M[om] = acc / self.inertia
        sv = self.servo
        z = self.index("z")
        if sv.feedback == "position":
            M[z, th] = -1.0
            M[z, -1] = sv.setpoint
        else:
            M[z] = self.rate_command_row()
            for i in range(n):
                M[z, self.index("omega_m", i)] -= 1.0 / n
            M[self.index("e"), om] = -1.0
            M[self.index("e"), -1] = sv.rate
            M[self.index("zp"), self.index("e")] = 1.0
            if self.has_dither:
                wd = 2 * math.pi * sv.dither[1]
                M[self.index("p"), self.index("q")] = wd
                M[self.index("q"), self.index("p")] = -wd
        return M[:, :N], M[:, N]

    def event_rows(self, mode):
        """The rows ``g`` (on ``[x, 1]``, positive inside ``mode``) whose zero ends it,
        and for each its kind: ``("mesh", i)``, ``("slip",)``, ``("stick", +-1)``,
        ``("limit", i)``.

        Parameters
        ----------
        mode : tuple
            ``(contacts, slip)``, see :meth:`modes`.
        """
        contacts, slip = mode
        rows, kinds = [], []
        for i, d in enumerate(self.drives):
            r = self._row()
            r[self.index("theta_m", i)] = 1.0
            r[self.index("theta")] = -1.0  # delta_i
            if contacts[i] == 0:
                hi = -r.copy()
                hi[-1] += d.play / 2
                lo = r.copy()
                lo[-1] += d.play / 2
                rows += [hi, lo]
                kinds += [("mesh", i), ("mesh", i)]
            else:
                g = contacts[i] * r
                g[-1] -= d.play / 2
                rows.append(g)
                kinds.append(("mesh", i))
            if math.isfinite(d.torque_limit):
                u = self.motor_torque_row(i)
                for sgn in (1, -1):
                    g = -sgn * u
                    g[-1] += d.torque_limit
                    rows.append(g)
                    kinds.append(("limit", i))
        if slip in (1, -1):
            g = self._row()
            g[self.index("omega")] = slip
            rows.append(g)
            kinds.append(("slip",))
        elif slip == 0:
            total = sum(self.mesh_torque_row(i, contacts[i]) for i in range(self.n_drives))
            for sgn in (1, -1):
                g = -sgn * total
                g[-1] += self.stiction
                rows.append(g)
                kinds.append(("stick", sgn))
        return np.array(rows), kinds

    def grid_step(self) -> float:
        """The event search's grid step, s: 1/:data:`GRID_PER_PERIOD` of the shortest
        period among the flows' eigenvalues and the dither's.

        An event function that dips below zero and back between two grid points is not
        seen (:class:`toolkit.analysis.orbit.Flow` brackets on the grid): with 40 points
        a period, the stuck wheel of the counter-torqued test pair at its stickiest
        friction corner missed three breakaways in 4 s, dips of 0.7 ms under the 0.84
        ms grid that the reference simulator found
        (tests/analysis/test_backlash_reference.py); with 160 the two agree."""
        fastest = 0.0
        for mode in [((1,) * self.n_drives, 1 if self.has_friction else None),
                     ((0,) * self.n_drives, 1 if self.has_friction else None)]:
            A, _ = self.matrices(mode)
            fastest = max(fastest, float(np.max(np.abs(np.linalg.eigvals(A)))))
        if self.has_dither:
            fastest = max(fastest, 2 * math.pi * self.servo.dither[1])
        return 2 * math.pi / fastest / GRID_PER_PERIOD if fastest > 0 else 1e-2

    def flow(self, mode) -> Flow:
        """The exact flow of ``mode`` with its event rows (made once, then kept).

        Parameters
        ----------
        mode : tuple
            ``(contacts, slip)``, see :meth:`modes`.
        """
        if mode not in self._flows:
            A, w = self.matrices(mode)
            rows, kinds = self.event_rows(mode)
            self._flows[mode] = (Flow(A, w, rows, self.grid_step()), kinds)
        return self._flows[mode]

    def closed_contacts(self) -> tuple:
        """The flank each mesh rests on with the servo idle: that of its bias (the
        positive flank for no bias)."""
        return tuple(-1 if d.bias < 0 else 1 for d in self.drives)

    def linear_plant(self):
        """The loop with every mesh closed on the flank of its bias, as a plant in the
        toolkit's convention (docs/conventions.md), rate loop only.

        Valid while no mesh opens (the design's backlash constraint keeps it so): the
        play and the biases then shift the motors' angles by constants and drop out of
        the deviations. The dither oscillator is replaced by the input ``dither``.

        Returns
        -------
        control.StateSpace
            Inputs ``friction`` (N m at the axis), ``rate``, ``dither`` (rad/s, added to
            the rate command); outputs ``velocity`` (the axis rate the bearing friction
            reads, rad/s), ``cross_elevation_error`` (the pointing error ``e``, rad),
            ``mesh_torque{i}`` and ``motor_torque{i}`` (N m, deviations from the biases).
        """
        import control as ct

        if self.servo.feedback != "rate":
            raise ParameterError("servo", "servo: the linear plant is the rate loop's (feedback="
                                          "'rate'), with a rate and a dither input")
        from dataclasses import replace

        def variant(rate, d0):
            sv = replace(self.servo, rate=rate, dither=(d0, 1.0) if d0 else None)
            return GearedAxis(drives=self.drives, inertia=self.inertia, servo=sv,
                              damping=self.damping)

        mode = (self.closed_contacts(), None)
        base = variant(0.0, 0.0)
        A, w0 = base.matrices(mode)
        N = base.n_states
        w1 = variant(1.0, 0.0).matrices(mode)[1]
        dith = variant(0.0, 1.0)
        Ad = dith.matrices(mode)[0][:N, dith.index("p")]
        B = np.zeros((N, 3))
        B[base.index("omega"), 0] = 1.0 / self.inertia
        B[:, 1] = w1 - w0
        B[:, 2] = Ad
        rows, D, names = [], [], []
        e_v = np.zeros(N)
        e_v[base.index("omega")] = 1.0
        rows.append(e_v)
        D.append([0.0, 0.0, 0.0])
        names.append("velocity")
        e_e = np.zeros(N)
        e_e[base.index("e")] = 1.0
        rows.append(e_e)
        D.append([0.0, 0.0, 0.0])
        names.append("cross_elevation_error")
        for i in range(self.n_drives):
            rows.append(base.mesh_torque_row(i, mode[0][i])[:N])
            D.append([0.0, 0.0, 0.0])
            names.append(f"mesh_torque{i}")
        for i in range(self.n_drives):
            u0 = base.motor_torque_row(i)
            u1 = variant(1.0, 0.0).motor_torque_row(i)
            ud = dith.motor_torque_row(i)
            rows.append(u0[:N])
            # the rate's feedthrough: the constant of u1 less u0's (the bias cancels)
            D.append([0.0, u1[-1] - u0[-1], ud[dith.index("p")]])
            names.append(f"motor_torque{i}")
        return ct.ss(A, B, np.array(rows), np.array(D), inputs=["friction", "rate", "dither"],
                     outputs=names, states=base.state_names, name="geared axis")

    # ------------------------------------------------------------------ states
    def initial_state(self, *, theta=0.0, omega=0.0, deltas=None):
        """A state at rest relative to the axis, each mesh closed on its bias' flank.

        Parameters
        ----------
        theta, omega : float
            The axis' angle (rad) and rate (rad/s); the motors move with it.
        deltas : sequence of float, optional
            Each mesh's ``theta_m - theta``, rad; default: the flank of its bias (or the
            positive flank), pressed by the bias.

        Returns
        -------
        numpy.ndarray
            The state; the dither oscillator at phase 0.
        """
        x = np.zeros(self.n_states)
        x[self.index("theta")] = theta
        x[self.index("omega")] = omega
        for i, d in enumerate(self.drives):
            if deltas is None:
                s = -1.0 if d.bias < 0 else 1.0
                dl = s * d.play / 2 + d.bias / d.stiffness
            else:
                dl = float(deltas[i])
            x[self.index("theta_m", i)] = theta + dl
            x[self.index("omega_m", i)] = omega
        if self.has_dither:
            x[self.index("q")] = 1.0  # p = sin, q = cos of the dither's phase
        return x

    def mode_of(self, x) -> tuple:
        """The mode a state starts in (meshes by their ``delta``, the axis by its rate:
        at rest it sticks when the meshes' torque is within the stiction).

        Parameters
        ----------
        x : array_like
            The state.
        """
        x = np.asarray(x, dtype=float)
        contacts = []
        for i, d in enumerate(self.drives):
            dl = x[self.index("theta_m", i)] - x[self.index("theta")]
            contacts.append(0 if abs(dl) <= d.play / 2 else (1 if dl > 0 else -1))
        contacts = tuple(contacts)
        if not self.has_friction:
            return contacts, None
        om = x[self.index("omega")]
        if om != 0.0:
            return contacts, 1 if om > 0 else -1
        total = sum(self.mesh_torque_row(i, contacts[i]) for i in range(self.n_drives))
        T = total @ np.append(x, 1.0)
        return contacts, (0 if abs(T) <= self.stiction else (1 if T > 0 else -1))

    def next_mode(self, mode, kind, xa):
        """The mode entered at an event of ``kind`` in ``mode`` at the state ``xa``.

        Parameters
        ----------
        mode : tuple
            The mode that ends.
        kind : tuple
            The event's kind (:meth:`event_rows`).
        xa : ndarray
            The augmented state at the event.
        """
        contacts, slip = mode
        if kind[0] == "mesh":
            i = kind[1]
            c = list(contacts)
            if contacts[i] == 0:
                dl = xa[self.index("theta_m", i)] - xa[self.index("theta")]
                c[i] = 1 if dl > 0 else -1
            else:
                c[i] = 0
            return tuple(c), slip
        if kind[0] == "slip":  # the axis comes to rest: stick, or slip back
            total = sum(self.mesh_torque_row(i, contacts[i]) for i in range(self.n_drives))
            T = total @ xa
            if abs(T) <= self.stiction:
                return contacts, 0
            return contacts, 1 if T > 0 else -1
        if kind[0] == "stick":
            return contacts, kind[1]
        return mode  # a torque limit: reported by the caller


@keywords
@dataclass(repr=False)
class BacklashRun(_summary.Summary):
    """The events of a run of :func:`simulate_backlash`.

    Parameters
    ----------
    times : numpy.ndarray
        Event times, s (the start first).
    states : numpy.ndarray
        States at the events, one per row.
    modes : list
        The mode entered at each event (the start's first).
    kinds : list
        Each event's kind (``None`` for the start).
    limit : tuple or None
        ``(t, drive)`` where a motor reached its torque limit (the run stops there: the
        model does not saturate), else None.
    """

    times: np.ndarray
    states: np.ndarray
    _: KW_ONLY
    modes: list
    kinds: list
    limit: tuple | None = None

    def _summary(self):
        n_drives = len(self.modes[0][0]) if self.modes else 0
        end = "stopped at a torque limit" if self.limit is not None else "ran to its end"
        rows = [("duration", float(self.times[-1]), "s"),
                ("events", len(self.times) - 1, ""),
                ("friction reversals and stops", sum(1 for k in self.kinds if k == ("slip",)),
                 "")]
        rows += [(f"mesh openings, drive {i}", self.openings(i), "") for i in range(n_drives)]
        if self.limit is not None:
            rows += [("torque limit reached at", float(self.limit[0]), "s"),
                     ("by drive", int(self.limit[1]), "")]
        return f"BacklashRun: {n_drives} drive(s), {end}", rows

    def openings(self, i: int, *, after: float = 0.0) -> int:
        """How often drive ``i``'s mesh left contact after time ``after`` (s).

        Parameters
        ----------
        i : int
            The drive.
        after : float
            Events before this time (a start-up) are not counted, s.
        """
        count = 0
        for k in range(1, len(self.modes)):
            if self.times[k] > after and self.modes[k - 1][0][i] != 0 \
                    and self.modes[k][0][i] == 0:
                count += 1
        return count


@keywords
def simulate_backlash(axis, *, t_end, x0=None, max_events=100000):
    """Run the hybrid system exactly from ``x0`` to ``t_end`` (module text).

    Parameters
    ----------
    axis : GearedAxis
        The axis and its servo.
    t_end : float
        Duration, s, > 0.
    x0 : array_like, optional
        Initial state (:meth:`GearedAxis.initial_state` by default).
    max_events : int
        Events allowed, >= 1; more is a :class:`~toolkit.errors.ParameterError` (a
        chattering contact).

    Returns
    -------
    BacklashRun
        The events; the last row is the state at ``t_end`` (or at a torque limit).
    """
    t_end = check.positive("t_end", t_end)
    max_events = check.integer("max_events", max_events, minimum=1)
    x = axis.initial_state() if x0 is None else check.finite_array("x0", x0)
    if x.shape != (axis.n_states,):
        raise ParameterError("x0", f"x0 must have {axis.n_states} states, got shape "
                                   f"{x.shape}")
    mode = axis.mode_of(x)
    xa = np.append(x, 1.0)
    t = 0.0
    times, states, modes, kinds = [0.0], [x.copy()], [mode], [None]
    for _ in range(max_events):
        fl, kk = axis.flow(mode)
        ev = fl.first_event(xa, t_end - t)
        if ev is None or t + ev[0] >= t_end:
            xa = fl.at(xa, t_end - t)
            times.append(t_end)
            states.append(xa[:-1].copy())
            modes.append(mode)
            kinds.append(("end",))
            return BacklashRun(np.array(times), np.array(states), modes=modes, kinds=kinds)
        dt, xa, i = ev
        t += dt
        kind = kk[i]
        times.append(t)
        states.append(xa[:-1].copy())
        if kind[0] == "limit":
            modes.append(mode)
            kinds.append(kind)
            return BacklashRun(np.array(times), np.array(states), modes=modes, kinds=kinds,
                               limit=(t, kind[1]))
        mode = axis.next_mode(mode, kind, xa)
        if mode[1] == 0:
            xa[axis.index("omega")] = 0.0  # the stick holds the rate at zero exactly
        modes.append(mode)
        kinds.append(kind)
    raise ParameterError("max_events", f"more than max_events = {max_events} contact or "
                                       f"friction events before t_end = {t_end:g} s (the "
                                       f"contact chatters); raise max_events")
