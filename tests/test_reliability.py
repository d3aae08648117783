"""No silently wrong number, no hang, no orphan: damaged caches, models that cannot be
simulated, resource limits, killed sweeps and the classes of failure of the command line.

The models are small or short: a smaller axis than the GBT (another track, mass and
friction), the example plants of toolkit.models.examples, and 2-second runs. Each case asserts
the property that matters (the number is right or refused), not only an exit status.
"""

from __future__ import annotations

import json
import math
import os
import warnings
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

import numpy as np
import pytest
from cli_helpers import assert_usage_error, run_main

from reports import cli
from tests.lazy import ct
from tests.sweep_helpers import CountingExecutor
from toolkit.cli import loading
from toolkit.core.checks import ParameterError
from toolkit.core.units import DEG, MDEG
from toolkit.friction.karnopp import Karnopp
from toolkit.models.examples import two_mass
from toolkit.models.telescope import from_toml, gbt, gbt_soft_drive
from toolkit.simulation.simulator import DivergenceError, simulate
from toolkit.studies import cases, records
from toolkit.studies import sweeps as sw

#: 2 s runs, statistics over the last second: enough for the cache and error paths
RUN = {"duration": 2.0, "dt": 1e-3, "window": (1.0, 2.0)}


@pytest.fixture(scope="module")
def small_axis():
    """An axis that is not the GBT: a 19.8 m track, 2.7e6 kg on the wheels, mu 0.0018."""
    return gbt(track_radius=19.8, moving_mass=2.7e6, mu=0.0018)


def _axis_file(tmp_path: Path, **parameters) -> Path:
    path = tmp_path / "axis.toml"
    body = "\n".join(f"{k} = {json.dumps(v)}" for k, v in parameters.items())
    path.write_text(f'name = "test axis"\nbase = "gbt"\n\n[parameters]\n{body}\n')
    return path


# --------------------------------------------------------------------------- cache


def _nan_stat(path: Path):
    rec = json.loads(path.read_text())
    rec["stats"]["max_xel"] = float("nan")
    path.write_text(json.dumps(rec))  # json writes NaN unless told not to


def _scaled_stat(path: Path):
    rec = json.loads(path.read_text())
    rec["stats"]["max_xel"] *= 1000.0
    path.write_text(json.dumps(rec))


def _changed_case(path: Path):
    rec = json.loads(path.read_text())
    rec["case"]["rate"] *= 2.0
    path.write_text(json.dumps(rec))


def _changed_case_consistently(path: Path):
    """Another case, its checksum recomputed: the full case in the record gives it away."""
    rec = json.loads(path.read_text())
    rec["case"]["mu"] = 0.002
    rec["hmac"] = records.payload_digest(rec["key"], case=rec["case"], stats=rec["stats"])
    path.write_text(json.dumps(rec))


def _garbage(path: Path):
    path.write_bytes(bytes(range(256)) * 4)


def _null(path: Path):
    path.write_text("null")


def _directory(path: Path):
    path.unlink()
    path.mkdir()


def _mode_000(path: Path):
    path.chmod(0)


DAMAGE = {"NaN statistic": _nan_stat, "statistic times 1000": _scaled_stat,
          "changed case": _changed_case, "changed case, checksum redone":
          _changed_case_consistently, "binary garbage": _garbage, "null": _null,
          "a directory": _directory, "mode 000": _mode_000}


@pytest.mark.parametrize("damage", list(DAMAGE))
def test_damaged_sweep_record_is_reported_once_and_recomputed(damage, small_axis, tmp_path):
    grid = {"rate": [0.3 * MDEG]}
    fresh = sw.sweep(small_axis, grid=grid, executor=CountingExecutor(), cache_dir=tmp_path, **RUN)
    (record,) = tmp_path.iterdir()
    DAMAGE[damage](record)
    readable_anyway = damage == "mode 000" and os.geteuid() == 0  # root reads mode 000
    redo = CountingExecutor()
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        again = sw.sweep(small_axis, grid=grid, executor=redo, cache_dir=tmp_path, **RUN)
    notes = [w for w in caught if issubclass(w.category, sw.CacheRecordWarning)]
    # the number is the freshly computed one, bit for bit, whatever the damage
    assert again.rows == fresh.rows
    if readable_anyway:  # then the record is intact and rightly used
        assert redo.cases == 0 and not notes
        return
    assert redo.cases == 1
    assert notes and all(record.name in str(w.message) for w in notes)
    not_used = [w for w in notes if "not used" in str(w.message)]
    assert len(not_used) == 1  # reported once
    if damage != "a directory":  # the record was replaced by a good one: no report next
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            third = CountingExecutor()
            sw.sweep(small_axis, grid=grid, executor=third, cache_dir=tmp_path, **RUN)
        assert third.cases == 0
        assert not [w for w in caught if issubclass(w.category, sw.CacheRecordWarning)]


def test_cache_record_checks_each_field(tmp_path):
    settings = cases.run_settings(duration=2.0, dt=1e-3, window=(1.0, 2.0), ramp=0.0)
    case = cases.complete_case({}, nominal={"mu": 0.0015, "a": 1.25, "vc": 0.67 * MDEG},
                               settings=settings)
    key = sw.case_key(case, fingerprint="model")
    stats = {k: 0.25 for k in sw.STATISTICS}
    path = tmp_path / "r.json"
    sw.atomic_write(path, sw.cache_record(key, case=case, stats=stats))
    assert sw.read_cache_record(path, key=key, case=case) == (stats, None)
    assert sw.read_cache_record(path, key="other", case=case)[1] == "holds another key"
    for field, value, words in (("stuck_fraction", 1.5, "out of range"),
                                ("max_el", -1.0, "out of range"),
                                ("pp_xel", True, "not a finite number")):
        rec = json.loads(sw.cache_record(key, case=case, stats=stats))
        rec["stats"][field] = value
        rec["hmac"] = records.payload_digest(key, case=case, stats=rec["stats"])
        path.write_text(json.dumps(rec))
        got, reason = sw.read_cache_record(path, key=key, case=case)
        assert got is None and words in reason
    rec["schema"] = "something else"
    path.write_text(json.dumps(rec))
    assert "schema" in sw.read_cache_record(path, key=key, case=case)[1]


