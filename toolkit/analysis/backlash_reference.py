"""The meshes of a geared axis in the reference simulator: is every contact kept closed,
and where does the first one open?

With every mesh closed on the flank of its bias the geared axis
(:class:`toolkit.analysis.backlash.GearedAxis`) is the linear loop
:meth:`~toolkit.analysis.backlash.GearedAxis.linear_plant`; the reference simulator
(:func:`toolkit.simulation.simulator.simulate`, the raw friction law with its events
located inside the steps) runs it with the bearing friction, and its outputs
``mesh_torque{i}`` are the meshes' torques less their biases. Mesh ``i`` stays in
contact while its spring is pressed past its flank, ``s_i (bias_i + k_i (theta_m,i -
theta)) > 0`` in the deviations (``s_i`` the sign of its bias, + for none; the
*flank torque*): the contact opens where the deflection returns to the flank, as in
:func:`~toolkit.analysis.backlash.simulate_backlash` (the mesh's damping may pull for an
instant before, Nordin and Gutman's model). The first step at whose end it is not, the
contact has opened inside that step, and the instant is located inside it as the friction's events
are: the root of the flank torque on the exact zero-order-hold propagation over the
partial step (``x(th) = e^{A th dt} x_i + Gamma(th dt) (B u_i)``, ``u_i`` the held inputs
and the friction of the step), by Brent's method on ``[0, 1]``. After that instant the
linear loop no longer holds (the pinion crosses the play):
:func:`toolkit.analysis.backlash.simulate_backlash` runs the gap and the contact's
closing exactly; this module answers the design's question, whether the dither keeps
every contact closed, and when it first fails, in the reference simulator's terms.

Assumed: the bearing friction as the Karnopp law of ``(Tc, Ts)`` with the band ``vc``
given (default 1e-9 rad/s; with the default ``breakaway="coulomb"`` the reference
simulator's results do not depend on it once it is below the rate reached in one step);
the dither a sine at the rate command, held over each step by the simulator.
"""

from __future__ import annotations

from dataclasses import KW_ONLY, dataclass

import numpy as np

from toolkit.analysis.backlash import GearedAxis
from toolkit.analysis.backlash_stepped import locate_in_step
from toolkit.core import checks as check
from toolkit.core import summary as _summary
from toolkit.core.signature import keywords
from toolkit.errors import ParameterError

__all__ = ["ContactRun", "reference_contacts"]


@keywords
@dataclass(frozen=True, repr=False)
class ContactRun(_summary.Summary):
    """The meshes' contacts in a reference-simulator run (:func:`reference_contacts`).

    Parameters
    ----------
    first_opening : tuple or None
        ``(t, drive)``: the instant (s) and the drive of the first contact to open, None
        when every contact stayed closed. The linear loop holds up to it only: what
        follows is the gap's (:func:`~toolkit.analysis.backlash.simulate_backlash`).
    least_flank_torque : tuple of float
        Per drive, the least flank torque (the spring's, module text) up to the first
        opening (or over the run), N m (> 0: pressed on its flank).
    dt : float
        The simulator's step, s.
    duration : float
        The run's length, s.
    result : toolkit.simulation.results.SimulationResult
        The run (its trace; states kept).
    """

    first_opening: tuple | None
    least_flank_torque: tuple
    _: KW_ONLY
    dt: float
    duration: float
    result: object = None

    @property
    def closed(self) -> bool:
        """Whether every contact stayed closed over the run."""
        return self.first_opening is None

    def _summary(self):
        rows = [("duration", self.duration, "s"), ("step", self.dt, "s")]
        if self.first_opening is not None:
            rows += [("first contact to open, drive", int(self.first_opening[1]), ""),
                     ("at", float(self.first_opening[0]), "s")]
        rows += [(f"drive {i} least flank torque", f, "N m")
                 for i, f in enumerate(self.least_flank_torque)]
        verdict = "every contact stayed closed" if self.closed else "a contact opened"
        return f"ContactRun: {verdict}", rows


@keywords
def reference_contacts(axis, *, t_end, dt, vc=1e-9) -> ContactRun:
    """Run ``axis`` with every mesh closed in the reference simulator and locate the
    first opening of each contact inside its step (module text).

    Parameters
    ----------
    axis : GearedAxis
        The axis (rate loop), its friction, drives, biases and servo with its dither.
    t_end : float
        Duration, s, > 0.
    dt : float
        The simulator's step, s, > 0.
    vc : float
        The friction law's band, rad/s, > 0.

    Returns
    -------
    ContactRun
        Each contact's first opening (or none) and least flank torque.
    """
    from toolkit.friction.dither import Dither
    from toolkit.friction.karnopp import Karnopp
    from toolkit.simulation.simulator import simulate

    if not isinstance(axis, GearedAxis):
        raise ParameterError("axis", f"axis must be a GearedAxis, got {axis!r}")
    t_end = check.positive("t_end", t_end)
    dt = check.positive("dt", dt)
    vc = check.positive("vc", vc)
    if not axis.has_friction:
        raise ParameterError("axis", "axis: the reference simulator needs the bearing "
                                     "friction (coulomb > 0)")
    P = axis.linear_plant()
    sv = axis.servo
    inputs = {"rate": sv.rate}
    if axis.has_dither:
        inputs["dither"] = Dither(sv.dither[0], sv.dither[1], "sine")
    law = Karnopp(axis.coulomb, max(axis.stiction, axis.coulomb), vc)
    res = simulate(P, law, t_end, dt=dt, inputs=inputs, states=True)
    names = list(P.input_labels)
    u_all = np.zeros((res.t.size, len(names)))
    u_all[:, names.index("friction")] = res["friction"]
    for k, nm in enumerate(names):
        if nm != "friction" and nm in res.inputs:
            u_all[:, k] = np.broadcast_to(res.inputs[nm], res.t.shape)
    states = list(P.state_labels)
    flanks, rows = [], []
    for i, drv in enumerate(axis.drives):
        # the spring's torque, bias + k (theta_m - theta) in the deviations: the mesh's
        # deflection past its flank (its damping does not hold the contact)
        c = np.zeros(len(states))
        c[states.index(f"theta_m{i}")] = drv.stiffness
        c[states.index("theta")] = -drv.stiffness
        s = -1.0 if drv.bias < 0 else 1.0
        flanks.append(s * (drv.bias + res.states @ c))
        rows.append((c, s))
    flank = np.array(flanks)
    open_steps = [np.flatnonzero(f <= 0.0) for f in flank]
    firsts = [int(b[0]) if b.size else res.t.size for b in open_steps]
    k = min(firsts)
    upto = max(k, 1)
    least = tuple(float(f[:upto].min()) for f in flank)
    first = None
    if k < res.t.size:  # the first contact to open; the loop holds up to there only
        i = firsts.index(k)
        c, sgn = rows[i]
        row = np.append(sgn * c, sgn * axis.drives[i].bias)  # the flank torque, affine
        th = 0.0 if k == 0 else locate_in_step(P, res.states[k - 1], u=u_all[k - 1],
                                               row=row, dt=dt)[0]
        first = (float(res.t[max(k - 1, 0)] + th * dt), i)
    return ContactRun(first_opening=first, least_flank_torque=least, dt=dt,
                      duration=t_end, result=res)
