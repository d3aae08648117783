"""The sweep engine's parts that need no simulation: grids, keys, the table, atomic files."""

from __future__ import annotations

import math
import os
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

import numpy as np
import pytest

from toolkit.core.units import MDEG
from toolkit.studies import cases, executors
from toolkit.studies import sweeps as sw


def test_grid_is_the_cartesian_product_last_axis_fastest():
    cases = sw.expand_grid({"amplitude": [0.0, 1e-3], "rate": [1e-6, 2e-6, 3e-6]})
    assert len(cases) == 6
    assert cases[0] == {"amplitude": 0.0, "rate": 1e-6}
    assert cases[1] == {"amplitude": 0.0, "rate": 2e-6}
    assert cases[3] == {"amplitude": 1e-3, "rate": 1e-6}


def test_grid_accepts_scalars_arrays_and_explicit_lists():
    cases = sw.expand_grid({"mu": np.array([0.0012, 0.002]), "a": 1.25})
    assert [c["mu"] for c in cases] == [0.0012, 0.002]
    assert all(c["a"] == 1.25 for c in cases)
    explicit = [{"rate": 1e-6}, {"rate": 2e-6, "mu": 0.0015}]
    assert sw.expand_grid(explicit) == explicit


@pytest.mark.parametrize("grid, match", [
    ({"amplitdue": [1.0]}, "amplitdue"),
    ({"rate": []}, "rate"),
    ([], "at least one case"),
    ("rate", "grid must be"),
    ([{"rate": 1e-6}, 3], r"grid\[1\]"),
    ([{"speed": 1.0}], "speed"),
])
def test_bad_grids_name_the_axis(grid, match):
    with pytest.raises((ValueError, TypeError), match=match):
        sw.expand_grid(grid)


def _full(**over):
    nominal = {"mu": 0.0015, "a": 1.25, "vc": 0.67 * MDEG}
    settings = cases.run_settings(duration=40.0, dt=1e-3, window=(35.0, 40.0), ramp=0.0)
    return cases.complete_case(over, nominal=nominal, settings=settings)


def test_case_defaults_are_the_papers_operating_point():
    c = _full()
    assert c["amplitude"] == 0.0 and c["frequency"] == 30.0 and c["waveform"] == "sine"
    assert c["rate"] == 0.3 * MDEG
    assert (c["t0"], c["t1"], c["duration"], c["dt"]) == (35.0, 40.0, 40.0, 1e-3)


@pytest.mark.parametrize("over, name", [
    ({"rate": -1e-6}, "rate"), ({"rate": 0.0}, "rate"), ({"amplitude": -1.0}, "amplitude"),
    ({"frequency": float("nan")}, "frequency"), ({"mu": 0.0}, "mu"), ({"a": 0.9}, "a"),
    ({"vc": -1.0}, "vc"), ({"waveform": "saw"}, "waveform"), ({"seed": -1}, "seed"),
    ({"seed": 1.5}, "seed"), ({"rate": "fast"}, "rate"),
])
def test_bad_case_values_name_the_parameter(over, name):
    with pytest.raises((ValueError, TypeError), match=name):
        _full(**over)


@pytest.mark.parametrize("kw, name", [
    ({"duration": 0.0}, "duration"), ({"dt": -1e-3}, "dt"), ({"dt": 50.0}, "dt"),
    ({"window": (38.0, 36.0)}, "window"), ({"window": (35.0, 41.0)}, "window"),
    ({"window": 35.0}, "window"), ({"ramp": -1.0}, "ramp"),
])
def test_bad_run_settings_name_the_parameter(kw, name):
    args = {"duration": 40.0, "dt": 1e-3, "window": (35.0, 40.0), "ramp": 0.0, **kw}
    with pytest.raises((ValueError, TypeError), match=name):
        cases.run_settings(**args)


def test_case_key_depends_on_every_field_and_the_model():
    base = _full()
    key = sw.case_key(base, fingerprint="model-A")
    # order-free
    assert key == sw.case_key(dict(reversed(list(base.items()))), fingerprint="model-A")
    assert key != sw.case_key(base, fingerprint="model-B")
    for field in base:
        changed = dict(base)
        changed[field] = "sine" if field == "waveform" and base[field] != "sine" else (
            "square" if field == "waveform" else base[field] + 1)
        assert sw.case_key(changed, fingerprint="model-A") != key, field