def test_garbage_in_the_report_cache_is_recomputed(tmp_path):
    from reports.cache import Cache, CacheEntryWarning

    calls = []

    def compute():
        calls.append(1)
        return {"pp": 1.25}

    c = Cache(tmp_path)
    assert c.get("run", (1,), compute) == {"pp": 1.25}
    (entry,) = tmp_path.glob("*.entry")
    for damage in (_garbage, _null, _scaled_pickle, _directory):
        damage(entry)
        with pytest.warns(CacheEntryWarning, match=entry.name):
            assert Cache(tmp_path).get("run", (1,), compute) == {"pp": 1.25}
    assert len(calls) == 5  # the first build, then once after each damage


def _scaled_pickle(path: Path):
    """Flip one byte of the payload (keeping the header): the HMAC catches it."""
    blob = bytearray(path.read_bytes())
    blob[-3] ^= 0x01
    path.write_bytes(bytes(blob))


# --------------------------------------------------------------------------- models


def test_unstable_loop_is_refused_unless_asked_for(tmp_path, capsys):
    # a 50 Hz position loop on the GBT-like axis with compliant drives (the built-in
    # model's stiff drives keep it stable)
    unstable = gbt_soft_drive(position_bandwidth=50.0)
    with pytest.raises(ParameterError, match=r"unstable: eigenvalue 9\.19\d+\+30\.5\d+j") as e:
        unstable.track(0.3 * MDEG, duration=1.0)
    assert e.value.parameter == "plant" and "allow_unstable=True" in str(e.value)
    with pytest.raises(DivergenceError, match=r"t = \d"):
        unstable.track(0.3 * MDEG, duration=40.0, allow_unstable=True)
    # the command line: bad input (the file's loop), one line, status 2, no number printed
    path = _axis_file(tmp_path, position_bandwidth="3 Hz")  # unstable on the built-in base
    status, out, err = run_main(["simulate", "--config", str(path), "--duration", "2s",
                                 "--window", "1s", "2s"], capsys)
    assert status == 2 and out == "" and err.count("\n") == 1 and "unstable" in err


def test_step_that_cannot_resolve_the_fastest_mode_is_refused():
    plant = two_mass()
    rho = float(np.abs(np.linalg.eigvals(plant.A)).max())
    dt_max = 2 * math.pi / (4 * rho)
    law = Karnopp(1.0, 1.2, 1e-4)
    simulate(plant, law, 1.0, dt=0.9 * dt_max, inputs={"rate": 0.01})  # passes
    with pytest.raises(ParameterError, match=f"dt <= {dt_max:.4g} s") as e:
        simulate(plant, law, 1.0, dt=1.1 * dt_max, inputs={"rate": 0.01})
    assert e.value.parameter == "dt" and f"{rho:.6g} rad/s" in str(e.value)
    # the GBT-like model: 0.5 s misplaces the stick-slip (1.4 mdeg at 1 ms; see check_loop)
    with pytest.raises(ParameterError, match="fastest mode"):
        gbt().track(0.3 * MDEG, duration=40.0, dt=0.5)


def test_chattering_stuck_flag_is_refused():
    """A step as long as the stick and slip phases: a spring-held mass pushed by 1.5 Ts
    on every other step sticks and breaks away at every step."""
    P = ct.ss([[0.0, 1.0], [-1.0, -0.2]], [[0.0, 0.0], [1.0, 1.0]], [[0.0, 1.0]], 0.0,
              inputs=["friction", "push"], outputs=["velocity"])
    dt = 0.1
    push = 1.5 * (np.arange(201) % 2)  # on for one step, off for the next
    with pytest.raises(ParameterError, match="does not resolve the friction's stick events"):
        simulate(P, Karnopp(1.0, 1.0, 1e-6), 20.0, dt=dt, inputs={"push": push})
    res = simulate(P, Karnopp(1.0, 1.0, 1e-6), 20.0, dt=dt, inputs={"push": push},
                   check_step=False)
    assert np.count_nonzero(np.diff(res.stuck.astype(int))) > 0.75 * (res.stuck.size - 1)


def test_non_finite_model_and_bad_path_are_refused():
    # a value beyond what float64 can carry through the model's products is refused
    # where it is read, naming it (before, it was caught as a non-finite model)
    with pytest.raises(ParameterError, match="outside the magnitudes the numerics hold") as e:
        gbt(rate_bandwidth=1e300)
    assert e.value.parameter == "rate_bandwidth"
    with pytest.raises(TypeError, match="path must be a file path") as e:
        from_toml(None)
    assert e.value.parameter == "path"


def test_divergence_of_a_stable_loop_blames_the_inputs(small_axis):
    with pytest.raises(DivergenceError, match="linear loop is stable.*largest input"):
        small_axis.track(1e40, duration=1.0)


def test_unstable_loop_is_refused_for_the_other_friction_laws_too():
    from toolkit.friction.laws import Stribeck

    P = ct.ss([[0.5, 0.0], [0.0, -1.0]], [[0.0, 1.0], [1.0, 0.0]], [[0.0, 1.0]], 0.0,
              inputs=["friction", "push"], outputs=["velocity"])
    law = Stribeck(Tc=1.0, Ts=1.2, vs=0.01)
    with pytest.raises(ParameterError, match=r"unstable: eigenvalue 0\.5\+0j"):
        simulate(P, law, 1.0, dt=1e-3, inputs={"push": 0.1})


# --------------------------------------------------------------------------- CLI


