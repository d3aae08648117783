"""A geared axis with backlash through the reference simulator: every contact phase a
run of the reference simulator, each contact switch located inside its step.

In each contact mode (every mesh apart, or on its positive or negative flank) the
geared axis (:class:`toolkit.analysis.backlash.GearedAxis`) without its bearing friction
is an affine loop ``x' = A x + w`` (:meth:`~toolkit.analysis.backlash.GearedAxis.matrices`,
the servo and the dither oscillator in the state); with the inputs ``friction`` (the
bearing's torque on the axis) and ``one`` (the constant 1, carrying ``w``) it is a
plant of the reference simulator (:func:`toolkit.simulation.simulator.simulate`: the raw
Karnopp law of the bearings, its stick and slip located inside the steps). The mode's
contact rows (:meth:`~toolkit.analysis.backlash.GearedAxis.event_rows`, a mesh's
deflection at its flank or across its play) are read at every step's end; the first
step at whose end one has crossed zero holds a contact switch, located inside it as the
root of that row on the exact zero-order-hold propagation over the partial step (the
step's inputs and friction held), by Brent's method. The run restarts there in the new
mode (:meth:`~toolkit.analysis.backlash.GearedAxis.next_mode`), the reference simulator
taking up the bearing's friction from the state (sliding, or at rest).

What is exact and what is not: between the switches the reference simulator's own
(second order in its step where the bearing sticks, exact zero-order-hold propagation
otherwise: the servo and the dither are in the state, no input is held but the
friction); a switch is located exactly for the friction held over its step; a contact
row that dips below zero and back within one step is not seen. Torque limits are not
watched (:func:`~toolkit.analysis.backlash.simulate_backlash` stops at them).

Assumed: the bearing friction as the Karnopp law of ``(Tc, Ts)`` with the band ``vc``;
an axis without dry friction (``coulomb = 0``) runs with ``negligible_friction`` N m
(the reference simulator's law needs a Coulomb level; at 1e-9 N m against the meshes'
torques it moves the orbit by less than its rounding).
"""

from __future__ import annotations

import numpy as np
import scipy.linalg
import scipy.optimize

from toolkit.analysis.backlash import BacklashRun, GearedAxis
from toolkit.core import checks as check
from toolkit.core.signature import keywords
from toolkit.errors import ParameterError

__all__ = ["simulate_backlash_stepped", "locate_in_step", "CHUNK_STEPS"]

#: steps run per call of the reference simulator between contact checks (a switch
#: restarts it; the steps after a switch in a chunk are discarded)
CHUNK_STEPS = 400


def _plant(axis, mode):
    """The mode's affine loop as a plant with inputs ``friction`` and ``one``."""
    import control as ct

    A, w = axis.matrices(mode)
    n = axis.n_states
    B = np.zeros((n, 2))
    B[axis.index("omega"), 0] = 1.0 / axis.inertia
    B[:, 1] = w
    C = np.zeros((1, n))
    C[0, axis.index("omega")] = 1.0
    return ct.ss(A, B, C, np.zeros((1, 2)), inputs=["friction", "one"],
                 outputs=["velocity"], states=axis.state_names, name="geared mode")


def _contact_rows(axis, mode):
    rows, kinds = axis.event_rows(mode)
    keep = [i for i, k in enumerate(kinds) if k[0] == "mesh"]
    return rows[keep], [kinds[i] for i in keep]


@keywords
def locate_in_step(P, x, *, u, row, dt):
    """The fraction of a step of ``P`` from the state ``x`` (its inputs ``u`` held) at
    which the affine ``row @ [x, 1]``, positive at the start and not at the end, reaches
    zero (the exact zero-order-hold propagation over the partial step), and the state
    there.

    Parameters
    ----------
    P : control.StateSpace
        The plant.
    x : numpy.ndarray
        The state at the step's start.
    u : numpy.ndarray
        Its inputs, held over the step.
    row : numpy.ndarray
        ``n + 1`` coefficients: on the state, then the constant.
    dt : float
        The step, s.

    Returns
    -------
    th : float
        The fraction of the step (1: taken at its end, where rounding leaves no bracket).
    x_th : numpy.ndarray
        The state there.
    """
    A, B = np.asarray(P.A), np.asarray(P.B)
    n, m = B.shape
    M = np.zeros((n + m, n + m))
    M[:n, :n], M[:n, n:] = A, B

    def state(th):
        E = scipy.linalg.expm(M * (th * dt))
        return E[:n, :n] @ x + E[:n, n:] @ u

    def g(th):
        return row[:-1] @ state(th) + row[-1]

    if not g(1.0) <= 0.0 < g(0.0):  # rounding at an end: take the step's end
        return 1.0, state(1.0)
    th = scipy.optimize.brentq(g, 0.0, 1.0, xtol=1e-15, rtol=1e-15)
    return th, state(th)


