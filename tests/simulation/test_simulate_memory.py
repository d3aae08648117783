"""Bounded-memory simulation: inputs generated inside the compiled loop, decimated traces,
window statistics without a trace, on plants that are not the GBT model."""

from __future__ import annotations

import functools

import numpy as np
import pytest

from tests.lazy import ct
from toolkit.friction.dither import WAVEFORMS, Dither
from toolkit.friction.karnopp import Karnopp
from toolkit.friction.laws import Stribeck, lugre_canudas1995
from toolkit.models.examples import pid_mass, pulled_mass, two_mass
from toolkit.simulation.simulator import (
    WindowSummary,
    discretize,
    input_program,
    input_samples,
    simulate,
    simulate_batch,
)

LAW = Karnopp(Tc=20.0, Ts=25.0, vc=1e-7)
DT = 1e-4
RATE = 2e-4  # rad/s: stick-slip on this axis without dither


@functools.cache
def _axis():
    """The two-mass axis (drive + load, PI rate and position loops, tracking a rate),
    built once, when the first test needs it."""
    return two_mass()


def _dither(waveform="sine"):
    return Dither(0.02, 40.0, waveform, ramp=0.3, seed=7, phase=0.3)


@pytest.mark.parametrize("waveform", WAVEFORMS)
def test_loop_inputs_equal_the_dither_bitwise(waveform):
    """The loop's own dither (evaluated from its parameters) is Dither.__call__ at the
    same times, bit for bit, before and after the ramp and across the Gaussian holds."""
    d = _dither(waveform)
    dp = discretize(_axis(), DT)
    n = 9000  # 0.9 s: through the 0.3 s ramp and 36 periods
    np.testing.assert_array_equal(input_samples(dp, {"rate": RATE}, n)[0], RATE)
    prog = input_program(dp, {"rate": d}, n)
    assert prog.U.size <= 1  # nothing of the run's length is sampled for a dither
    np.testing.assert_array_equal(prog.samples(0, n + 1)[0], d(np.arange(n + 1) * DT))


def test_arrays_and_callables_keep_their_samples():
    """User inputs of any shape of time: an array (n or n + 1 samples) and a callable are
    sampled up front and read back unchanged."""
    dp = discretize(pid_mass(), 1e-3)
    n = 500
    arr = np.sin(np.arange(n) * 0.01)
    U = input_samples(dp, {"setpoint": arr}, n)
    np.testing.assert_array_equal(U[0, :n], arr)
    assert U[0, n] == arr[-1]  # the last value held for the look-ahead
    f = np.cos  # a vectorised callable of t
    np.testing.assert_array_equal(input_samples(dp, {"setpoint": f}, n)[0],
                                  np.cos(np.arange(n + 1) * 1e-3))


