"""An axis file's drives as meshes with their play: the model's loop with one motor per
drive group and each group's mesh a dead zone.

The axis model of a file with ``[[drives]]`` (:class:`toolkit.models.telescope.TelescopeModel`,
or :class:`toolkit.models.elevation.ElevationModel`; :mod:`toolkit.models.drives`) lumps
every motor into one, behind one gear spring whose mesh never opens.
:class:`AxisGears` takes that loop apart at the gears: drive group ``g`` (``n_g``
identical drives of stiffness ``k_g`` and play ``b_g`` per mesh, bias
``B_g`` per drive) gets its own motor, of inertia ``Jm n_g / N`` (``Jm`` the lumped
motors', ``N`` the drives), and its own mesh, whose torque on the wheels is the dead zone
of :mod:`toolkit.analysis.backlash`::

    tau_g = n_g k_g (delta_g - s_g b_g/2) + c_g (omega_m,g - omega_w)   on flank s_g = +-1,
    tau_g = 0                                                          while |delta_g| < b_g/2,

``delta_g`` the motor's angle less the load side of the lumped mesh (the wheels' angle of
an azimuth axis; the structure's and its modes' at the bull gear of an elevation axis),
in the model's coordinate (the wheels'; the elevation axis's, into which an elevation
file's pinion stiffness, play and torques are referred by the pinion ratio ``r``). The
motor of group ``g`` gets the share ``n_g / N`` of the servo's torque plus its biases
``n_g r B_g``; the rate loop reads the motors' count-weighted mean rate (the lumped
motor's rate). Everything else (wheels, truck compliance, structure and its modes, the
encoder, the position and rate loops, the friction input) is the model's own loop, row
for row. On an elevation axis every mesh also carries the gravity unbalance's preload
(:attr:`~toolkit.models.elevation.ElevationModel.gravity_bias`): the lumped loop's
deviations leave out the static gear torque ``N r`` times it, which the integrators
hold; here it is carried by the motors (their share of it) and balanced on the
structure, so that each mesh is pressed by its bias plus the preload.

Assumptions, stated where they are made:

- The drives of one group move together (identical drives, equal biases: exact by
  symmetry from a symmetric start); the groups move apart only through their meshes.
- ``c_g`` is the model's gear damping shared by stiffness, ``c_g = c n_g k_g / sum n k``
  (the model's damping ratio is of the lumped spring; assumed).
- Contact switches on the deflection (Nordin and Gutman's dead zone, as
  :class:`toolkit.analysis.backlash.GearedAxis`): a damped mesh may pull for an instant
  before it opens.
- A group without ``backlash`` has a mesh without play: a spring, never open.
- Biases are constant (a ``bias_schedule = "linear"`` group is refused: its bias falls
  with the servo torque, which no mode of an affine loop holds). Biases that do not
  cancel on the axis (an unpaired bias) are a constant torque on it that the loop's
  integrators take up.
- The continuous servo only: a sampled controller, encoder quantisation, rate noise or
  wind are refused (their loop is :mod:`toolkit.models.servo`'s).

With every mesh closed on the flank of its static torque, the loop is the lumped model's when all
groups have the same stiffness (the motors then stay together): the states are the
model's, each motor angle shifted by :meth:`AxisGears.offsets`. With different stiffnesses
the motors of the groups move apart by the difference of their springs' compliances, a
dynamics the lumped model does not have (module text of :mod:`toolkit.analysis.gap_run`
gives the figure).
"""

from __future__ import annotations

import math

import numpy as np

from toolkit.core.signature import keywords
from toolkit.errors import ParameterError

__all__ = ["AxisGears", "INPUTS"]

#: the inputs of a contact mode's loop: the model's, and the constant 1 (biases, play)
INPUTS = ("friction", "rate", "dither", "one")