CLI_BAD = {
    "rate 1e30 deg/s": (["simulate", "--rate", "1e30deg/s"], ["--rate", "1000deg/s"]),
    "amplitude 1e300 deg/s": (["simulate", "--amplitude", "1e300deg/s"], ["--amplitude"]),
    "select at 1e30 deg/s": (["select", "--rate", "1e30deg/s"], ["--rate"]),
    "limit cycle at 1e30 deg/s": (["limit-cycle", "--rate", "1e30deg/s"], ["--rate"]),
    "negative window start": (["simulate", "--window", "-1s", "40s"], ["--window", ">= 0"]),
    "step longer than the run": (["simulate", "--dt", "100s"], ["--dt", "--duration"]),
    "sweep vc too large": (["sweep", "--vc", "1e9deg/s"], ["--vc"]),
}


@pytest.mark.parametrize("case", list(CLI_BAD))
def test_issue_inputs_give_one_line_and_status_2(case, capsys, monkeypatch):
    argv, names = CLI_BAD[case]
    monkeypatch.setattr(loading, "load_model", _no_model)
    status, out, err = run_main(argv, capsys)
    assert_usage_error(status, out, err, *names)


def _no_model(args):
    raise AssertionError("the model was loaded before the input was checked")


def test_step_too_long_for_the_model_names_dt(capsys):
    status, out, err = run_main(["simulate", "--dt", "1s"], capsys)
    assert_usage_error(status, out, err, "--dt", "fastest mode", "0.003344 s")


def test_a_bug_is_a_program_failure_not_bad_input(capsys, monkeypatch):
    def broken(args):
        raise ValueError("math domain error")  # a ValueError that no input check raised

    monkeypatch.setattr(loading, "load_model", _no_model)
    parser = cli.build_parser
    monkeypatch.setattr(cli, "build_parser",
                        lambda **kw: _with_func(parser(**kw), "select", broken))
    status, out, err = run_main(["select"], capsys)
    assert status == 1 and out == ""
    assert err.count("\n") == 1 and "internal error: ValueError: math domain error" in err
    assert "--traceback" in err
    with pytest.raises(ValueError, match="math domain error"):
        cli.main(["--traceback", "select"])


def _with_func(parser, name, func):
    parser._subparsers._group_actions[0].choices[name].set_defaults(func=func)
    return parser


def test_lost_dask_cluster_is_one_line_and_status_1(capsys, monkeypatch):
    from concurrent.futures import CancelledError

    def cancelled(args):
        raise CancelledError()

    parser = cli.build_parser
    monkeypatch.setattr(cli, "build_parser",
                        lambda **kw: _with_func(parser(**kw), "select", cancelled))
    status, out, err = run_main(["select"], capsys)
    assert status == 1 and out == "" and err.count("\n") == 1
    assert "dask cluster went away" in err and "internal error" not in err


def test_parameter_error_maps_to_its_option_by_name(capsys, monkeypatch):
    def reject(args):
        raise ParameterError("samples_per_period", "no words here name the option")

    parser = cli.build_parser
    monkeypatch.setattr(cli, "build_parser",
                        lambda **kw: _with_func(parser(**kw), "select", reject))
    status, out, err = run_main(["select"], capsys)
    assert_usage_error(status, out, err, "--samples-per-period", "no words here")


def test_warnings_stay_off_stderr_unless_verbose(capsys, monkeypatch):
    def noisy(args):
        warnings.warn("overflow encountered in multiply", RuntimeWarning, stacklevel=1)
        warnings.warn(sw.CacheRecordWarning("cache record 'x.json' not used: null"),
                      stacklevel=1)
        return 0

    parser = cli.build_parser
    monkeypatch.setattr(cli, "build_parser",
                        lambda **kw: _with_func(parser(**kw), "select", noisy))
    status, _, err = run_main(["select"], capsys)
    assert status == 0 and err.splitlines() == [
        "dither select: warning: cache record 'x.json' not used: null"]
    status, _, err = run_main(["--verbose", "select"], capsys)
    assert status == 0 and "overflow encountered" in err


def test_sweep_cli_reports_a_damaged_record_and_prints_the_right_number(tmp_path, capsys):
    cache = tmp_path / "cache"
    argv = ["sweep", "--rate", "0.3mdeg/s", "--duration", "2s", "--window", "1s", "2s",
            "--workers", "1", "--no-progress", "--cache", str(cache), "--json"]
    status, out, _ = run_main(argv, capsys)
    assert status == 0
    first = json.loads(out)["rows"]
    (record,) = cache.iterdir()
    _scaled_stat(record)
    status, out, err = run_main(argv, capsys)
    assert status == 0 and json.loads(out)["rows"] == first
    assert err.count("\n") == 1 and record.name in err and "checksum" in err


def test_dither_amplitude_far_beyond_the_loop_is_not_blamed_on_stability(small_axis):
    from toolkit.friction.dither import Dither

    with pytest.raises(DivergenceError, match="linear loop is stable"):
        small_axis.track(0.3 * MDEG, dither=Dither(1e40 * DEG, 30.0), duration=1.0)


# --------------------------------------------------------------------------- resources


RESOURCE_CASES = {
    "monte carlo of 1e12 cases": (["sweep", "--monte-carlo", "1000000000000", "--amplitude",
                                   "0.18deg/s"], ["--monte-carlo", "2e+12", "--max-cases"]),
    "grid of 1e8 amplitudes": (["sweep", "--amplitude", "0:0.3:100000000deg/s"],
                               ["1e+08", "--max-cases"]),
    "grid of 1e8 amplitudes, cases allowed": (
        ["sweep", "--amplitude", "0:0.3:100000000deg/s", "--max-cases", "1000000000"],
        ["191 GiB", "--max-memory"]),
    "sweep of 1e9 s": (["sweep", "--rate", "0.3mdeg/s", "--duration", "1e9s", "--window",
                        "0s", "1s"], ["--duration", "1e+12 steps per case"]),
    "simulate of 1e9 s": (["simulate", "--duration", "1e9s", "--window", "0s", "1s"],
                          ["--duration", "88.2 TiB"]),
    "simulate at 1 ns": (["simulate", "--dt", "1e-9s"], ["dt=1e-09", "3.53 TiB"]),
    "simulate over a given memory": (["simulate", "--dt", "1e-4s", "--max-memory", "1MB"],
                                     ["37 MiB", "977 KiB"]),
}


