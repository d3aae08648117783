"""Sweeps on the reference simulator: parallel results equal serial ones bit for bit, the
disk cache resumes an interrupted sweep, and the Monte Carlo study is reproducible."""

from __future__ import annotations

import os
import threading
from concurrent.futures import ThreadPoolExecutor

import numpy as np
import pytest

from toolkit.core.units import DEG, MDEG
from toolkit.friction.dither import Dither
from toolkit.models.telescope import TelescopeModel, gbt
from toolkit.studies import executors, runs
from toolkit.studies import sweeps as sw

# Short runs keep the tests fast; the statistics window is the last 2 s of 6 s. The
# engine's properties (order, bitwise equality, caching) do not depend on the length, nor
# on the step: a 1 ms step is too long for the dithered cases, and the StepWarning that
# says so is expected here (test_a_sweeps_step_warning_obeys_the_callers_filter checks it).
pytestmark = pytest.mark.filterwarnings("ignore::toolkit.simulation.steps.StepWarning")
RUN = {"duration": 6.0, "dt": 1e-3, "window": (4.0, 6.0)}
GRID = {"amplitude": [0.0, 0.18 * DEG], "rate": [0.1 * MDEG, 0.3 * MDEG], "mu": [0.0012, 0.002]}


def _direct(model, case):
    """The statistics of one case computed here, without the engine."""
    run_model = gbt(mu=case["mu"], a=case["a"], vc=case["vc"])
    dither = Dither(case["amplitude"], case["frequency"]) if case["amplitude"] > 0 else None
    res = run_model.track(case["rate"], dither=dither, duration=RUN["duration"], dt=RUN["dt"])
    t0, t1 = RUN["window"]
    return {"max_el": res.max_abs("elevation_error", t0, t1),
            "max_xel": res.max_abs("cross_elevation_error", t0, t1),
            "pp_xel": res.peak_to_peak("cross_elevation_error", t0, t1),
            "stuck_fraction": res.stuck_fraction(t0, t1),
            "max_stuck_time": sw.longest_stuck_time(res, t0=t0, t1=t1)}


class CountingExecutor(ThreadPoolExecutor):
    """A thread pool that counts the cases it is given (and can fail on request)."""

    def __init__(self, fail_after_chunks=None):
        super().__init__(max_workers=1)
        self.cases = 0
        self.chunks = 0
        self.fail_after = fail_after_chunks
        self._lock = threading.Lock()

    def submit(self, fn, parcel, cases):
        with self._lock:
            self.chunks += 1
            index = self.chunks
        if self.fail_after is not None and index > self.fail_after:
            def interrupted(*_):
                raise KeyboardInterrupt
            return super().submit(interrupted)
        self.cases += len(cases)
        return super().submit(fn, parcel, cases)


def test_sweep_table_layout_and_order(model):
    table = sw.sweep(model, grid=GRID, executor=CountingExecutor(), **RUN)
    assert len(table) == 8
    assert table.columns[:8] == ("amplitude", "frequency", "waveform", "rate", "mu", "a", "vc",
                                 "seed")
    assert table.columns[-len(sw.STATISTICS):] == tuple(sw.STATISTICS)
    assert list(table["mu"]) == [0.0012, 0.002] * 4  # last axis fastest
    assert table.units["rate"] == "rad/s" and table.units["max_xel"] == "rad"
    assert np.all(table["a"] == model.friction.Ts / model.friction.Tc)
    assert np.all(table["vc"] == model.friction.vc)


def test_sweep_matches_runs_of_the_model_built_with_that_friction(model):
    """The engine's friction override (Tc scaled by mu, Ts = a Tc) is the model's own
    eq. 2-3: the same statistics as gbt(mu=..., a=..., vc=...) within 1e-9 relative
    (the two laws differ only in the last bits of Tc = mu r F)."""
    grid = {"amplitude": [0.0, 0.18 * DEG], "mu": [0.0012, 0.002], "a": [1.2],
            "vc": [0.5 * MDEG]}
    table = sw.sweep(model, grid=grid, executor=CountingExecutor(), **RUN)
    for row in table:
        ref = _direct(model, row)
        for k, v in ref.items():
            assert row[k] == pytest.approx(v, rel=1e-9, abs=1e-15), (k, row)


def test_process_pool_and_threads_give_bitwise_equal_tables(model):
    local = sw.sweep(model, grid=GRID, workers=2, progress=False, **RUN)
    threads = sw.sweep(model, grid=GRID, executor=CountingExecutor(), chunksize=3, **RUN)
    assert local.rows == threads.rows  # == on floats: bitwise (no NaN can occur)