@keywords
class AxisGears:
    """The loop of an axis file with its drives' meshes (module text).

    Attributes
    ----------
    model : toolkit.models.telescope.TelescopeModel
        The axis.
    names : tuple of str
        The drive groups, in file order.
    counts : tuple of int
        Drives per group.
    stiffness : numpy.ndarray
        Each group's meshes together, ``n_g k_g r^2``, N m/rad (the model's coordinate).
    damping : numpy.ndarray
        Each group's mesh damping, N m s/rad (the model's coordinate).
    play : numpy.ndarray
        Each mesh's whole play, rad (the model's coordinate; 0: a group without
        backlash).
    bias : numpy.ndarray
        Each drive's bias torque, N m at the pinion (signed: its flank).
    ratio : float
        The model's angle per pinion angle (1 for an azimuth axis, whose pinions are
        taken in the wheel coordinate; the pinion ratio of an elevation axis).
    preload : float
        The gravity preload of every mesh, N m per drive at the pinion (0: azimuth).
    torque_limit : numpy.ndarray
        Each motor's torque limit, N m (inf: none).
    state_names : list of str
        The model's states, the lumped motor's angle and rate replaced by each group's
        (``motor_angle[east]``, ``motor_rate[east]``, ...).

    Parameters
    ----------
    model : toolkit.models.telescope.TelescopeModel or toolkit.models.elevation.ElevationModel
        An axis read from a file with ``[[drives]]``, continuous servo.
    """

    def __init__(self, model):
        _refuse(model)
        arr = model.drive_arrangement
        self.model = model
        groups = arr.groups
        self.names = tuple(g.name for g in groups)
        self.counts = tuple(g.count for g in groups)
        #: axis angle per pinion angle (1: an azimuth's pinions are in the wheel coordinate)
        self.ratio = float(getattr(model, "pinion_ratio", 1.0))
        #: the gravity preload of every mesh, per drive at the pinion, N m (elevation)
        self.preload = float(getattr(model, "gravity_bias", 0.0))
        r = self.ratio
        self.stiffness = np.array([g.count * float(g.gear_stiffness.value) * r**2
                                   for g in groups])
        self.play = np.array([0.0 if g.backlash is None else float(g.backlash.value) / r
                              for g in groups])
        self.bias = np.array([float(g.bias.value) for g in groups])
        self.torque_limit = np.array([g.limit for g in groups])
        self.share = np.array(self.counts, dtype=float) / float(model.drives)
        self._layout(model)
        kg = model.stiffnesses["gear"]
        self.damping = self._gear_damping() * self.stiffness / kg
        self._plants, self._rows = {}, {}

    # ------------------------------------------------------------------ layout
    def _layout(self, model):
        lumped = list(model.plant_matrices.states)
        self.lumped_names = lumped
        self._im = lumped.index("motor_angle")
        self._iw = lumped.index("motor_rate")
        names = []
        for k, nm in enumerate(lumped):
            if k == self._im:
                for g in self.names:
                    names += [f"motor_angle[{g}]", f"motor_rate[{g}]"]
            elif k != self._iw:
                names.append(nm)
        self.state_names = names
        self._map = {nm: names.index(nm) for nm in lumped if nm in names}
        A = model._A
        # the lumped gear torque (all meshes, at the axis; the per-drive pinion torque
        # output times the drives and the pinion ratio) and its load side
        C = np.asarray(model.plant_matrices.C)
        row = C[list(model.plant_matrices.outputs).index("pinion_torque")]
        self._gear = row * (float(model.drives) * self.ratio)
        self._load = self._gear.copy()
        self._load[[self._im, self._iw]] = 0.0
        # the load's angles: the states whose derivative is the next state alone
        angles = [j for j in range(A.shape[0] - 1) if j != self._im and A[j, j + 1] == 1.0
                  and np.count_nonzero(A[j]) == 1]
        self._load_angle = np.zeros(len(lumped))
        self._load_angle[angles] = -self._load[angles] / model.stiffnesses["gear"]

    def _gear_damping(self) -> float:
        """The lumped gear damping, N m s/rad: the gear torque's coefficient on the motor
        rate."""
        return float(self._gear[self._iw])

    @property
    def statics(self) -> np.ndarray:
        """Each drive's static mesh torque, N m at the pinion: its bias plus the gravity
        preload (an elevation axis's)."""
        return self.bias + self.preload

    @property
    def n_groups(self) -> int:
        """Number of drive groups."""
        return len(self.names)

    @property
    def n_states(self) -> int:
        """Number of states."""
        return len(self.state_names)

    def motor(self, g: int) -> tuple[int, int]:
        """The states of group ``g``'s motor: ``(angle, rate)``.

        Parameters
        ----------
        g : int
            The group.
        """
        i = self.state_names.index(f"motor_angle[{self.names[g]}]")
        return i, i + 1

    def closed_contacts(self) -> tuple:
        """The flank each mesh rests on: that of its static torque (bias and preload; the
        positive flank for none)."""
        return tuple(-1 if b < 0 else 1 for b in self.statics)

    def offsets(self) -> np.ndarray:
        """Each group's motor angle less the lumped motor's with its mesh closed on the
        flank of its static torque and pressed by it, rad (axis coordinate):
        ``s_g b_g/2 + r n_g S_g / K_g``, ``S_g`` the static torque per drive at the
        pinion, ``K_g`` the group's stiffness at the axis, ``r`` the pinion ratio."""
        s = np.array(self.closed_contacts(), dtype=float)
        return (s * self.play / 2
                + self.ratio * self.statics * np.array(self.counts) / self.stiffness)

    def lift(self, x) -> np.ndarray:
        """The state of this loop from a state of the model's lumped loop: each group's
        motor at the lumped motor's rate, its angle shifted by :meth:`offsets`.

        Parameters
        ----------
        x : array_like
            A state of ``model.plant``.
        """
        x = np.asarray(x, dtype=float)
        out = np.zeros(self.n_states)
        for nm, k in self._map.items():
            out[k] = x[self.lumped_names.index(nm)]
        for g, off in enumerate(self.offsets()):
            ia, ir = self.motor(g)
            out[ia] = x[self._im] + off
            out[ir] = x[self._iw]
        return out

    # ------------------------------------------------------------------ rows
    def _lift_row(self, r) -> np.ndarray:
        """A row on the lumped state as a row on this state plus the constant (the
        lumped motor read as the groups' count-weighted mean)."""
        out = np.zeros(self.n_states + 1)
        for nm, k in self._map.items():
            out[k] = r[self.lumped_names.index(nm)]
        for g, s in enumerate(self.share):
            ia, ir = self.motor(g)
            out[ia] += s * r[self._im]
            out[ir] += s * r[self._iw]
        return out

    def deflection_row(self, g: int) -> np.ndarray:
        """Row of group ``g``'s mesh deflection ``delta_g`` on ``[x, 1]``, rad.

        Parameters
        ----------
        g : int
            The group.
        """
        r = self._lift_row(-self._load_angle)
        r[self.motor(g)[0]] = 1.0
        return r

    def mesh_row(self, g: int, contact: int) -> np.ndarray:
        """Row of group ``g``'s mesh torque on the wheels (all its drives, N m) in
        ``contact`` (-1, 0, 1: negative flank, apart, positive flank).

        Parameters
        ----------
        g : int
            The group.
        contact : {-1, 0, 1}
            Its mesh's state.
        """
        if contact == 0:
            return np.zeros(self.n_states + 1)
        # the lumped mesh's load side, scaled to the group's stiffness (its damping with it)
        r = self._lift_row(self._load * (self.stiffness[g] / self.model.stiffnesses["gear"]))
        ia, ir = self.motor(g)
        r[ia] += self.stiffness[g]
        r[ir] += self.damping[g]
        r[-1] -= contact * self.stiffness[g] * self.play[g] / 2
        return r

    def contact_rows(self, contacts):
        """The rows ``g`` on ``[x, 1]``, positive while ``contacts`` hold, whose zero
        switches a mesh, and the group each belongs to (groups without play: none).

        Parameters
        ----------
        contacts : tuple of {-1, 0, 1}
            Each group's mesh.
        """
        contacts = tuple(int(c) for c in contacts)
        if contacts in self._rows:
            return self._rows[contacts]
        rows, groups = [], []
        for g, c in enumerate(contacts):
            if self.play[g] == 0.0:
                continue
            d = self.deflection_row(g)
            half = self.play[g] / 2
            if c == 0:
                for s in (1.0, -1.0):  # |delta| < b/2: b/2 - delta, b/2 + delta
                    r = -s * d
                    r[-1] += half
                    rows.append(r)
                    groups.append(g)
            else:
                r = c * d
                r[-1] -= half
                rows.append(r)
                groups.append(g)
        self._rows[contacts] = (np.array(rows).reshape(len(rows), self.n_states + 1), groups)
        return self._rows[contacts]

    def next_contacts(self, contacts, g: int, x) -> tuple:
        """The contacts after group ``g``'s mesh switches at the state ``x``.

        Parameters
        ----------
        contacts : tuple of {-1, 0, 1}
            Before.
        g : int
            The group that switches.
        x : numpy.ndarray
            The state at the switch.
        """
        c = list(contacts)
        if contacts[g] == 0:
            c[g] = 1 if self.deflection_row(g)[:-1] @ x > 0 else -1
        else:
            c[g] = 0
        return tuple(c)

    def contacts_of(self, x) -> tuple:
        """The contacts of a state: each mesh by its deflection (a mesh without play on
        the flank of its bias).

        Parameters
        ----------
        x : array_like
            The state.
        """
        x = np.asarray(x, dtype=float)
        out = []
        for g, s in enumerate(self.closed_contacts()):
            d = self.deflection_row(g)[:-1] @ x
            if self.play[g] == 0.0:
                out.append(s)
            else:
                out.append(0 if abs(d) <= self.play[g] / 2 else (1 if d > 0 else -1))
        return tuple(out)

    # ------------------------------------------------------------------ loops
    def plant(self, contacts):
        """The loop in ``contacts`` as a plant of the reference simulator (made once).

        Parameters
        ----------
        contacts : tuple of {-1, 0, 1}
            Each group's mesh (a group without play: its bias' flank).

        Returns
        -------
        control.StateSpace
            Inputs ``friction`` (N m, all wheels), ``rate`` (rad/s, azimuth),
            ``dither`` (rad/s, azimuth, at the rate command), ``one`` (the constant 1);
            the model's outputs (``pinion_torque`` the groups' mesh torques together per
            drive) and per group ``mesh_torque[name]`` and ``motor_torque[name]`` (one
            drive's, N m, at the wheel).
        """
        contacts = tuple(int(c) for c in contacts)
        if contacts not in self._plants:
            self._plants[contacts] = self._make_plant(contacts)
        return self._plants[contacts]

    def _make_plant(self, contacts):
        import control as ct

        m = self.model
        A_l, B_l = m._A, m._B
        n = self.n_states
        Jm = m.inertias["motor"]
        kg = m.stiffnesses["gear"]
        tau = [self.mesh_row(g, c) for g, c in enumerate(contacts)]
        total = sum(tau)
        # the lumped loop's static gear torque (the gravity preload of every mesh, at the
        # axis), held by its integrators: its deviations leave it out
        static = float(m.drives) * self.ratio * self.preload
        M = np.zeros((n, n + 4))  # on [x, friction, rate, dither, one]
        for i, nm in enumerate(self.lumped_names):
            if i in (self._im, self._iw):
                continue
            alpha = A_l[i, self._im] / kg  # the row's share of the lumped gear torque
            row = self._lift_row(A_l[i] - alpha * self._gear) + alpha * total
            k = self._map[nm]
            M[k, :n] = row[:-1]
            M[k, n:n + 3] = B_l[i]
            M[k, n + 3] = row[-1] - alpha * static
        tm = self._lift_row(m._idx["motor_torque_row"])
        dm = B_l[self._iw] * Jm  # the motor torque's feedthrough (rate, dither)
        for g in range(self.n_groups):
            ia, ir = self.motor(g)
            M[ia, ir] = 1.0
            M[ia, n:n + 3] = B_l[self._im]
            J = Jm * self.share[g]
            acc = self.share[g] * tm - tau[g]
            acc[-1] += self.counts[g] * self.ratio * self.bias[g] + self.share[g] * static
            M[ir, :n] = acc[:-1] / J
            M[ir, n:n + 3] = self.share[g] * dm / J
            M[ir, n + 3] = acc[-1] / J
        outs, C, D = self._outputs(tau, total - np.eye(1, n + 1, n)[0] * static, tm, dm)
        return ct.ss(M[:, :n], M[:, n:], C, D, inputs=list(INPUTS), outputs=outs,
                     states=self.state_names, name=f"{m.name}, meshes {contacts}")

    def _outputs(self, tau, total, tm, dm):
        """The model's outputs (``pinion_torque`` from the meshes' deviation ``total``),
        then each group's mesh and motor torque per drive at the pinion."""
        m = self.model
        n, N, r = self.n_states, float(m.drives), self.ratio
        C_l = np.asarray(m.plant_matrices.C)
        labels = list(m.plant_matrices.outputs)
        rows, D = [], []
        for j, nm in enumerate(labels):
            row = total / (N * r) if nm == "pinion_torque" else self._lift_row(C_l[j])
            rows.append(row)
            D.append(np.append(np.asarray(m.plant_matrices.D)[j], row[-1]))
        outs = list(labels)
        for g, nm in enumerate(self.names):
            row = tau[g] / (self.counts[g] * r)
            rows.append(row)
            D.append([0.0, 0.0, 0.0, row[-1]])
            outs.append(f"mesh_torque[{nm}]")
        for g, nm in enumerate(self.names):
            rows.append(tm / (N * r))
            D.append([0.0, dm[1] / (N * r), dm[2] / (N * r), self.statics[g]])
            outs.append(f"motor_torque[{nm}]")
        C = np.array([row[:n] for row in rows])
        return outs, C, np.array(D)


@keywords
def _refuse(model) -> None:
    """Refuse, by name, a model this loop does not describe (module text)."""
    arr = getattr(model, "drive_arrangement", None)
    if arr is None:
        raise ParameterError("model", f"model {getattr(model, 'name', model)!r} has one "
                                      f"lumped drive (no [[drives]] in its file): it has "
                                      f"no meshes to open")
    from toolkit.models.servo import uses_servo

    if uses_servo(model):
        raise ParameterError("controller", "the meshes' play is simulated with the "
                                           "continuous servo only (no sampled controller, "
                                           "encoder resolution, rate noise or wind)")
    for i, g in enumerate(arr.groups):
        if g.schedule != "constant":
            raise ParameterError(f"drives[{i}].bias_schedule",
                                 f"drives[{i}].bias_schedule = {g.schedule!r}: the meshes' "
                                 f"play is simulated with constant biases only (a linear "
                                 f"schedule's bias falls with the servo torque)")
    if not math.isfinite(float(model.stiffnesses["gear"])):
        raise ParameterError("gear_stiffness", "gear_stiffness must be finite")
