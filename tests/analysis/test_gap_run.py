"""An azimuth axis file run with its drives' meshes free to open (``--backlash exact``):
the same run as the lumped model while every mesh is closed, the design's dither keeping
every mesh closed at every friction corner, a dither above the backlash limit opening
them, the switches located independently of the step, and what the command line prints.

The axis is invented (not GBT data): a 34-m class azimuth (3e5 kg, track radius 7.6 m)
with its own drive chain and servo, four wheels driven by two groups of two drives in a
counter-torque pair, 8e7 and 6.4e7 N m/rad per drive, 2 mdeg of play per mesh, biases of
+-6e3 N m, motors limited to 1e6 N m, and a friction range (mu 0.0012-0.002, a
1.2-1.4). At 0.05 mdeg/s it sticks without dither.
"""

from __future__ import annotations

import json
import warnings

import numpy as np
import pytest

from tests.cli_helpers import assert_usage_error, run_main
from tests.models.test_drives import ELEVATION_PAIRED
from toolkit.analysis.axis_gears import AxisGears
from toolkit.analysis.gap_run import track_gaps
from toolkit.core.units import DEG, MDEG
from toolkit.design.drives import friction_corners, select_for_drives
from toolkit.errors import ParameterError, ResourceLimitError
from toolkit.friction.dither import Dither
from toolkit.friction.karnopp import Karnopp
from toolkit.models.telescope import from_toml, gbt
from toolkit.simulation.steps import resolving_step

RATE = 0.05 * MDEG
#: the dither's ramp-in, s (switched on abruptly, a start-up transient is its own matter)
RAMP = 1.0

PAIR = """name = "34-m azimuth, counter-torqued drive pair"
base = "gbt"

[parameters]
moving_mass = "3.0e5 kg"
track_radius = "7.6 m"
wheels = 4
gear_stiffness = "8e7 N m/rad"
sample_rate = "1000 Hz"
truck_stiffness = "5e8 N m/rad"
rate_integral = "0.08 Hz"
position_bandwidth = "0.18 Hz"
mode_elevation_gain = [1.882, 3.1367, -1.882, 0.6273]
mu = { min = 0.0012, max = 0.002 }
a = { min = 1.2, max = 1.4 }

[[drives]]
name = "cw"
count = 2
backlash = "2 mdeg"
bias = "6e3 N m"
pair = "ccw"
torque_limit = "1e6 N m"

[[drives]]
name = "ccw"
count = 2
gear_stiffness = "6.4e7 N m/rad"
backlash = "2 mdeg"
bias = "-6e3 N m"
pair = "cw"
torque_limit = "1e6 N m"
"""

#: the same pair with equal stiffnesses (the groups' motors then stay together)
EQUAL = PAIR.replace('gear_stiffness = "6.4e7 N m/rad"\n', "")


def _axis(tmp_path_factory, text, name):
    p = tmp_path_factory.mktemp("gap") / name
    p.write_text(text)
    return p, from_toml(p)


@pytest.fixture(scope="module")
def pair(tmp_path_factory):
    return _axis(tmp_path_factory, PAIR, "pair.toml")


@pytest.fixture(scope="module")
def design(pair):
    _, m = pair
    dd = select_for_drives(m, rate=RATE)
    assert dd.safe and dd.design.feasible
    return dd


def _step(m, law, d):
    return resolving_step(m.plant, law, inputs={"rate": RATE, "dither": d})[0]


def _lumped_and_gaps(m, d, duration):
    dt = _step(m, m.friction, d)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        lumped = m.track(RATE, dither=d, duration=duration, dt=dt)
    return lumped, track_gaps(m, RATE, dither=d, duration=duration, dt=dt)


def _rel(a, b, name):
    x, y = np.asarray(a[name]), np.asarray(b[name])
    assert x.shape == y.shape
    return float(np.max(np.abs(x - y)) / np.max(np.abs(x)))


def test_equal_groups_with_closed_meshes_are_the_lumped_run(tmp_path_factory):
    """Groups of equal stiffness keep their motors together: with every mesh closed the
    loop is the lumped one row for row, the motors' angles shifted by the play and the
    bias (measured 7.3e-12 of the largest error over 1.5 s; rounding of 48 000 steps)."""
    _, m = _axis(tmp_path_factory, EQUAL, "equal.toml")
    lumped, run = _lumped_and_gaps(m, Dither(0.14 * DEG, 100.0, ramp=RAMP), 1.5)
    assert run.switches == [] and all(g.closed for g in run.groups)
    for name in ("cross_elevation_error", "elevation_error", "pinion_torque", "velocity"):
        assert _rel(lumped, run.result, name) < 1e-9, name
    assert np.array_equal(lumped.stuck, run.result.stuck)


