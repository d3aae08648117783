"""Logs read, converted to SI and put on a grid; each bad log refused with one line
naming the column and the row."""

from __future__ import annotations

import numpy as np
import pytest

from toolkit.core.units import ARCSEC, MDEG
from toolkit.errors import ParameterError
from toolkit.identification.logs import MAX_GAP, log_from_columns, read_log

HEAD = "t [s],rate_command [mdeg/s],encoder_error [arcsec],pinion_torque [N m]"


def _rows(n=40, dt=1e-3):
    return [f"{i * dt:.6f},0.05,{0.1 * np.sin(i / 5):.6f},{100 + i:.3f}" for i in range(n)]


def _csv(tmp_path, head=HEAD, rows=None, name="run.csv"):
    p = tmp_path / name
    p.write_text("\n".join([head, *(rows if rows is not None else _rows())]) + "\n")
    return p


def test_a_log_is_read_in_si(tmp_path):
    log = read_log(_csv(tmp_path))
    assert log.t.size == 40 and log.dt == pytest.approx(1e-3, rel=1e-12)
    assert log.rate_command[0] == pytest.approx(0.05 * MDEG, rel=1e-12)
    assert log.signals["encoder_error"][5] == pytest.approx(0.1 * np.sin(1.0) * ARCSEC,
                                                            rel=1e-6)
    assert log.signals["pinion_torque"][3] == pytest.approx(103.0)
    assert len(log.sha256) == 64


def test_units_outside_the_toolkits_table_are_read_with_pint(tmp_path):
    head = "t [ms],rate_command [deg/hour],encoder_error [microradian],pinion_torque [kN*m]"
    rows = [f"{i},{3.6},{2.0},{1.5}" for i in range(40)]
    log = read_log(_csv(tmp_path, head, rows))
    assert log.dt == pytest.approx(1e-3, rel=1e-12)
    assert log.rate_command[0] == pytest.approx(3.6 * np.pi / 180 / 3600, rel=1e-9)
    assert log.signals["encoder_error"][0] == pytest.approx(2e-6, rel=1e-9)
    assert log.signals["pinion_torque"][0] == pytest.approx(1500.0, rel=1e-12)


def test_an_encoder_angle_is_read_against_the_integrated_command(tmp_path):
    # the axis follows the command exactly, 7 deg off zero: no tracking error
    head = "t [s],rate_command [mdeg/s],encoder_angle [deg]"
    rows = [f"{i * 1e-3:.6f},0.3,{7.0 + 0.3e-3 * i * 1e-3:.12f}" for i in range(40)]
    log = read_log(_csv(tmp_path, head, rows))
    assert np.max(np.abs(log.signals["encoder_error"])) < 1e-12


def test_a_motor_current_needs_the_torque_constant(tmp_path):
    head = "t [s],rate_command [mdeg/s],motor_current [A]"
    rows = [f"{i * 1e-3:.6f},0.3,2.0" for i in range(40)]
    with pytest.raises(ParameterError, match="torque_constant"):
        read_log(_csv(tmp_path, head, rows))
    log = read_log(_csv(tmp_path, head, rows), torque_constant=150.0)
    assert log.signals["pinion_torque"][0] == pytest.approx(300.0)


def test_a_jittered_clock_is_put_on_a_uniform_grid(tmp_path):
    rng = np.random.default_rng(0)
    t = np.arange(40) * 1e-3 + rng.uniform(-1e-4, 1e-4, 40)
    rows = [f"{ti:.7f},0.05,{ti * 1e3:.6f},1.0" for ti in t]  # the error is t in ms, arcsec
    log = read_log(_csv(tmp_path, rows=rows))
    assert np.ptp(np.diff(log.t)) < 1e-15
    grid = log.t
    # linear data is interpolated exactly
    assert np.allclose(log.signals["encoder_error"], grid * 1e3 * ARCSEC, rtol=1e-5)


def test_a_parquet_log_reads_as_its_csv(tmp_path):
    pa = pytest.importorskip("pyarrow")
    pq = pytest.importorskip("pyarrow.parquet")
    csv_log = read_log(_csv(tmp_path))
    data = np.array([[float(x) for x in r.split(",")] for r in _rows()])
    table = pa.table({h: data[:, j] for j, h in enumerate(HEAD.split(","))})
    pq.write_table(table, tmp_path / "run.parquet")
    log = read_log(tmp_path / "run.parquet")
    for s in ("encoder_error", "pinion_torque"):
        assert np.array_equal(log.signals[s], csv_log.signals[s])
    # a unit in the field's metadata instead of the name
    fields = [pa.field(h.split(" [")[0], pa.float64(),
                       metadata={"unit": h.split("[")[1].rstrip("]")}) for h in HEAD.split(",")]
    table = pa.table([pa.array(data[:, j]) for j in range(4)], schema=pa.schema(fields))
    pq.write_table(table, tmp_path / "meta.parquet")
    assert np.array_equal(read_log(tmp_path / "meta.parquet").rate_command,
                          csv_log.rate_command)