def test_cache_skips_finished_cases(model, tmp_path):
    first = CountingExecutor()
    t1 = sw.sweep(model, grid=GRID, executor=first, cache_dir=tmp_path, **RUN)
    assert first.cases == 8 and len(os.listdir(tmp_path)) == 8
    again = CountingExecutor()
    t2 = sw.sweep(model, grid=GRID, executor=again, cache_dir=tmp_path, **RUN)
    assert again.cases == 0 and t2.rows == t1.rows
    # a larger grid computes only its new cases
    bigger = dict(GRID, rate=[0.1 * MDEG, 0.2 * MDEG, 0.3 * MDEG])
    more = CountingExecutor()
    t3 = sw.sweep(model, grid=bigger, executor=more, cache_dir=tmp_path, **RUN)
    assert more.cases == 4 and len(t3) == 12
    # another model (other loop, same grid) shares no cache file
    other = CountingExecutor()
    sw.sweep(gbt(mu=0.0016), grid=GRID, executor=other, cache_dir=tmp_path, **RUN)
    assert other.cases == 8


def test_interrupted_sweep_resumes_without_recomputing(model, tmp_path):
    full = sw.sweep(model, grid=GRID, executor=CountingExecutor(), **RUN)
    broken = CountingExecutor(fail_after_chunks=3)
    with pytest.raises(KeyboardInterrupt):
        sw.sweep(model, grid=GRID, executor=broken, cache_dir=tmp_path, chunksize=1, **RUN)
    done = len(os.listdir(tmp_path))
    assert 0 < done <= 3
    assert not [f for f in os.listdir(tmp_path) if f.endswith(".tmp")]
    resume = CountingExecutor()
    resumed = sw.sweep(model, grid=GRID, executor=resume, cache_dir=tmp_path, chunksize=1, **RUN)
    assert resume.cases == 8 - done
    assert resumed.rows == full.rows


def test_corrupt_cache_file_is_recomputed(model, tmp_path):
    sw.sweep(model, grid={"rate": [0.3 * MDEG]}, executor=CountingExecutor(), cache_dir=tmp_path,
             **RUN)
    (name,) = os.listdir(tmp_path)
    (tmp_path / name).write_text("{ half a file")
    redo = CountingExecutor()
    with pytest.warns(sw.CacheRecordWarning, match="not used: not a JSON record"):
        sw.sweep(model, grid={"rate": [0.3 * MDEG]}, executor=redo, cache_dir=tmp_path, **RUN)
    assert redo.cases == 1


def test_model_rebuilt_in_a_worker_is_the_callers(model):
    fp = sw.model_fingerprint(model)
    parcel = runs.pack_model(model, fingerprint=fp)
    # the GBT-like model travels as its class and parameters, whether or not it pickles
    assert parcel[0] == "params"
    runs._WORKER_MODELS.clear()
    rebuilt = runs.unpack_model(parcel)
    assert rebuilt is not model and sw.model_fingerprint(rebuilt) == fp
    assert sw.model_fingerprint(gbt(mu=0.0016)) != fp


def test_sweep_rejects_bad_arguments(model, tmp_path):
    with pytest.raises(ValueError, match="amplitdue"):
        sw.sweep(model, grid={"amplitdue": [1.0]})
    with pytest.raises(ValueError, match="rate"):
        sw.sweep(model, grid={"rate": [-1e-6]})
    with pytest.raises(ValueError, match="workers"):
        sw.sweep(model, grid={"rate": [1e-6]}, workers=0)
    with pytest.raises(ValueError, match=r"workers must be <= \d+ \(the limit"):
        sw.sweep(model, grid={"rate": [1e-6]}, workers=10**6)
    with pytest.raises(TypeError, match="executor"):
        sw.sweep(model, grid={"rate": [1e-6]}, executor="tcp://127.0.0.1:8786", **RUN)
    blocker = tmp_path / "file"
    blocker.write_text("")
    with pytest.raises(ValueError, match="cache_dir"):
        sw.sweep(model, grid={"rate": [1e-6]}, cache_dir=blocker / "sub", **RUN)


# --------------------------------------------------------------------------- Monte Carlo

MC = {"n": 6, "seed": 3, **RUN}


def test_robustness_is_seeded_and_reproducible(model):
    d = Dither(0.18 * DEG, 30.0)
    a = sw.robustness(model, design_or_dither=d, executor=CountingExecutor(), **MC)
    b = sw.robustness(model, design_or_dither=d, executor=CountingExecutor(), **MC)
    assert a.table.rows == b.table.rows
    c = sw.robustness(model, design_or_dither=d, executor=CountingExecutor(), **{**MC, "seed": 4})
    assert not np.array_equal(a.table["mu"], c.table["mu"])
    # case i depends only on (seed, i): a smaller study is a prefix of a larger one
    small = sw.robustness(model, design_or_dither=d, executor=CountingExecutor(), **{**MC, "n": 3})
    assert small.table.rows == a.table.rows[:3]