@pytest.mark.parametrize("decimate", [1, 7, 64])
def test_decimated_trace_is_the_full_trace_at_its_samples(decimate):
    d = _dither("triangle")
    inputs = {"rate": lambda t: RATE + d(t)}  # a callable: sampled up front
    full = simulate(_axis(), LAW, 1.5, dt=DT, inputs=inputs, states=True)
    dec = simulate(_axis(), LAW, 1.5, dt=DT, inputs=inputs, states=True, decimate=decimate)
    k = slice(None, None, decimate)
    assert dec.decimate == decimate and dec.dt == full.dt == DT
    assert dec.t.size == -(-full.t.size // decimate)
    np.testing.assert_array_equal(dec.t, full.t[k])
    for nm in full.outputs:
        np.testing.assert_array_equal(dec.outputs[nm], full.outputs[nm][k])
    for a, b in ((dec.friction, full.friction), (dec.applied, full.applied),
                 (dec.stuck, full.stuck), (dec.states, full.states[k]),
                 (dec.inputs["rate"], full.inputs["rate"][k])):
        np.testing.assert_array_equal(a, b if b.shape == a.shape else b[k])


def test_decimated_law_trace_with_substeps():
    """The LuGre law sub-steps (11 law steps per reported step here); decimation keeps
    every k-th reported sample, with the friction the mean over its own sub-steps."""
    law = lugre_canudas1995()
    full = simulate(pulled_mass(), law, 20.0, dt=1e-2, inputs={"pull": 0.1}, states=True)
    dec = simulate(pulled_mass(), law, 20.0, dt=1e-2, inputs={"pull": 0.1}, states=True,
                   decimate=5)
    assert full.substeps == dec.substeps == 11 and dec.decimate == 5
    for a, b in ((dec.velocity, full.velocity), (dec.friction, full.friction),
                 (dec.bristle, full.bristle), (dec.states, full.states),
                 (dec.outputs["spring_force"], full.outputs["spring_force"])):
        np.testing.assert_array_equal(a, b[::5])


def _from_trace(res, t0, t1):
    names = [*res.outputs, "friction", "applied"]
    w = (res.t >= t0 - 1e-9 * res.dt) & (res.t < t1 - 1e-9 * res.dt)
    stuck = res.stuck[w].astype(int)
    runs = np.diff(np.flatnonzero(np.diff(np.concatenate(([0], stuck, [0])))))[::2]
    return ({nm: (res.signal(nm)[w].min(), res.signal(nm)[w].max()) for nm in names},
            stuck.mean(), (runs.max() if runs.size else 0) * res.dt)


def _assert_summary_matches(summ, res, t0, t1):
    # the loop and numpy compare the same doubles: equal, well within 1e-12 relative
    extremes, frac, longest = _from_trace(res, t0, t1)
    assert isinstance(summ, WindowSummary)
    for nm, (lo, hi) in extremes.items():
        np.testing.assert_allclose([summ.minimum[nm], summ.maximum[nm]], [lo, hi],
                                   rtol=1e-12, atol=0)
    assert summ.stuck_fraction == pytest.approx(frac, rel=1e-12)
    assert summ.longest_stuck == pytest.approx(longest, rel=1e-12)
    assert summ.peak_to_peak("error") == pytest.approx(res.peak_to_peak("error", t0, t1),
                                                       rel=1e-12)
    assert summ.max_abs("error") == pytest.approx(res.max_abs("error", t0, t1), rel=1e-12)


# a coarse step on purpose: the test checks equal statistics, which hold at any step
@pytest.mark.filterwarnings("ignore::toolkit.simulation.steps.StepWarning")
@pytest.mark.parametrize("inputs", [{"rate": RATE}, {"rate": _dither("gaussian")}],
                         ids=["stick-slip", "gaussian dither"])
def test_window_statistics_equal_those_of_the_full_trace(inputs):
    t0, t1 = 0.7, 1.45
    res = simulate(_axis(), LAW, 1.5, dt=DT, inputs=inputs)
    summ = simulate(_axis(), LAW, 1.5, dt=DT, inputs=inputs, record="window", window=(t0, t1))
    assert res.stuck.any() and summ.longest_stuck > 0
    _assert_summary_matches(summ, res, t0, t1)
    assert summ.t_start == pytest.approx(t0) and summ.t_end == pytest.approx(t1)
    # the batch's summary mode gives the same figures
    batch = simulate_batch(_axis(), [{"inputs": inputs}], 1.5, dt=DT, friction=LAW,
                           summary=(t0, t1), workers=1)
    assert batch.case(0, DT, summ.n_steps) == summ


def test_window_statistics_of_the_other_laws():
    law = Stribeck(Tc=1.0, Ts=1.5, vs=0.01, vc=1e-6)
    kw = {"inputs": {"pull": 0.1}}
    res = simulate(pulled_mass(), law, 20.0, dt=1e-3, **kw)
    summ = simulate(pulled_mass(), law, 20.0, dt=1e-3, record="window", window=(10.0, 20.0),
                    **kw)
    extremes, frac, longest = _from_trace(res, 10.0, 20.0)
    assert frac > 0.1  # stick-slip
    for nm, (lo, hi) in extremes.items():
        assert (summ.minimum[nm], summ.maximum[nm]) == (lo, hi)
    assert (summ.stuck_fraction, summ.longest_stuck) == (pytest.approx(frac, rel=1e-12),
                                                         pytest.approx(longest, rel=1e-12))


def test_window_mode_keeps_the_stick_chatter_check():
    """A step as long as the stick and slip phases is refused with or without a trace:
    the loop counts the changes of the stuck flag over the whole run (a spring-held
    mass pushed by 1.5 Ts on every other step sticks and breaks away at every step)."""
    P = ct.ss([[0.0, 1.0], [-1.0, -0.2]], [[0.0, 0.0], [1.0, 1.0]], [[0.0, 1.0]], 0.0,
              inputs=["friction", "push"], outputs=["velocity"])
    law = Karnopp(Tc=1.0, Ts=1.0, vc=1e-9)
    push = {"push": 1.5 * (np.arange(201) % 2)}  # on for one step, off for the next
    res = simulate(P, law, 20.0, dt=0.1, inputs=push, check_step=False)
    assert np.count_nonzero(res.stuck[1:] != res.stuck[:-1]) > 0.75 * (res.t.size - 1)
    for record in ("trace", "window"):
        with pytest.raises(ValueError, match="does not resolve the friction's stick events"):
            simulate(P, law, 20.0, dt=0.1, inputs=push, record=record)
    simulate(P, law, 20.0, dt=0.1, inputs=push, record="window", check_step=False)


@pytest.mark.parametrize("kwargs, match", [
    ({"decimate": 0}, "decimate must be an integer >= 1"),
    ({"decimate": 2.0}, "decimate must be an integer"),
    ({"record": "all"}, "record"),
    ({"window": (0.1, 0.2)}, "window applies to record='window'"),
    ({"record": "window", "states": True}, "states=True needs a stored trace"),
    ({"record": "window", "decimate": 3}, "decimate applies to a stored trace"),
    ({"record": "window", "window": (0.3, 0.2)}, "holds no samples"),
    ({"record": "window", "window": 0.2}, "window must be None or a"),
])
def test_bad_recording_arguments(kwargs, match):
    with pytest.raises(ValueError, match=match) as err:
        simulate(_axis(), LAW, 0.5, dt=DT, inputs={"rate": RATE}, **kwargs)
    assert err.value.parameter in ("decimate", "record", "window", "states")


def test_summaries_share_their_figures_and_name_an_unknown_signal():
    inputs = {"rate": RATE}
    one = simulate(_axis(), LAW, 0.5, dt=DT, inputs=inputs, record="window", window=(0.2, None))
    batch = simulate_batch(_axis(), [{"inputs": inputs}] * 2, 0.5, dt=DT, friction=LAW,
                           summary=(0.2, None))
    # the scalar summary returns floats, the batch one array per case, of the same values
    assert type(one.max_abs("error")) is float and type(one.peak_to_peak("error")) is float
    np.testing.assert_array_equal(batch.max_abs("error"), [one.max_abs("error")] * 2)
    np.testing.assert_array_equal(batch.peak_to_peak("error"), [one.peak_to_peak("error")] * 2)
    for summ in (one, batch):
        for method in (summ.max_abs, summ.peak_to_peak):
            with pytest.raises(ValueError, match=r"name='err' .*allowed: \['velocity', "
                                                 r"'error', 'angle', 'friction'") as err:
                method("err")
            assert err.value.parameter == "name"


def test_a_decimated_trace_prints_samples_and_its_decimation():
    full = simulate(_axis(), LAW, 0.5, dt=DT, inputs={"rate": RATE})
    kept = simulate(_axis(), LAW, 0.5, dt=DT, inputs={"rate": RATE}, decimate=10)
    rows = {ln.strip().split("  ")[0]: ln for ln in repr(kept).splitlines()[1:]}
    assert "steps" not in rows  # 500 samples of a 5000-step run are not 500 steps
    assert rows["samples"].split()[-1] == str(kept.t.size) == "500"
    assert rows["decimation"].endswith("1 sample per 10 steps")
    assert "  steps           5000" in repr(full) and "samples" not in repr(full)


def test_tracking_window_statistics_are_half_open():
    """``window_statistics`` reads the samples t0 <= t < t1: a mass pushed from rest
    moves on monotonically, so its largest displacement in the window is the sample just
    before t1 and the sample at t1 (larger) is not in it; trace and window summary agree."""
    from toolkit.studies.sweeps import window_statistics

    mass = ct.ss([[0.0, 1.0], [0.0, 0.0]], [[0.0, 0.0], [1.0, 1.0]],
                 [[0.0, 1.0], [1.0, 0.0], [-1.0, 0.0]], 0.0,
                 inputs=["friction", "push"],
                 outputs=["velocity", "elevation_error", "cross_elevation_error"])
    law, dt, t0, t1 = Karnopp(Tc=1.0, Ts=1.2, vc=1e-9), 1e-3, 0.25, 0.5
    res = simulate(mass, law, 1.0, dt=dt, inputs={"push": 3.0})
    i0, i1 = 250, 500  # the samples at t0 and t1
    assert res.t[i0] == pytest.approx(t0) and res.t[i1] == pytest.approx(t1)
    x = res.outputs["elevation_error"]
    assert np.all(np.diff(x[i0:i1 + 1]) > 0)  # moving on: the sample at t1 is the largest
    stats = window_statistics(res, t0=t0, t1=t1)
    assert stats["max_el"] == x[i1 - 1] < x[i1]
    assert stats["pp_el"] == x[i1 - 1] - x[i0]  # t0 is in, t1 is not
    summ = simulate(mass, law, 1.0, dt=dt, inputs={"push": 3.0}, record="window",
                    window=(t0, t1))
    assert window_statistics(summ, t0=t0, t1=t1) == stats