@pytest.mark.parametrize("case", list(RESOURCE_CASES))
def test_resource_limits_refuse_with_the_figure_before_work(case, capsys):
    """Refused at once: each of these ran for minutes into MemoryError before. The
    figures are the estimates of toolkit.core.resources for the GBT-like model (16 states,
    7 outputs, 2 exogenous inputs: 97 bytes a step; 2 KiB a sweep case)."""
    import time

    argv, names = RESOURCE_CASES[case]
    t0 = time.monotonic()
    status, out, err = run_main([*argv, "--no-progress"] if argv[0] == "sweep" else argv,
                                capsys)
    assert_usage_error(status, out, err, *names)
    assert time.monotonic() - t0 < 30.0  # a model load, no simulation


def test_sweep_api_refuses_too_many_cases_before_building_them(small_axis):
    from toolkit.core.resources import ResourceLimitError

    huge = {"amplitude": range(10**6), "rate": range(10**6)}  # 1e12, never materialised
    with pytest.raises(ResourceLimitError, match="1e\\+12 simulation runs") as e:
        sw.sweep(small_axis, grid=huge, **RUN)
    assert e.value.parameter == "grid"
    with pytest.raises(ResourceLimitError, match="n=60 cases has 120"):
        sw.robustness(small_axis, design_or_dither=_Dither(), n=60, max_cases=100, **RUN)


class _Dither:
    amplitude, frequency, waveform, ramp, seed = 0.18 * DEG, 30.0, "sine", 0.0, 0


@pytest.mark.slow
def test_dask_sweep_without_workers_fails_within_its_timeout(small_axis, tmp_path):
    import time

    distributed = pytest.importorskip("dask.distributed")
    with distributed.LocalCluster(n_workers=0, processes=True, host="127.0.0.1",
                                  dashboard_address=":0",
                                  local_directory=str(tmp_path)) as cluster, \
            distributed.Client(cluster) as client:
        t0 = time.monotonic()
        with pytest.raises(sw.NoWorkerError, match="no live worker for 2 s"):
            sw.sweep(small_axis, grid={"rate": [0.3 * MDEG]}, executor=client, worker_timeout=2.0,
                     progress=False, **RUN)
        assert time.monotonic() - t0 < 10.0


# --------------------------------------------------------------------------- orphans


def _children(pid: int) -> list[int]:
    try:
        text = Path(f"/proc/{pid}/task/{pid}/children").read_text()
    except OSError:
        return []
    return [int(c) for c in text.split()]


def _alive(pid: int) -> bool:
    try:
        state = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[0]
    except (OSError, IndexError):
        return False
    return state not in ("Z", "X")  # a zombie has exited: only its exit status is left


@pytest.mark.slow
@pytest.mark.skipif(not Path("/proc/self/task").is_dir(), reason="needs Linux /proc")
def test_kill_9_of_a_sweep_leaves_no_worker(tmp_path):
    import signal
    import subprocess
    import sys
    import time

    env = {**os.environ, "PYTHONPATH": str(Path(cli.__file__).parents[1])}
    proc = subprocess.Popen(
        [sys.executable, "-m", "toolkit", "sweep", "--amplitude", "0:0.18:200deg/s",
         "--duration", "400s", "--window", "395s", "400s", "--workers", "2",
         "--no-progress"], cwd=tmp_path, env=env, stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL)
    try:
        deadline = time.monotonic() + 60.0
        workers: list[int] = []
        while time.monotonic() < deadline and len(workers) < 2:
            time.sleep(0.2)
            workers = [c for c in _children(proc.pid) if _alive(c)]
            assert proc.poll() is None, "the sweep ended before its workers were seen"
        assert len(workers) == 2
        os.kill(proc.pid, signal.SIGKILL)
        proc.wait(timeout=10)
        deadline = time.monotonic() + 10.0
        while time.monotonic() < deadline and any(_alive(w) for w in workers):
            time.sleep(0.1)
        assert not [w for w in workers if _alive(w)], "workers outlived the killed sweep"
    finally:
        if proc.poll() is None:
            proc.kill()


# --------------------------------------------------------------------------- fuzz
#
# Every generated input ends in exit 0 with finite numbers, or exit 2 with one line on
# stderr, or (the API) a ValueError / TypeError with a one-line message: never a
# traceback, a hang or a non-finite number. Runs are kept short (at most 2 s of
# simulated time at a step of at least 0.5 ms) so that some 600 cases take about a
# minute; the values include NaN, inf, 1e300, negative and zero, and wrong units.

from hypothesis import HealthCheck, event, given, settings  # noqa: E402
from hypothesis import strategies as st  # noqa: E402

FUZZ = settings(max_examples=300, deadline=None, derandomize=True, database=None,
                suppress_health_check=[HealthCheck.function_scoped_fixture,
                                       HealthCheck.too_slow])

_NUMBERS = st.sampled_from(["0", "-1", "1e300", "-1e300", "1e-300", "nan", "inf", "-inf",
                            "0.3", "0.18", "30", "1e30", "2", "-0.3", "abc", "", "1e400",
                            "0x10", "1_000"])
_UNITS = st.sampled_from(["mdeg/s", "deg/s", "Hz", "s", "ms", "mdeg", "arcsec", "", "kg",
                          "furlong", " deg/s", "rad/s", "deg/min", "%"])
_QUANTITY = st.builds(lambda n, u: n + u, _NUMBERS, _UNITS)
_GOOD_RATE = st.sampled_from(["0.3mdeg/s", "0.1mdeg/s", "1mdeg/s", "0.06mdeg/s"])
_GOOD_AMPLITUDE = st.sampled_from(["0deg/s", "0.18deg/s", "0.05deg/s"])
_GOOD_FREQUENCY = st.sampled_from(["30Hz", "20Hz", "60Hz"])
_DURATION = st.sampled_from(["1s", "2s", "0.5s", "0s", "-1s", "1e9s", "nans", "2Hz"])
_DT = st.sampled_from(["1ms", "2ms", "0.5ms", "1e-9s", "100s", "0s", "20ms", "1mdeg"])
_WINDOW = st.sampled_from([["0s", "1s"], ["0.5s", "1s"], ["1s", "2s"], ["-1s", "1s"],
                           ["1s", "0.5s"], ["35s", "40s"], ["0s", "infs"]])


