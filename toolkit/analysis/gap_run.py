"""An axis file tracking with its drives' meshes free to open: the reference
simulator on each contact mode of :class:`toolkit.analysis.axis_gears.AxisGears`, every
contact switch located inside its step.

:func:`track_gaps` runs the axis as ``TelescopeModel.track`` does (the same friction law
at the wheels, rate command, dither at the rate command, step, start), but on the loop
with one motor per drive group and each mesh a dead zone. Within a contact mode the loop
is linear and the reference simulator (:func:`toolkit.simulation.simulator.simulate`)
runs it with the raw friction law, its stick and slip located inside the steps. After
every run of steps the mode's contact rows (:meth:`AxisGears.contact_rows`: a mesh's
deflection at its flank, or across its play) are read at the steps' ends; the first step
at whose end one has crossed zero holds a switch, located there as the root of that row
on the exact zero-order-hold propagation over the partial step
(:func:`toolkit.analysis.backlash_stepped.locate_in_step`, the step's inputs and friction
held). The rest of the step is propagated in the new mode with the same inputs and
friction (a second switch in it is located the same way), and the run goes on from the
step's end: the trace keeps the model's sample grid ``t_i = i dt``, the dither sampled
where the lumped run samples it.

What is exact and what is not: between switches the reference simulator's own accuracy
(second order in the step where the wheels stick, the zero-order hold of the inputs
otherwise, as the lumped run); each switch located for the friction and inputs held
over its step; a contact row that dips below zero and back within one step is not seen.
The motors' torque limits are watched, not imposed: saturation is not modelled, and the
run says when a motor's torque first exceeds its limit (beyond it the run is not the
axis's motion).

While every mesh stays closed the run is the lumped model's run plus the dynamics the
lumped model leaves out: with groups of equal stiffness it is the same run to rounding;
with different stiffnesses the motors of the groups move apart by the difference of the
springs' compliances (tests/analysis/test_gap_run.py gives the figures).
"""

from __future__ import annotations

import math
import warnings
from dataclasses import KW_ONLY, dataclass, field

import numpy as np

from toolkit.analysis.axis_gears import AxisGears
from toolkit.analysis.backlash_stepped import locate_in_step
from toolkit.core import checks as check
from toolkit.core import summary as _summary
from toolkit.core.signature import keywords
from toolkit.errors import ParameterError

__all__ = ["GroupGaps", "GapRun", "track_gaps", "FIRST_CHUNK", "LARGEST_CHUNK"]

#: steps of the first run of the reference simulator between contact checks; a run
#: without a switch doubles the next, up to :data:`LARGEST_CHUNK`; after a switch the next
#: is twice the steps the last one took (at least the first chunk's)
FIRST_CHUNK = 256
#: the longest run of the reference simulator between contact checks, steps
LARGEST_CHUNK = 32768