def _table():
    rows = [{"rate": 0.1 * MDEG, "waveform": "sine", "max_xel": 1.0 / 3.0, "quenched": True,
             "mu": None},
            {"rate": 0.3 * MDEG, "waveform": "square", "max_xel": math.pi * 1e-7,
             "quenched": False, "mu": 0.0015}]
    return sw.Table(rows=rows, columns=("rate", "waveform", "max_xel", "quenched", "mu"),
                    units={"rate": "rad/s"})


def test_table_columns_rows_and_types():
    t = _table()
    assert len(t) == 2
    assert t["rate"].dtype == float and np.array_equal(t["rate"], [0.1 * MDEG, 0.3 * MDEG])
    assert t["quenched"].dtype == bool and list(t["quenched"]) == [True, False]
    assert list(t["waveform"]) == ["sine", "square"]
    assert t[1]["waveform"] == "square"
    with pytest.raises(KeyError, match="max_xel"):
        t["max_xle"]


def test_table_csv_round_trip_is_bitwise(tmp_path):
    t = _table()
    path = tmp_path / "t.csv"
    text = t.to_csv(path)
    assert path.read_text() == text
    # a column with a unit is named with it; the others (here without one) bare
    assert text.splitlines()[0] == "rate [rad/s],waveform,max_xel,quenched,mu"
    back = sw.Table.from_csv(path)
    assert back.columns == t.columns
    assert back.units["rate"] == "rad/s"
    for a, b in zip(back.rows, t.rows, strict=True):
        assert a == b  # repr of a float reads back to the same bits


def test_table_plot_returns_a_figure():
    from tests.plot_checks import assert_result_figure

    fig = _table().plot("rate", "max_xel", hue="waveform", unit="mdeg")
    assert_result_figure(fig, "max_xel against rate, by waveform")
    (ax,) = fig.axes
    assert len(ax.lines) == 2 and ax.get_ylabel() == "max_xel [mdeg]"
    assert ax.get_xlabel() == "rate [rad/s]"
    with pytest.raises(ValueError, match="columns are"):
        _table().plot("rate", "nope")


def test_atomic_write_leaves_no_temporary_files(tmp_path):
    target = tmp_path / "x.json"
    sw.atomic_write(target, "one")
    sw.atomic_write(target, "two")
    assert target.read_text() == "two"
    assert os.listdir(tmp_path) == ["x.json"]


def test_atomic_write_failure_keeps_the_old_file(tmp_path):
    target = tmp_path / "x.json"
    sw.atomic_write(target, "old")

    with pytest.raises(TypeError):
        sw.atomic_write(target, 12345)  # not text: the write fails half way
    assert target.read_text() == "old"
    assert os.listdir(tmp_path) == ["x.json"]


def test_executor_resolution():
    with ThreadPoolExecutor(1) as ex:
        assert executors.resolve_executor(ex, workers=2) == (ex, False)
    pool, owned = executors.resolve_executor(None, workers=2)
    try:
        assert owned and pool._max_workers == 2
    finally:
        pool.shutdown()
    with pytest.raises(TypeError, match="executor"):
        executors.resolve_executor("localhost:8786", workers=2)


def test_cached_record_is_read_back_only_when_complete(tmp_path: Path):
    case, key = _full(), "k" * 32
    good = tmp_path / "good.json"
    stats = {k: 0.5 for k in sw.STATISTICS}
    sw.atomic_write(good, sw.cache_record(key, case=case, stats=stats))
    assert sw.read_cache_record(good, key=key, case=case) == (stats, None)
    bad = tmp_path / "bad.json"
    bad.write_text('{"stats": {"max_el": 1.0}')  # truncated
    got, reason = sw.read_cache_record(bad, key=key, case=case)
    assert got is None and "JSON" in reason
    assert sw.read_cache_record(tmp_path / "missing.json", key=key, case=case) == (None, None)


def test_case_key_changes_with_the_code(monkeypatch):
    c = _full()
    key = sw.case_key(c, fingerprint="model-A")
    monkeypatch.setattr(cases, "code_digest", lambda: "other-code")
    assert sw.case_key(c, fingerprint="model-A") != key