def test_unequal_groups_with_closed_meshes_differ_by_the_gears_compliance(pair):
    """With 8e7 and 6.4e7 N m/rad the groups' motors move apart: the rate loop's mean
    motor sees the springs' compliances averaged (their harmonic mean stiffness), the
    lumped model's one motor their stiffnesses averaged (the arithmetic mean), 1.25 %
    stiffer. That ratio less 1 bounds the difference; measured over 1.5 s: 0.10 % of the
    largest cross-elevation error, 0.21 % elevation, 0.026 % gear torque, 0.12 % wheel
    rate (the loops' transfers differ by at most 0.61 %, near 1 Hz)."""
    _, m = pair
    g = AxisGears(m)
    k = g.stiffness / np.array(g.counts)  # one drive's
    w = np.array(g.counts) / sum(g.counts)
    bound = float(w @ k * (w @ (1.0 / k))) - 1.0
    assert bound == pytest.approx(0.0125, rel=1e-12)
    lumped, run = _lumped_and_gaps(m, Dither(0.14 * DEG, 100.0, ramp=RAMP), 1.5)
    assert run.switches == []
    for name in ("cross_elevation_error", "elevation_error", "pinion_torque", "velocity"):
        assert 1e-6 < _rel(lumped, run.result, name) < bound, name


@pytest.mark.slow
def test_the_designs_dither_keeps_every_mesh_closed_and_above_its_limit_opens(pair, design):
    """At every corner of the friction range the design's dither (0.1428 deg/s at
    100 Hz, backlash margins 1.198 to 1.595) leaves both meshes on their flanks; twice the
    smallest backlash limit (0.1762 deg/s) opens both, once a dither period."""
    _, m = pair
    d0, f = design.design.amplitude, design.design.frequency
    limit = min(x.amplitude_limit for ms in design.report.margins for x in ms)
    assert d0 < limit
    corners = friction_corners(m)
    assert len(corners) == 4
    for Tc, Ts in corners:
        law = Karnopp(Tc, Ts, m.friction.vc)
        for amplitude, opens in ((d0, False), (2.0 * limit, True)):
            d = Dither(amplitude, f, ramp=RAMP)
            run = track_gaps(m, RATE, dither=d, duration=2.0, dt=_step(m, law, d),
                             friction=law)
            if not opens:
                assert run.switches == [] and all(g.closed for g in run.groups)
                # the design's bound holds: the flank torque stays above 1 - 1/margin
                assert all(g.margin > 1.0 - 1.0 / design.report.backlash_margin
                           for g in run.groups)
            else:
                assert all(g.openings > 50 for g in run.groups), (Tc, Ts)
                # a dither period apart (100 Hz), after the ramp brings the dither up
                cw = run.groups[0]
                assert cw.openings / (2.0 - cw.first_open) == pytest.approx(f, rel=0.1)
            assert all(g.limit_time is None for g in run.groups)


@pytest.mark.slow
def test_the_switches_do_not_depend_on_the_step(pair):
    """The contact switches are located inside the steps: at 1, 1/2 and 1/4 of the
    resolving step the run has the same 178 switches in 1.2 s, their times within half
    a step of those at 1/8 (the dither held over each step: first order in the step)."""
    _, m = pair
    d = Dither(0.3524 * DEG, 100.0, ramp=RAMP)
    dt = _step(m, m.friction, d)
    ref = track_gaps(m, RATE, dither=d, duration=1.2, dt=dt / 8)
    t_ref = np.array([s[0] for s in ref.switches])
    assert len(t_ref) > 100
    for h in (1, 2, 4):
        run = track_gaps(m, RATE, dither=d, duration=1.2, dt=dt / h)
        assert [s[1:] for s in run.switches] == [s[1:] for s in ref.switches]
        t = np.array([s[0] for s in run.switches])
        assert np.max(np.abs(t - t_ref)) < 0.5 * dt / h


def test_one_group_without_play_is_the_lumped_drive(tmp_path_factory):
    """A single group of all the drives, no bias, no backlash: one motor behind a spring,
    the lumped model itself (to rounding)."""
    body = PAIR.split("[[drives]]")[0]
    _, m = _axis(tmp_path_factory, body + '[[drives]]\nname = "all"\ncount = 4\n',
                 "one.toml")
    g = AxisGears(m)
    assert g.n_groups == 1 and g.play[0] == 0.0 and g.n_states == m.plant_matrices.n
    lumped, run = _lumped_and_gaps(m, Dither(0.14 * DEG, 100.0), 0.5)
    assert _rel(lumped, run.result, "cross_elevation_error") < 1e-9