@keywords
@dataclass(frozen=True, repr=False)
class GroupGaps(_summary.Summary):
    """What one drive group's mesh did in a :func:`track_gaps` run.

    Parameters
    ----------
    name : str
        The group.
    static : float
        Its static torque per drive at the pinion, N m (signed: its flank): the bias
        plus an elevation axis's gravity preload.
    openings : int
        Times its mesh left contact (located switches).
    first_open, last_open : float or None
        Times of the first and last opening, s (None: closed throughout).
    open_time : float
        Time its mesh spent apart, s (from the located switches).
    margin : float
        The smallest ``sign(static) tau(t) / |static|`` over the samples, ``tau`` one
        drive's mesh torque (1: the load never moved it; <= 0: the mesh reached or
        pulled past zero); nan for a group without a static torque.
    peak_motor_torque : float
        The largest ``|motor torque|`` of one drive over the samples, N m.
    torque_limit : float
        One motor's limit, N m (inf: none).
    limit_time : float or None
        The first sample where ``|motor torque|`` exceeds the limit, s (None: never).
    """

    name: str
    static: float
    _: KW_ONLY
    openings: int
    first_open: float | None
    last_open: float | None
    open_time: float
    margin: float
    peak_motor_torque: float
    torque_limit: float
    limit_time: float | None = None

    @property
    def closed(self) -> bool:
        """True when the mesh never left contact."""
        return self.openings == 0

    def _summary(self):
        state = ("closed throughout" if self.closed else
                 f"opened {self.openings} time(s), first at {self.first_open:.6g} s")
        return f"GroupGaps of drive group {self.name}: {state}", [
            ("static torque per drive", self.static, "N m"), ("openings", self.openings, ""),
            ("time apart", self.open_time, "s"), ("margin", self.margin, "1"),
            ("peak motor torque", self.peak_motor_torque, "N m"),
            ("torque limit", self.torque_limit, "N m")]

    def text(self) -> str:
        """One line: the group's mesh and motor over the run (units named)."""
        if self.closed:
            mesh = (f"mesh closed throughout (static {self.static:.4g} N m, smallest torque "
                    f"on its flank {self.margin:.3g} of it)" if self.static else
                    "mesh closed throughout")
            if self.margin < 0.0:  # the dead zone's damping, its deflection on the flank
                mesh += " (the damped mesh pulls; its deflection stays past the flank)"
        else:
            mesh = (f"mesh opened {self.openings} time(s), first at {self.first_open:.6g} "
                    f"s, last at {self.last_open:.6g} s, apart {1e3 * self.open_time:.4g} ms "
                    f"in all (play crossed exactly)")
        motor = f"motor peak {self.peak_motor_torque:.4g} N m"
        if math.isfinite(self.torque_limit):
            motor += (f" of its {self.torque_limit:.4g} N m limit" if self.limit_time is None
                      else f", OVER its {self.torque_limit:.4g} N m limit from "
                           f"{self.limit_time:.6g} s (saturation not modelled)")
        return f"{self.name}: {mesh}; {motor}"


@keywords
@dataclass(repr=False)
class GapRun(_summary.Summary):
    """A :func:`track_gaps` run: its trace and what each mesh did.

    Parameters
    ----------
    result : toolkit.simulation.results.SimulationResult
        The trace on the model's grid, with the model's outputs and per group
        ``mesh_torque[name]``, ``motor_torque[name]`` (one drive's, N m).
    groups : list of GroupGaps
        One per drive group, in file order.
    switches : list of tuple
        ``(t, group, contacts)`` at each located switch: time (s), the group that
        switched and every mesh's contact after it (-1, 0, 1).
    """

    result: object
    groups: list
    _: KW_ONLY
    switches: list = field(default_factory=list)

    def _summary(self):
        rows = [("duration", float(self.result.t[-1] + self.result.dt), "s"),
                ("step", float(self.result.dt), "ms"),
                ("contact switches", len(self.switches), "")]
        rows += [(f"openings, {g.name}", g.openings, "") for g in self.groups]
        return f"GapRun: {len(self.groups)} drive group(s)", rows


def _held(P, rows, x, u, dt):
    """Locate the first row of ``rows`` to reach zero over one step from ``x`` (inputs
    ``u`` held): ``(fraction, state, row index)``, or None."""
    from scipy.linalg import expm

    A, B = np.asarray(P.A), np.asarray(P.B)
    n, m = B.shape
    M = np.zeros((n + m, n + m))
    M[:n, :n], M[:n, n:] = A, B
    E = expm(M * dt)
    xe = E[:n, :n] @ x + E[:n, n:] @ u
    if rows.shape[0] == 0:
        return None, xe
    g = rows[:, :-1] @ xe + rows[:, -1]
    if not np.any(g <= 0.0):
        return None, xe
    best = None
    for j in np.flatnonzero(g <= 0.0):
        th, xs = locate_in_step(P, x, u=u, row=rows[j], dt=dt)
        if best is None or th < best[0]:
            best = (th, xs, int(j))
    return best, xe


def _finish_step(gears, contacts, x, u, dt, t, switches, max_switches):
    """Propagate the rest of a step (``dt`` s, inputs ``u`` held) from the switch state
    ``x`` at ``t``, locating any further switch in it; the state at the step's end and
    the contacts then."""
    left = dt
    while True:
        P = gears.plant(contacts)
        rows, groups = gears.contact_rows(contacts)
        hit, xe = _held(P, rows, x, u, left)
        if hit is None:
            return xe, contacts
        th, xs, j = hit
        t += th * left
        contacts = gears.next_contacts(contacts, groups[j], xs)
        switches.append((t, groups[j], contacts))
        if len(switches) > max_switches:
            _chatter(max_switches, t)
        x, left = xs, left * (1.0 - th)
        if left <= 0.0:
            return x, contacts