def test_robustness_draws_within_the_ranges_and_applies_its_definitions(model):
    d = Dither(0.18 * DEG, 30.0)
    r = sw.robustness(model, design_or_dither=d, executor=CountingExecutor(), **MC)
    t = r.table
    assert len(t) == 6
    assert np.all((t["rate"] >= 0.06 * MDEG) & (t["rate"] <= 0.4 * MDEG))
    assert np.all((t["mu"] >= 0.0012) & (t["mu"] <= 0.002))
    assert np.all((t["a"] >= 1.2) & (t["a"] <= 1.3))
    vc0 = model.friction.vc
    assert np.all((t["vc"] >= 0.5 * vc0) & (t["vc"] <= 1.5 * vc0))
    crit = r.criteria
    assert crit["max_stuck_time"] == 0.25 / 30.0  # a quarter of the dither period
    cycling = t["max_stuck_time_off"] > crit["max_stuck_time"]
    quenched = cycling & (t["max_stuck_time"] <= crit["max_stuck_time"]) & (
        t["pp_xel"] <= crit["max_pp_ratio"] * t["pp_xel_off"])
    assert np.array_equal(t["cycling"], cycling) and np.array_equal(t["quenched"], quenched)
    assert r.n_cycling == int(cycling.sum())
    if r.n_cycling:
        assert r.quenched_fraction == quenched.sum() / cycling.sum()
    else:
        assert r.quenched_fraction is None
    assert r.worst_max_xel == t["max_xel"].max() and r.worst_max_el == t["max_el"].max()
    assert r.worst_case["max_xel"] == r.worst_max_xel
    # the undithered twin of each case is the same friction and rate without dither
    off = sw.sweep(model, grid=[{k: row[k] for k in ("rate", "mu", "a", "vc")} for row in t],
                   executor=CountingExecutor(), **RUN)
    assert np.array_equal(off["pp_xel"], t["pp_xel_off"])
    summary = r.summary()
    assert summary["n"] == 6 and summary["dither"]["amplitude"] == 0.18 * DEG
    assert "quenched" in r.describe()


@pytest.mark.parametrize("kw, name", [
    ({"n": 0}, "n"), ({"seed": -1}, "seed"), ({"mu_range": (0.002, 0.0012)}, "mu_range"),
    ({"a_range": (0.8, 1.3)}, "a_range"), ({"rate_range": (0.0, 1e-6)}, "rate_range"),
    ({"vc_range": (1.0,)}, "vc_range"), ({"max_pp_ratio": 0.0}, "max_pp_ratio"),
    ({"max_stuck_time": -1e-3}, "max_stuck_time"),
])
def test_robustness_rejects_bad_arguments(model, kw, name):
    with pytest.raises((ValueError, TypeError), match=name):
        sw.robustness(model, design_or_dither=Dither(0.18 * DEG, 30.0), **{"n": 2, **kw})


def test_robustness_needs_a_dither(model):
    with pytest.raises(TypeError, match="design_or_dither"):
        sw.robustness(model, design_or_dither=0.18 * DEG, n=2)
    with pytest.raises(ValueError, match="amplitude"):
        sw.robustness(model, design_or_dither=Dither(0.0, 30.0), n=2)


def test_one_worker_runs_here_and_matches_the_pool(model, tmp_path):
    pool = sw.sweep(model, grid=GRID, workers=2, progress=False, **RUN)
    here = sw.sweep(model, grid=GRID, workers=1, progress=False, cache_dir=tmp_path, **RUN)
    assert here.rows == pool.rows
    assert len(os.listdir(tmp_path)) == 8


def test_robustness_plot_draws_every_case(model):
    from tests.plot_checks import assert_result_figure

    r = sw.robustness(model, design_or_dither=Dither(0.18 * DEG, 30.0),
                      executor=CountingExecutor(), **MC)
    fig = r.plot()
    assert_result_figure(fig, "Robustness", "30 Hz")
    assert sum(len(c.get_offsets()) for c in fig.axes[0].collections) == len(r.table)


def test_robustness_of_a_design_uses_its_own_dither(model):
    from toolkit.design.selection import select_dither

    design = select_dither(model, rate=0.3 * MDEG)
    r = sw.robustness(model, design_or_dither=design, n=2, executor=CountingExecutor(), **RUN)
    d = design.dither()
    assert r.dither == {"amplitude": d.amplitude, "frequency": d.frequency,
                        "waveform": d.waveform, "ramp": d.ramp}
    assert r.criteria["max_stuck_time"] == 0.25 / d.frequency