def test_what_the_gap_run_refuses_by_name(tmp_path_factory):
    with pytest.raises(ParameterError) as exc:
        AxisGears(gbt())
    assert exc.value.parameter == "model"
    sched = PAIR.replace('pair = "ccw"\n', 'pair = "ccw"\nbias_schedule = "linear"\n'
                         'bias_release = "5e4 N m"\n', 1)
    _, m = _axis(tmp_path_factory, sched, "sched.toml")
    with pytest.raises(ParameterError) as exc:
        AxisGears(m)
    assert exc.value.parameter == "drives[0].bias_schedule"
    _, m = _axis(tmp_path_factory, PAIR, "p.toml")
    with pytest.raises(ParameterError) as exc:
        track_gaps(m, RATE, duration=0.1, dt=0.0)
    assert exc.value.parameter == "dt"
    with pytest.raises(ResourceLimitError) as exc:  # before it starts: 1e6 steps, 1 MB
        track_gaps(m, RATE, duration=10.0, dt=1e-5, max_memory=1e6)
    assert exc.value.parameter == "duration"
    run = track_gaps(m, RATE, duration=0.05, dt=1e-4, states=True)
    assert run.result.states.shape == (500, AxisGears(m).n_states)


@pytest.mark.slow
def test_simulate_backlash_exact_prints_and_writes_the_gaps(pair, capsys):
    p, _ = pair
    argv = ["simulate", "--config", str(p), "--rate", "0.05mdeg/s", "--amplitude",
            "0.3524deg/s", "--frequency", "100Hz", "--duration", "1.2s", "--window", "1s",
            "1.2s", "--ramp", "1s"]
    status, closed, err = run_main(argv, capsys)
    assert status == 0, err
    assert "cw: mesh OPENS" in closed and "--backlash exact" in closed
    status, out, err = run_main([*argv, "--backlash", "exact"], capsys)
    assert status == 0, err
    out_exact = out
    assert "cw: mesh opened" in out and "play crossed exactly" in out
    assert "N m limit" in out and "error budget: not computed" in out
    status, out, err = run_main([*argv, "--backlash", "exact", "--json"], capsys)
    data = json.loads(out)
    assert data["backlash"] == "exact" and data["error_budget"] is None
    assert [g["name"] for g in data["drive_gaps"]] == ["cw", "ccw"]
    assert all(g["openings"] > 0 for g in data["drive_gaps"])
    assert data["units"]["open_time"] == "s" and data["units"]["peak_motor_torque"] == "N m"
    out_file = p.parent / "gaps.csv"
    status, out, err = run_main([*argv, "--backlash", "exact", "--out", str(out_file)],
                                capsys)
    assert status == 0, err
    header = out_file.read_text().splitlines()[0].split(",")
    assert "mesh_torque[cw] [N m]" in header and "motor_torque[ccw] [N m]" in header
    # the default is the closed run, as it was
    status, same, err = run_main([*argv, "--backlash", "closed"], capsys)
    assert status == 0 and same == closed
    # auto: the closed run opened a mesh, so the run shown is the one with the play
    status, auto, err = run_main([*argv, "--backlash", "auto"], capsys)
    assert status == 0, err
    assert "--backlash auto: the closed run opened a mesh" in auto
    assert auto.split("drives (")[0] == out_exact.split("drives (")[0]
    # and where the meshes stay closed, auto is the closed run
    calm = [a if a != "0.3524deg/s" else "0.1deg/s" for a in argv]
    status, calm_closed, err = run_main(calm, capsys)
    status, calm_auto, err = run_main([*calm, "--backlash", "auto"], capsys)
    assert status == 0 and calm_auto == calm_closed and "mesh closed throughout" in calm_auto


def test_simulate_backlash_exact_needs_drives(capsys):
    status, out, err = run_main(["simulate", "--rate", "0.3mdeg/s", "--duration", "0.1s",
                                 "--window", "0s", "0.1s", "--backlash", "exact"], capsys)
    assert_usage_error(status, out, err, "--backlash")