def _chatter(max_switches, t):
    raise ParameterError("max_switches", f"more than max_switches = {max_switches} contact "
                                         f"switches by t = {t:g} s (a mesh chatters); "
                                         f"raise max_switches")


def _chunk(gears, contacts, law, x, *, k0, m, dt, rate, dither):
    """``m + 1`` steps of the reference simulator from step ``k0`` in ``contacts``."""
    from toolkit.simulation.simulator import simulate

    tk = (k0 + np.arange(m + 2)) * dt
    inputs = {"rate": rate, "one": 1.0}
    if dither is not None:
        inputs["dither"] = np.asarray(dither(tk), dtype=float)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # the step is the caller's (StepWarning)
        return simulate(gears.plant(contacts), law, (m + 1) * dt, dt=dt, inputs=inputs,
                        x0=x, states=True, allow_unstable=True, check_step=False)


@keywords
def track_gaps(model, rate, *, dither=None, duration=40.0, dt, friction=None,
               start="rest", x0=None, states=False, max_memory=None,
               max_switches=200000) -> GapRun:
    """Track at a constant rate with every mesh's play (module text).

    Parameters
    ----------
    model : toolkit.models.telescope.TelescopeModel or toolkit.models.elevation.ElevationModel
        An axis file with ``[[drives]]`` (:class:`~toolkit.analysis.axis_gears.AxisGears`).
    rate : float
        Rate command, rad/s (the axis's).
    dither : toolkit.friction.dither.Dither, optional
        Added to the rate command (rad/s), sampled at the steps.
    duration : float
        Simulated time, s, > 0.
    dt : float
        The step, s, > 0 (``dither simulate`` gives the lumped run's).
    friction : toolkit.friction.karnopp.Karnopp, optional
        The law at the model's friction input (all wheels, or the bearings); default
        the model's.
    start : {"rest", "steady"}
        The lumped model's start (:meth:`TelescopeModel.track`), each mesh closed on the
        flank of its bias and pressed by it.
    x0 : array_like, optional
        A state of the lumped model to start from instead (lifted the same way).
    states : bool
        Keep the state trajectory in the trace (:attr:`AxisGears.state_names`).
    max_memory : float, optional
        Bytes the trace may take (default half of the memory available); a longer run
        is refused, naming ``duration``, before it starts.
    max_switches : int
        Contact switches allowed, >= 1 (more: a chattering mesh, refused by name).

    Returns
    -------
    GapRun
        The trace and each group's mesh and motor.
    """
    from toolkit.simulation.results import SimulationResult

    gears = AxisGears(model)
    rate = check.real_scalar("rate", rate)
    duration = check.positive("duration", duration)
    dt = check.positive("dt", dt)
    max_switches = check.integer("max_switches", max_switches, minimum=1)
    check.choice("start", start, ("rest", "steady"))
    law = model.friction if friction is None else friction
    if x0 is None:
        x0 = model.steady_state(rate) if start == "steady" else np.zeros(gears.model._A.shape[0])
    x = gears.lift(check.finite_array("x0", x0))
    n = max(1, int(math.floor(duration / dt + 1e-9)))
    _check_memory(gears, n, dt, states=states, max_memory=max_memory)
    contacts = gears.contacts_of(x)
    pieces, switches = [], []
    k0, chunk = 0, FIRST_CHUNK
    while k0 < n:
        m = min(chunk, n - k0)
        res = _chunk(gears, contacts, law, x, k0=k0, m=m, dt=dt, rate=rate, dither=dither)
        xs = res.states
        rows, groups = gears.contact_rows(contacts)
        G = xs[1:m + 1] @ rows[:, :-1].T + rows[:, -1] if rows.size else np.zeros((m, 0))
        hit = np.flatnonzero(np.any(G <= 0.0, axis=1)) if G.size else np.empty(0, int)
        if hit.size == 0:
            pieces.append(_piece(res, m, states))
            k0, x, chunk = k0 + m, xs[m].copy(), min(2 * chunk, LARGEST_CHUNK)
            continue
        k = int(hit[0])  # the switch lies in step k (xs[k] to xs[k + 1])
        pieces.append(_piece(res, k + 1, states))
        u = np.array([res.friction[k], rate, res.inputs["dither"][k], 1.0])
        before = len(switches)
        x, contacts = _finish_step(gears, contacts, xs[k], u, dt, (k0 + k) * dt,
                                   switches, max_switches)
        if len(switches) == before:  # the held friction misses the crossing the
            j = int(np.argmin(G[k]))  # simulator's located friction made: at the step's end
            x = xs[k + 1].copy()
            contacts = gears.next_contacts(contacts, groups[j], x)
            switches.append(((k0 + k + 1) * dt, groups[j], contacts))
        k0, chunk = k0 + k + 1, max(FIRST_CHUNK, min(2 * (k + 1), LARGEST_CHUNK))
    trace = _join(pieces, dt, law, gears, SimulationResult)
    return GapRun(trace, _groups(gears, trace, switches, duration), switches=switches)