def test_progress_bar_on_request_and_silence_otherwise(model, capsys):
    sw.sweep(model, grid={"rate": [0.1 * MDEG, 0.3 * MDEG]}, executor=CountingExecutor(),
             progress=True, **RUN)
    err = capsys.readouterr().err
    assert "sweep" in err and "0/2" in err and "case/s" in err
    sw.sweep(model, grid={"rate": [0.1 * MDEG, 0.2 * MDEG]}, executor=CountingExecutor(),
             progress=False, **RUN)
    assert capsys.readouterr().err == ""
    # default: the bar waits a second before it appears, so a short sweep stays silent
    sw.sweep(model, grid={"rate": [0.15 * MDEG]}, executor=CountingExecutor(), **RUN)
    assert capsys.readouterr().err == ""


class _Unpicklable(TelescopeModel):
    def __reduce__(self):
        raise TypeError("this model does not pickle")


def test_a_model_that_does_not_pickle_still_travels_and_takes_its_friction(model):
    # neither the parcel to the workers nor the per-case friction copy goes through pickle
    m = _Unpicklable(dict(model.params))
    fp = sw.model_fingerprint(m)
    parcel = runs.pack_model(m, fingerprint=fp)
    assert parcel[0] == "params"
    runs._WORKER_MODELS.clear()
    assert sw.model_fingerprint(runs.unpack_model(parcel)) == fp
    fr = sw.friction_for(m, mu=0.0016, a=1.3, vc=m.friction.vc)
    run = runs.with_friction(m, friction=fr)
    assert type(run) is _Unpicklable and run.friction is fr and m.friction is not fr
    assert run.plant is m.plant


def test_chunks_balance_the_steps_and_go_out_longest_first():
    # equal cases: chunks of MAX_CHUNK in grid order, as many per worker as fit
    even = [{"duration": 40.0, "dt": 1e-3}] * 64
    chunks = executors.case_chunks(even, todo=list(range(64)), n_workers=2, chunksize=None)
    assert chunks == [list(range(k, k + 8)) for k in range(0, 64, 8)]
    # a case at a hundredth of the others' step costs a hundred of them: it stands alone
    # and goes first; the rest keep their order, each case exactly once
    mixed = [{"duration": 40.0, "dt": 1e-3} for _ in range(40)]
    mixed[13]["dt"] = 1e-5
    chunks = executors.case_chunks(mixed, todo=list(range(40)), n_workers=2, chunksize=None)
    assert chunks[0] == [13]
    assert sorted(i for ch in chunks for i in ch) == list(range(40))
    assert all(len(ch) <= sw.MAX_CHUNK for ch in chunks)
    # a given chunk size cuts in order (the longest chunk still first)
    assert executors.case_chunks(mixed, todo=list(range(40)), n_workers=2,
                                 chunksize=20) == [list(range(20)), list(range(20, 40))]


def test_longest_stuck_time_of_a_decimated_trace_is_in_seconds():
    """On the two-mass axis in stick-slip: a trace keeping every 10th step gives the
    longest hold of the full trace to within one kept sample's spacing."""
    from toolkit.friction.karnopp import Karnopp
    from toolkit.models.examples import two_mass
    from toolkit.simulation.simulator import simulate

    plant, law, dt = two_mass(), Karnopp(Tc=20.0, Ts=25.0, vc=1e-7), 1e-4
    full = simulate(plant, law, 3.0, dt=dt, inputs={"rate": 2e-4})
    dec = simulate(plant, law, 3.0, dt=dt, inputs={"rate": 2e-4}, decimate=10)
    hold = sw.longest_stuck_time(full, t0=1.0, t1=3.0)
    assert hold > 0.05  # it sticks for a good part of the window
    assert abs(sw.longest_stuck_time(dec, t0=1.0, t1=3.0) - hold) <= 10 * dt


def test_a_sweeps_step_warning_obeys_the_callers_filter(tmp_path):
    """A 70-m axis swept with a dither at a step too long for it: the StepWarning is
    raised by default and silenced by the caller's own filter."""
    import warnings

    from tests.example_axes import AXIS_70M
    from toolkit.models.telescope import from_toml
    from toolkit.simulation.steps import StepWarning

    path = tmp_path / "axis70.toml"
    path.write_text(AXIS_70M)
    model = from_toml(path)
    grid = {"amplitude": [0.18 * DEG], "frequency": [30.0], "rate": [0.3 * MDEG]}
    run = {"duration": 0.5, "dt": 1e-3, "window": (0.25, 0.5)}
    with pytest.warns(StepWarning):
        sw.sweep(model, grid=grid, workers=1, **run)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("ignore", StepWarning)
        sw.sweep(model, grid=grid, workers=1, **run)
    assert not [w for w in caught if issubclass(w.category, StepWarning)]