@keywords
def simulate_backlash_stepped(axis, *, t_end, dt, x0=None, vc=1e-9,
                              negligible_friction=1e-9, max_switches=100000) -> BacklashRun:
    """Run ``axis`` in the reference simulator, contact phase by contact phase (module
    text).

    Parameters
    ----------
    axis : GearedAxis
        The axis, its drives and servo (either loop), its bearing friction.
    t_end : float
        Duration, s, > 0.
    dt : float
        The reference simulator's step, s, > 0.
    x0 : array_like, optional
        Initial state (:meth:`GearedAxis.initial_state` by default).
    vc : float
        The friction law's band, rad/s, > 0.
    negligible_friction : float
        The Coulomb and stiction level, N m, > 0, of an axis without dry friction.
    max_switches : int
        Contact switches allowed, >= 1 (more: a chattering contact, refused by name).

    Returns
    -------
    BacklashRun
        The contact switches (their times, states and the modes entered; kinds
        ``("mesh", i)``) and the end; the friction's own events are the reference
        simulator's and not listed.
    """
    from toolkit.friction.karnopp import Karnopp
    from toolkit.simulation.simulator import simulate

    if not isinstance(axis, GearedAxis):
        raise ParameterError("axis", f"axis must be a GearedAxis, got {axis!r}")
    t_end = check.positive("t_end", t_end)
    dt = check.positive("dt", dt)
    vc = check.positive("vc", vc)
    eps = check.positive("negligible_friction", negligible_friction)
    max_switches = check.integer("max_switches", max_switches, minimum=1)
    x = axis.initial_state() if x0 is None else check.finite_array("x0", x0)
    if x.shape != (axis.n_states,):
        raise ParameterError("x0", f"x0 must have {axis.n_states} states, got shape "
                                   f"{x.shape}")
    law = (Karnopp(axis.coulomb, axis.stiction, vc) if axis.has_friction
           else Karnopp(eps, eps, vc))
    contacts = axis.mode_of(x)[0]
    t = 0.0
    times, states, modes, kinds = [0.0], [x.copy()], [(contacts, None)], [None]
    plants = {}
    while t < t_end * (1 - 1e-15):
        mode = (contacts, None)
        if mode not in plants:
            plants[mode] = (_plant(axis, mode), *_contact_rows(axis, mode))
        P, rows, rkinds = plants[mode]
        n_steps = min(CHUNK_STEPS, max(1, int(round((t_end - t) / dt))))
        # one sample more than the chunk: the run goes on from its last state
        res = simulate(P, law, (n_steps + 1) * dt, dt=dt, inputs={"one": 1.0}, x0=x,
                       states=True, allow_unstable=True)
        xs = res.states[:n_steps + 1]
        G = np.hstack([xs, np.ones((xs.shape[0], 1))]) @ rows.T
        hit = np.flatnonzero(np.any(G[1:] <= 0.0, axis=1))
        if hit.size == 0:  # no switch in the chunk: on from its last state
            t += n_steps * dt
            x = xs[-1].copy()
            continue
        k = int(hit[0])  # the switch lies in step k (from xs[k] to xs[k + 1])
        j = int(np.argmin(G[k + 1]))
        u = np.array([res.friction[k], 1.0])
        th, xe = locate_in_step(P, xs[k], u=u, row=rows[j], dt=dt)
        t += (k + th) * dt
        x = xe
        new = axis.next_mode(mode, rkinds[j], np.append(xe, 1.0))
        contacts = new[0]
        times.append(t)
        states.append(x.copy())
        modes.append((contacts, None))
        kinds.append(rkinds[j])
        if len(times) > max_switches:
            raise ParameterError("max_switches", f"more than max_switches = {max_switches} "
                                                 f"contact switches before t_end = "
                                                 f"{t_end:g} s (the contact chatters)")
    times.append(t)
    states.append(x.copy())
    modes.append((contacts, None))
    kinds.append(("end",))
    return BacklashRun(np.array(times), np.array(states), modes=modes, kinds=kinds)