def _check_memory(gears, n, dt, *, states, max_memory):
    """Refuse a trace larger than the memory limit (its arrays, and their joining)."""
    from toolkit.core.resources import check_memory
    from toolkit.core.units import counted

    P = gears.plant(gears.closed_contacts())
    per_step = len(P.output_labels) + len(P.input_labels) + 4 + (gears.n_states if states
                                                                  else 0)
    check_memory(2.0 * 8.0 * per_step * n, max_memory=max_memory, parameter="duration",
                 what=f"a run with the meshes' play of {counted(n, 'step')} at dt={dt!r} s")


def _piece(res, k, states):
    """The first ``k`` samples of a run of the reference simulator, copied."""
    out = {"outputs": {nm: np.array(v[:k]) for nm, v in res.outputs.items()},
           "inputs": {nm: np.array(v[:k]) for nm, v in res.inputs.items()}}
    for a in ("velocity", "friction", "applied", "stuck"):
        out[a] = np.array(getattr(res, a)[:k])
    out["states"] = np.array(res.states[:k]) if states else None
    return out


def _join(pieces, dt, law, gears, cls):
    """The pieces' samples as one trace on the grid ``t_i = i dt``."""
    def cat(key, sub=None):
        return np.concatenate([p[key] if sub is None else p[key][sub] for p in pieces])

    outs = {nm: cat("outputs", nm) for nm in pieces[0]["outputs"]}
    inputs = {nm: cat("inputs", nm) for nm in pieces[0]["inputs"]}
    X = cat("states") if pieces[0]["states"] is not None else None
    v = cat("velocity")
    return cls(np.arange(v.size) * dt, outs, v, cat("friction"), cat("applied"),
               cat("stuck"), X, dt, inputs, law=law,
               state_labels=tuple(gears.state_names), input_labels=tuple(inputs),
               name=f"{gears.model.name}, meshes with play")


def _groups(gears, trace, switches, duration):
    """Each group's :class:`GroupGaps` from the located switches and the trace."""
    out = []
    t = np.asarray(trace.t)
    for g, nm in enumerate(gears.names):
        opens, spans, was, since = [], 0.0, True, None
        for ts, grp, contacts in switches:
            if grp != g:
                continue
            now = contacts[g] != 0
            if was and not now:
                opens.append(ts)
                since = ts
            elif not was and now and since is not None:
                spans += ts - since
            was = now
        if not was and since is not None:
            spans += duration - since
        tau = np.asarray(trace[f"mesh_torque[{nm}]"])
        b = float(gears.statics[g])
        margin = float(np.min(math.copysign(1.0, b) * tau)) / abs(b) if b else math.nan
        motor = np.abs(np.asarray(trace[f"motor_torque[{nm}]"]))
        lim = float(gears.torque_limit[g])
        over = np.flatnonzero(motor > lim)
        out.append(GroupGaps(name=nm, static=b, openings=len(opens),
                             first_open=opens[0] if opens else None,
                             last_open=opens[-1] if opens else None, open_time=spans,
                             margin=margin, peak_motor_torque=float(motor.max()),
                             torque_limit=lim,
                             limit_time=float(t[over[0]]) if over.size else None))
    return out