_GOOD_RUN = st.sampled_from([["--duration", "1s", "--dt", "1ms", "--window", "0.5s", "1s"],
                             ["--duration", "2s", "--dt", "2ms", "--window", "1s", "2s"],
                             ["--duration", "0.5s", "--dt", "0.5ms", "--window", "0s",
                              "0.5s"]])


def _opt(name, good, bad=_QUANTITY):
    """An option with a good value mostly, any value sometimes, or left out."""
    return st.one_of(st.just([]), st.builds(lambda v: [name, v], good),
                     st.builds(lambda v: [name, v], bad))


def _run_options(draw):
    """Good run settings half of the time (so that runs happen), any the other half."""
    if draw(st.booleans()):
        return draw(_GOOD_RUN)
    return ["--duration", draw(_DURATION), "--dt", draw(_DT), "--window", *draw(_WINDOW)]


@st.composite
def _simulate_argv(draw):
    argv = ["simulate", "--json"]
    good = draw(st.booleans())
    argv += draw(_opt("--rate", _GOOD_RATE, _GOOD_RATE if good else _QUANTITY))
    argv += draw(_opt("--amplitude", _GOOD_AMPLITUDE, _GOOD_AMPLITUDE if good else _QUANTITY))
    argv += draw(_opt("--frequency", _GOOD_FREQUENCY, _GOOD_FREQUENCY if good else _QUANTITY))
    argv += draw(st.sampled_from([[], ["--waveform", "square"], ["--waveform", "saw"],
                                  ["--start", "steady"], ["--ramp", "0.5s"], ["--seed", "-2"],
                                  ["--waveform", "gaussian", "--seed", "3"]]))
    argv += _run_options(draw)
    return argv


@st.composite
def _limit_cycle_argv(draw):
    argv = ["limit-cycle", "--json"]
    argv += draw(_opt("--rate", _GOOD_RATE))
    argv += draw(st.sampled_from([[], ["--method", "exact"], ["--method", "df"],
                                  ["--method", "fourier"]]))
    return argv


@st.composite
def _sweep_argv(draw):
    argv = ["sweep", "--json", "--workers", "1", "--no-progress"]
    if draw(st.booleans()):
        argv += ["--monte-carlo", draw(st.sampled_from(["1", "2", "0", "-3", "1e12", "x"]))]
        argv += draw(_opt("--amplitude", _GOOD_AMPLITUDE))
        argv += draw(st.sampled_from([[], ["--mu-range", "0.0012,0.002"],
                                      ["--mu-range", "0.002,0.0012"], ["--a-range", "0.5,2"],
                                      ["--rate-range", "0.1,0.3mdeg/s"]]))
    else:
        argv += draw(st.sampled_from([["--rate", "0.3mdeg/s"], ["--amplitude", "0,0.18deg/s"],
                                      ["--mu", "0.0012,0.002"], ["--a", "1.2"],
                                      ["--amplitude", "0:0.3:1e9deg/s"], ["--vc", "nanmdeg/s"],
                                      ["--rate", "0.3mdeg/s", "--mu", "-1"], []]))
    argv += _run_options(draw)
    return argv


def _finite_json(value, where="output") -> None:
    """Every number of a JSON document finite (the CLI writes NaN as null, inf as text)."""
    if isinstance(value, dict):
        for k, v in value.items():
            _finite_json(v, f"{where}.{k}")
    elif isinstance(value, list):
        for i, v in enumerate(value):
            _finite_json(v, f"{where}[{i}]")
    elif isinstance(value, float):
        assert math.isfinite(value), where
    elif isinstance(value, str):
        assert value not in ("inf", "-inf", "nan"), where


# statistics a successful run must report as numbers (None is how NaN would show up)
_MUST_BE_NUMBERS = ("max_el", "max_xel", "pp_el", "pp_xel", "stuck_fraction",
                    "max_stuck_time")


def _check_outcome(argv, status, out, err):
    assert "Traceback" not in err, (argv, err)
    assert status in (0, 2), (argv, status, err)
    if status == 2:
        assert err.count("\n") == 1 and out == "", (argv, err, out)
        return
    data = json.loads(out)
    _finite_json(data)
    rows = data.get("rows", [data]) if argv[0] in ("simulate", "sweep") else []
    for row in rows:
        for k in _MUST_BE_NUMBERS:
            if k in row:
                assert isinstance(row[k], float | int), (argv, k, row[k])


@pytest.mark.slow
@FUZZ
@given(argv=st.one_of(_simulate_argv(), _simulate_argv(), _limit_cycle_argv(),
                      _sweep_argv()))
def test_fuzz_command_line(argv, capsys):
    status, out, err = run_main(argv, capsys)
    event(f"{argv[0]} exit {status}")
    _check_outcome(argv, status, out, err)


_PARAM_NAMES = ["moving_mass", "track_radius", "wheel_radius", "mu", "a", "vc",
                "rate_bandwidth", "position_bandwidth", "gear_stiffness", "wheels",
                "mode_frequency", "mode_damping", "elevation", "sample_rate", "no_such"]
_TOML_VALUES = st.one_of(
    st.sampled_from(['"2.7e6 kg"', '"19.8 m"', '"0.67 mdeg/s"', '"1 Hz"', '"2 rad/s"',
                     '"50 Hz"', '"1e300 Hz"', '"-3 m"', '"nan kg"', '"0.3 furlong"', "0",
                     "-1", "1e300", "nan", "inf", "true", '"x"', "[1.0, 2.0]", "[]",
                     '{ value = "20 m", provenance = "measured" }',
                     '{ value = 1, provenance = "guessed" }', '{ unit = "m" }',
                     '"0.0018"', "0.0018", "1.25", "16", "16.5", '"30 deg"']),
    st.floats(allow_nan=True, allow_infinity=True).map(
        lambda x: repr(x) if math.isfinite(x) else ("nan" if x != x else
                                                     ("inf" if x > 0 else "-inf"))))