@pytest.mark.slow
def test_an_elevation_file_with_its_pinions_play(tmp_path_factory):
    """The paired elevation file of tests/models/test_drives.py (two groups of four
    pinions, biases +-3e3 N m, the gravity preload of 866.8 N m per pinion): with the
    meshes closed (1e-3 rad/s at 24 Hz, measured smallest flank torques 0.926 and 0.767
    of the static torques, as the closed run's check) the lumped run to 7.3e-13 over 3 s;
    at 20 times that dither both meshes open (the motors then far over their limits,
    which the run reports, not models)."""
    from toolkit.models.contacts import simulated_contacts
    from toolkit.models.elevation import from_toml as elevation_file

    p = tmp_path_factory.mktemp("gap") / "el.toml"
    p.write_text(ELEVATION_PAIRED)
    m = elevation_file(p)
    g = AxisGears(m)
    assert g.statics == pytest.approx([3000.0 + m.gravity_bias, -3000.0 + m.gravity_bias],
                                      rel=1e-15)
    rate = 0.3 * MDEG
    d = Dither(1e-3, 24.0, ramp=RAMP)
    dt = resolving_step(m.plant, m.friction, inputs={"rate": rate, "dither": d})[0]
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        lumped = m.track(rate, dither=d, duration=2.0, dt=dt)
    run = track_gaps(m, rate, dither=d, duration=2.0, dt=dt)
    assert run.switches == []
    for name in ("cross_elevation_error", "elevation_error", "pinion_torque", "velocity"):
        assert _rel(lumped, run.result, name) < 1e-9, name
    closed = simulated_contacts(m, t=lumped.t, pinion_torque=lumped["pinion_torque"])
    for c, x in zip(closed, run.groups, strict=True):
        assert x.static == c.static and x.margin == pytest.approx(c.margin, rel=1e-9)
    loud = Dither(20e-3, 24.0, ramp=RAMP)
    run = track_gaps(m, rate, dither=loud, duration=2.0, dt=dt)
    assert all(x.openings > 10 for x in run.groups)
    assert all(x.limit_time is not None for x in run.groups)


def _event_driven(gears, rate, d, t_end):
    """The contact switches of the same loop integrated independently: scipy's DOP853
    (rtol 1e-11) on each mode's equations with the dither continuous, every contact row
    a terminal event; without friction at the wheels."""
    from scipy.integrate import solve_ivp

    x = gears.lift(np.zeros(gears.model.plant_matrices.n))
    c, t, out = gears.contacts_of(x), 0.0, []
    while t < t_end:
        P = gears.plant(c)
        A, B = np.asarray(P.A), np.asarray(P.B)
        rows, groups = gears.contact_rows(c)

        def f(tt, xx, A=A, B=B):
            return A @ xx + B @ np.array([0.0, rate, float(d(tt)), 1.0])

        events = []
        for j in range(rows.shape[0]):
            def ev(tt, xx, r=rows[j]):
                return r[:-1] @ xx + r[-1]
            ev.terminal, ev.direction = True, -1
            events.append(ev)
        sol = solve_ivp(f, (t, t_end), x, method="DOP853", rtol=1e-11, atol=1e-16,
                        events=events, max_step=1e-3)
        hits = [(sol.t_events[j][0], j) for j in range(len(events)) if sol.t_events[j].size]
        if not hits:
            return out
        t, j = min(hits)
        x = sol.y_events[j][0]
        c = gears.next_contacts(c, groups[j], x)
        out.append((t, groups[j], c))
    return out


@pytest.mark.slow
def test_the_switches_are_those_of_an_event_driven_integration(pair):
    """Against DOP853 on the same modes (wheels without friction, 1e-6 N m in the
    reference simulator): the same 96 switches in 1 s at twice the backlash limit, in the
    same order, their times 0.509 and 0.502 of a step late at most at the resolving step
    and at a quarter of it, 0.49999 on average: the simulator holds the dither over each
    step, which delays it by half a step; the switches themselves are located."""
    _, m = pair
    d = Dither(0.3524 * DEG, 100.0, ramp=RAMP)
    dt = _step(m, m.friction, d)
    law = Karnopp(1e-6, 1e-6, m.friction.vc)
    ref = _event_driven(AxisGears(m), RATE, d, 1.0)
    assert len(ref) > 50
    t_ref = np.array([s[0] for s in ref])
    for h in (1, 4):
        run = track_gaps(m, RATE, dither=d, duration=1.0, dt=dt / h, friction=law)
        assert [s[1:] for s in run.switches] == [s[1:] for s in ref]
        t = np.array([s[0] for s in run.switches])
        assert np.max(np.abs(t - t_ref)) < 0.6 * dt / h


def test_an_axis_without_drives_runs_as_it_did(capsys):
    """The lumped drive (no [[drives]]): --backlash closed and auto are the run it was,
    its JSON without the new keys."""
    argv = ["simulate", "--rate", "0.3mdeg/s", "--duration", "0.5s", "--window", "0s",
            "0.5s", "--amplitude", "0.18deg/s", "--frequency", "30Hz"]
    status, plain, err = run_main(argv, capsys)
    assert status == 0, err
    for mode in ("closed", "auto"):
        status, out, err = run_main([*argv, "--backlash", mode], capsys)
        assert status == 0 and out == plain
    status, out, err = run_main([*argv, "--json"], capsys)
    data = json.loads(out)
    assert "backlash" not in data and "drive_gaps" not in data and data["error_budget"]