def _refusal(tmp_path, head=HEAD, rows=None) -> str:
    with pytest.raises(ParameterError) as err:
        read_log(_csv(tmp_path, head, rows))
    text = str(err.value)
    assert "\n" not in text
    return text


def test_a_gap_in_a_column_is_refused(tmp_path):
    rows = _rows()
    rows[17] = rows[17].rsplit(",", 1)[0] + ","
    text = _refusal(tmp_path, rows=rows)
    assert "'pinion_torque [N m]'" in text and "row 18 (line 19)" in text and "gap" in text


def test_a_gap_in_the_clock_is_refused(tmp_path):
    rows = _rows()
    del rows[20:23]
    text = _refusal(tmp_path, rows=rows)
    assert "'t [s]'" in text and "row 21 (line 22)" in text and f"MAX_GAP = {MAX_GAP}" in text


def test_a_column_without_unit_is_refused(tmp_path):
    text = _refusal(tmp_path, head=HEAD.replace("pinion_torque [N m]", "pinion_torque"))
    assert "'pinion_torque'" in text and "row 0 (the header, line 1)" in text
    assert "no unit" in text


def test_a_unit_of_the_wrong_dimension_is_refused(tmp_path):
    text = _refusal(tmp_path, head=HEAD.replace("[arcsec]", "[s]"))
    assert "'encoder_error [s]'" in text and "row 0" in text and "wrong dimension" in text
    text = _refusal(tmp_path, head=HEAD.replace("[N m]", "[N]"))
    assert "'pinion_torque [N]'" in text and "wrong dimension" in text
    # a bare number is no angle either (pint counts the radian as dimensionless)
    text = _refusal(tmp_path, head=HEAD.replace("[arcsec]", "[percent]"))
    assert "'encoder_error [percent]'" in text and "wrong dimension" in text


def test_a_clock_that_goes_back_is_refused(tmp_path):
    rows = _rows()
    rows[30], rows[31] = rows[31], rows[30]
    text = _refusal(tmp_path, rows=rows)
    assert "'t [s]'" in text and "row 32 (line 33)" in text and "must increase" in text
    # the times as a person reads them (rows 31 and 32 of a 1 ms clock swapped), no numpy repr
    assert "time 0.03 s is not after the previous row's 0.031 s" in text
    assert "np." not in text


def test_a_non_number_is_refused(tmp_path):
    rows = _rows()
    rows[5] = rows[5].replace("0.05", "fast", 1)
    text = _refusal(tmp_path, rows=rows)
    assert "'rate_command [mdeg/s]'" in text and "row 6" in text and "'fast'" in text


def test_columns_from_python_are_checked_the_same_way():
    cols = {"t [s]": np.arange(20) * 1e-3, "rate_command [mdeg/s]": np.full(20, 0.1),
            "pinion_torque [N m]": np.r_[np.ones(9), np.nan, np.ones(10)]}
    with pytest.raises(ParameterError, match=r"'pinion_torque \[N m\]', row 10: no value"):
        log_from_columns(cols)


def test_the_columns_dither_simulate_writes_are_read(tmp_path):
    """`dither simulate --out` on a non-GBT axis, with the command added as rate_command:
    its encoder error and pinion torque are read, its other columns are set aside."""
    from tests.example_axes import AXIS_34M
    from toolkit.cli.commands import main

    axis = tmp_path / "axis-34m.toml"
    axis.write_text(AXIS_34M)
    run = tmp_path / "run.csv"
    assert main(["simulate", "--config", str(axis), "--rate", "0.02mdeg/s",
                 "--duration", "0.5s", "--window", "0s", "0.5s", "--out", str(run)]) == 0
    lines = run.read_text().splitlines()
    lines = [lines[0] + ",rate_command [mdeg/s]"] + [ln + ",0.02" for ln in lines[1:]]
    run.write_text("\n".join(lines) + "\n")
    log = read_log(run)
    data = np.loadtxt(run, delimiter=",", skiprows=1)
    heads = lines[0].split(",")
    assert "encoder_error [rad]" in heads and "pinion_torque [N m]" in heads
    assert np.allclose(log.signals["encoder_error"], data[:, heads.index("encoder_error [rad]")],
                       rtol=1e-12, atol=1e-300)
    assert np.allclose(log.signals["pinion_torque"], data[:, heads.index("pinion_torque [N m]")])
    assert log.rate_command[0] == pytest.approx(0.02 * MDEG)
    assert "stuck [0/1]" in log.ignored and "velocity [rad/s]" in log.ignored