_HEADS = st.sampled_from(['name = "fuzz axis"\nbase = "gbt"\n', 'base = "gbt"\n',
                          'name = "fuzz axis"\n', 'name = 3\nbase = "gbt"\n',
                          'name = "fuzz axis"\nbase = "nosuch.toml"\n',
                          'name = "fuzz axis"\nbase = "gbt"\nextra = 1\n', "", "[[[",
                          'name = "a"\nbase = "gbt"\n[parameters]\n[parameters]\n'])


_GOOD_TOML = st.sampled_from([("track_radius", '"19.8 m"'), ("moving_mass", '"2.7e6 kg"'),
                              ("mu", "0.0018"), ("a", "1.3"), ("vc", '"0.5 mdeg/s"'),
                              ("wheels", "8"), ("sample_rate", '"200 Hz"'),
                              ("position_bandwidth", '"0.3 Hz"'),
                              ("gear_stiffness", '"8e4 kN m/rad"'),
                              ("track_radius", '{ value = "20 m", provenance = "measured" }')])
_BODY = st.one_of(st.lists(st.tuples(st.sampled_from(_PARAM_NAMES), _TOML_VALUES), max_size=4),
                  st.lists(_GOOD_TOML, max_size=4))


@FUZZ
@given(head=st.one_of(_HEADS, st.just('name = "fuzz axis"\nbase = "gbt"\n')), body=_BODY)
def test_fuzz_toml_loader(head, body, tmp_path_factory):
    path = tmp_path_factory.mktemp("toml") / "axis.toml"
    lines = [f"{k} = {v}" for k, v in dict(body).items()]
    path.write_text(head + "[parameters]\n" + "\n".join(lines) + "\n")
    try:
        model = from_toml(path)
    except (ValueError, TypeError) as exc:  # a refusal: one line naming the problem
        text = " ".join(str(exc).split())
        assert text and "Traceback" not in text
        event("refused")
        return
    event("loaded")
    for m in (model.plant.A, model.plant.B, model.plant.C, model.plant.D):
        assert np.all(np.isfinite(np.asarray(m, dtype=float)))
    assert all(math.isfinite(g) for g in model.gains.values())


@pytest.mark.slow
def test_killed_scheduler_is_one_line_and_status_1(tmp_path):
    """The scheduler goes away mid-sweep: one line (no distributed logs), status 1."""
    import subprocess
    import sys
    import time

    distributed = pytest.importorskip("dask.distributed")
    cluster = distributed.LocalCluster(n_workers=1, threads_per_worker=1, processes=True,
                                       host="127.0.0.1", dashboard_address=":0",
                                       local_directory=str(tmp_path))
    env = {**os.environ, "PYTHONPATH": str(Path(cli.__file__).parents[1])}
    proc = subprocess.Popen(
        [sys.executable, "-m", "toolkit", "sweep", "--amplitude", "0:0.18:40deg/s",
         "--duration", "200s", "--window", "195s", "200s", "--scheduler",
         cluster.scheduler_address, "--no-progress"], cwd=tmp_path, env=env,
        stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        deadline = time.monotonic() + 60.0
        while time.monotonic() < deadline and not cluster.scheduler.tasks:
            time.sleep(0.2)
        assert cluster.scheduler.tasks, "the sweep never reached the scheduler"
    finally:
        cluster.close()
    try:
        out, err = proc.communicate(timeout=90)
    finally:
        if proc.poll() is None:
            proc.kill()
    assert proc.returncode == 1, err
    assert err.count("\n") == 1 and "Traceback" not in err and "internal error" not in err
    assert "dask" in err


# ------------------------------------------------------- input checks raise ParameterError


def _write(tmp_path: Path, text: str | bytes) -> Path:
    path = tmp_path / "bad.toml"
    if isinstance(text, bytes):
        path.write_bytes(text)
    else:
        path.write_text(text)
    return path


def _bad_inputs():
    """Bad input to each module's public functions -> the ``.parameter`` it must name."""
    from toolkit.core import units
    from toolkit.friction.laws import Stribeck, as_karnopp
    from toolkit.models import examples
    from toolkit.simulation.simulate_laws import simulate_law_batch

    head = 'name = "test axis"\nbase = "gbt"\n[parameters]\n'
    return {
        "axis file: wrong dimension": (
            lambda t: from_toml(_write(t, head + 'track_radius = "19.8 kg"\n')),
            "track_radius"),
        "axis file: unknown parameter": (
            lambda t: from_toml(_write(t, head + 'track_radus = "19.8 m"\n')), "track_radus"),
        "axis file: wrong coordinate": (
            lambda t: from_toml(_write(t, head + 'track_radius = { value = "19.8 m", '
                                       'coordinate = "motor" }\n')),
            "track_radius.coordinate"),
        "axis file: not UTF-8": (lambda t: from_toml(_write(t, b"\xff\xfe\x00garbage")), "path"),
        "axis file: missing base": (
            lambda t: from_toml(_write(t, 'name = "x"\nbase = "nosuch.toml"\n')), "base"),
        "axis file: per-mode list where one value goes": (
            lambda t: from_toml(_write(t, head + 'moving_mass = [1.0, 2.0]\n')),
            "moving_mass"),
        "gbt(): unknown override": (lambda t: gbt(nosuch=1.0), "nosuch"),
        "gbt(): stiction below Coulomb": (lambda t: gbt(a=0.5), "a"),
        "units: unknown unit": (
            lambda t: units.parse_quantity("3 furlong/s", "rate", name="rate"), "rate"),
        "laws: not a law": (lambda t: as_karnopp(3.0), "law"),
        "laws: from_karnopp of a number": (lambda t: Stribeck.from_karnopp(3.0, 1e-4), "law"),
        "simulate_laws: no workers": (
            lambda t: simulate_law_batch(two_mass(), [{}], 1.0, dt=1e-3, workers=0), "workers"),
        "examples: odd state count": (lambda t: examples.gbt_with_modes(n_states=17), "n_states"),
    }


@pytest.mark.parametrize("case", list(_bad_inputs()))
def test_input_checks_raise_parameter_error_naming_the_parameter(case, tmp_path):
    call, parameter = _bad_inputs()[case]
    with pytest.raises(ParameterError) as info:
        call(tmp_path)
    assert info.value.parameter == parameter, str(info.value)


def test_bad_axis_file_is_status_2_naming_file_and_key(tmp_path, capsys):
    # the 70-m axis of tests/example_axes.py with one key of the wrong dimension
    from example_axes import AXIS_70M

    path = tmp_path / "axis70.toml"
    path.write_text(AXIS_70M.replace('value = "19.8 m"', 'value = "3 kg"'))
    status, out, err = run_main(["select", "--config", str(path)], capsys)
    assert_usage_error(status, out, err, "--config", "axis70.toml", "track_radius", "kg")


def test_a_value_error_inside_the_loader_is_a_program_failure(tmp_path, capsys,
                                                              monkeypatch):
    # a ValueError that no input check raised (a bug in the loader) is status 1, not
    # blamed on the file
    from toolkit.models import axisfile

    def broken(path, **kw):
        raise ValueError("could not broadcast input array from shape (3,) into shape (2,)")

    monkeypatch.setattr(axisfile, "load", broken)
    path = _axis_file(tmp_path, track_radius="19.8 m")
    status, out, err = run_main(["select", "--config", str(path)], capsys)
    assert status == 1 and out == "" and err.count("\n") == 1
    assert "internal error: ValueError: could not broadcast" in err


# ------------------------------------------- extreme finite floats at the API entry points

#: any finite double, with the edges drawn often: zero, subnormals, the smallest normal,
#: 1e+-15 to 1e+-18 (where the limit-cycle predictor used to divide by zero), the largest
_EDGES = [0.0, -0.0, 5e-324, 2.2250738585072014e-308, 1e-300, 1e-18, 1e-15, 1e15, 1e16,
          1e17, 1e18, 1e300, 1.7976931348623157e308, -1e18, -1.7976931348623157e308]
_EXTREME = st.one_of(st.floats(allow_nan=False, allow_infinity=False),
                     st.sampled_from(_EDGES), st.sampled_from(_EDGES).map(lambda x: x * 0.7))
_SENSIBLE = st.floats(1e-7, 1e2)  # so that some of the runs and predictions happen
_ANY = st.one_of(_EXTREME, _SENSIBLE)
API_FUZZ = settings(max_examples=200, deadline=None, derandomize=True, database=None,
                    suppress_health_check=[HealthCheck.function_scoped_fixture,
                                           HealthCheck.too_slow])


def _api_outcome(call):
    """Run ``call`` with every warning an error: it returns a result, or raises a
    ParameterError (bad input) or a DivergenceError (a run that left the state bound,
    naming the time and the largest input). Anything else fails the test."""
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        warnings.simplefilter("ignore", DeprecationWarning)  # third-party import noise
        try:
            return call()
        except (ParameterError, DivergenceError):
            return None


def _law(tc, ratio):
    return _api_outcome(lambda: Karnopp(tc, tc * ratio, 1e-7))


@API_FUZZ
@given(tc=_ANY, ratio=st.floats(1.0, 3.0), rate=_ANY, method=st.sampled_from(["exact", "df"]))
def test_fuzz_predict_limit_cycle_extreme_floats(tc, ratio, rate, method):
    from toolkit.analysis.limitcycle import predict_limit_cycle

    law = _law(tc, ratio)
    lc = law and _api_outcome(lambda: predict_limit_cycle(two_mass(), law, rate=rate,
                                                          method=method))
    event(f"{method}: {'refused' if lc is None else 'cycle' if lc.exists else 'no cycle'}")
    if lc is None:
        return
    assert not math.isinf(lc.sliding_velocity)  # nan: no steady sliding
    if lc.exists:  # the numbers of a cycle: finite and positive
        numbers = [lc.period, lc.frequency, lc.amplitude, *lc.peak_to_peak.values()]
        assert all(math.isfinite(x) and x >= 0 for x in numbers), (tc, rate, numbers)


@pytest.mark.slow
@API_FUZZ
@given(rate=_ANY, budget=st.one_of(st.none(), _ANY), margin=st.one_of(st.none(), _ANY),
       frequency=st.one_of(st.none(), _ANY), samples=st.one_of(st.none(), _ANY))
def test_fuzz_select_dither_extreme_floats(rate, budget, margin, frequency, samples,
                                           small_axis):
    from toolkit.design.selection import select_dither

    kw = {k: v for k, v in (("budget", budget), ("margin", margin),
                            ("samples_per_period", samples)) if v is not None}
    if frequency is not None:
        kw["frequencies"] = [frequency]
    d = _api_outcome(lambda: select_dither(small_axis, rate=rate, **kw))
    event("refused" if d is None else "feasible" if d.feasible else "infeasible")
    if d is not None and d.feasible:
        numbers = [d.amplitude, d.frequency, d.predicted_cross_elevation_error]
        assert all(math.isfinite(x) for x in numbers), (rate, kw, numbers)


@API_FUZZ
@given(duration=st.one_of(_EXTREME, st.floats(0.01, 0.5)),
       dt=st.one_of(st.none(), _EXTREME, st.floats(1e-4, 1e-2)), rate=_ANY, tc=_ANY)
def test_fuzz_simulate_extreme_floats(duration, dt, rate, tc):
    law = _law(tc, 1.2)
    res = law and _api_outcome(lambda: simulate(two_mass(), law, duration, dt=dt,
                                                inputs={"rate": rate}, max_memory=2**27))
    event("refused" if res is None else "ran")
    if res is not None:
        for name, y in res.outputs.items():
            assert np.all(np.isfinite(y)), (name, duration, dt, rate, tc)
        assert np.all(np.isfinite(res.friction))


@pytest.mark.parametrize("method", ["exact", "df"])
def test_rates_that_swamp_the_friction_are_refused_not_divided_by_zero(method, small_axis):
    from toolkit.analysis.limitcycle import predict_limit_cycle
    from toolkit.design.selection import select_dither

    plant, law = small_axis.plant, small_axis.friction
    for rate in (1e15, 1e16, 1e17, 1e18):  # deg/s: the predictor divided by zero here
        with pytest.raises(ParameterError, match="lost in rounding") as info:
            predict_limit_cycle(plant, law, rate=rate * DEG, method=method)
        assert info.value.parameter == "inputs['rate']"
        limit = float(str(info.value).rsplit("<= ", 1)[1])
        assert 1.0 < limit < rate * DEG  # rad/s: far above any slew rate, below the input
    # 1000 deg/s, the command line's cap, is decided: the axis slides steadily
    lc = predict_limit_cycle(plant, law, rate=1000 * DEG, method=method)
    assert not lc.exists and math.isfinite(lc.sliding_velocity)
    with pytest.raises(ParameterError) as info:
        select_dither(small_axis, rate=1e18 * DEG)
    assert info.value.parameter == "rate"


# ------------------------------------------------------------------ messages and progress


class SlowExecutor(ThreadPoolExecutor):
    """One thread; each chunk of cases takes 2.5 s more (a slow case)."""

    def __init__(self):
        super().__init__(max_workers=1)

    def submit(self, fn, parcel, cases):
        import time

        def slow(parcel, cases):
            time.sleep(2.5)
            return fn(parcel, cases)

        return super().submit(slow, parcel, cases)


@pytest.mark.slow
def test_progress_of_one_slow_case_shows_while_it_runs(small_axis, capsys):
    # tqdm draws a bar only when a case finishes; the sweep redraws it every 0.5 s from
    # its first second on, so a single 2.5 s case shows "0/1" with its elapsed time
    # before it ends (not drawn at all without the redraws, the bar being cleared at the
    # end)
    sw.sweep(small_axis, grid={"rate": [0.3 * MDEG]}, executor=SlowExecutor(), progress=None,
             **RUN)
    err = capsys.readouterr().err
    assert "0/1" in err and "00:01" in err, err


def test_counts_take_their_plural(small_axis, capsys, tmp_path):
    from toolkit.core.units import counted

    assert [counted(n, "case") for n in (0, 1, 2)] == ["0 cases", "1 case", "2 cases"]
    out = tmp_path / "one.csv"
    status, text, err = run_main(["sweep", "--config", str(_axis_file(tmp_path, mu=0.0018)),
                                  "--rate", "0.3mdeg/s", "--duration", "2s", "--dt", "1ms",
                                  "--window", "1s", "2s", "--workers", "1", "--out",
                                  str(out)], capsys)
    assert status == 0, err
    assert "(1 case)" in text and "1 cases" not in text


# ------------------------------------------- memory of the analyses and of the report


def _axis70(tmp_path: Path) -> Path:
    from example_axes import AXIS_70M

    path = tmp_path / "axis70.toml"
    path.write_text(AXIS_70M)
    return path


def test_analysis_memory_is_checked_before_the_model_is_built(tmp_path, capsys,
                                                              monkeypatch):
    from toolkit.core.resources import analysis_memory
    from toolkit.models import telescope
    from toolkit.models.size import model_states

    path = _axis70(tmp_path)
    n = model_states(path)
    assert n == from_toml(path).plant.nstates
    exact, df = analysis_memory(n, samples=40000), analysis_memory(n)
    limit = f"{(exact + df) / 2:.0f}"  # bytes: enough for the DF, not for the exact orbit
    monkeypatch.setattr(telescope, "from_toml", _no_model)  # refused before it is built
    status, out, err = run_main(["limit-cycle", "--config", str(path), "--method", "exact",
                                 "--max-memory", limit], capsys)
    assert_usage_error(status, out, err, "--config", f"{n} states", "--max-memory",
                       "the max_memory given")
    status, out, err = run_main(["select", "--config", str(path), "--max-memory", "1MB"],
                                capsys)
    assert_usage_error(status, out, err, "--config", "the design", "--max-memory")
    monkeypatch.undo()
    status, out, err = run_main(["limit-cycle", "--config", str(path), "--method", "df",
                                 "--max-memory", limit], capsys)
    assert status == 0, err


def test_report_refuses_its_runs_before_any_simulation(tmp_path, capsys):
    # a limit above the analyses but below two runs of the document: refused after the
    # (linear) design, before the first simulation, with status 2 and no PDF
    from toolkit.core.resources import analysis_memory
    from toolkit.models.size import model_states

    path = _axis70(tmp_path)
    limit = 1.01 * analysis_memory(model_states(path), samples=40000)
    status, out, err = run_main(["report", "--config", str(path), "--quick", "--out",
                                 str(tmp_path / "out"), "--max-memory", f"{limit:.0f}"],
                                capsys)
    assert status == 2, (out, err)
    assert "--max-memory" in err and "runs at once" in err and err.count("\n") == 1
    assert "simulating" not in out
    assert not list((tmp_path / "out").glob("*.pdf"))


@pytest.mark.parametrize("waveform", ["sine", "triangle", "square", "gaussian"])
def test_a_dither_amplitude_whose_peak_overflows_is_refused(waveform):
    """d0 up to 1e300 keeps the amplitude where the describing function peaks (up to
    sqrt(2) d0) and the peak finite and the peak above zero; a larger one (1.6e308:
    1.1 d0 overflows for the sine, pi d0 for the square) is refused by name."""
    from toolkit.friction.elements import DitheredFriction

    a_peak, n_peak = DitheredFriction(1.0, 1e300, waveform=waveform).peak()
    assert math.isfinite(a_peak) and math.isfinite(n_peak) and n_peak > 0
    with pytest.raises(ParameterError, match=r"d0 = 1\.6e\+308 rad/s is too large.*1e300"):
        DitheredFriction(1.0, 1.6e308, waveform=waveform)
