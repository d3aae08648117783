"""Units where a person reads: --units on printed angles, CSV headers with units (old
headers still read), titled and labelled CLI plots; on a 70-m class axis file."""

from __future__ import annotations

import json
import re

import numpy as np
import pytest

from tests.cli_helpers import run_main
from tests.example_axes import AXIS_34M
from toolkit.cli import simulate
from toolkit.core.units import ARCSEC, MDEG, display_units
from toolkit.studies import sweeps as sw

#: the 70-m axis of the own-axis guide (with its own drive chain and servo)
AXIS = """name = "70-m azimuth"
base = "gbt"
[parameters]
moving_mass = "2700 t"
track_radius = "19.8 m"
wheel_radius = "350 mm"
azimuth_inertia = "1.1e9 kg m^2"
wheel_inertia = "6e4 kg m^2"
gear_stiffness = "8e4 kN m/rad"
truck_stiffness = "3e5 kN m/rad"
rate_integral = "0.08 Hz"
position_bandwidth = "0.18 Hz"
mode_elevation_gain = [1.882, 3.1367, -1.882, 0.6273]
sample_rate = "200 Hz"
"""
SHORT = ["--rate", "0.2mdeg/s", "--duration", "10s", "--window", "5s", "10s"]


@pytest.fixture()
def axis(tmp_path):
    path = tmp_path / "axis70.toml"
    path.write_text(AXIS)
    return str(path)


def _number(out: str, label: str, unit: str) -> float:
    m = re.search(rf"{re.escape(label)}\s+([-+0-9.e]+) {re.escape(unit)}\b", out)
    assert m, (label, unit, out)
    return float(m.group(1))


@pytest.mark.parametrize("unit, factor", [("mdeg", MDEG), ("arcsec", ARCSEC)])
def test_simulate_prints_errors_in_the_chosen_unit(axis, capsys, unit, factor):
    status, out, err = run_main(["simulate", "--config", axis, *SHORT, "--json"], capsys)
    assert status == 0, err
    si = json.loads(out)
    status, out, err = run_main(["simulate", "--config", axis, *SHORT, "--units", unit],
                                capsys)
    assert status == 0, err
    # 4 significant digits printed: agreement to half a unit in the 4th digit
    for label, key in (("max |cross-elevation error|", "max_xel"),
                       ("p-p cross-elevation error", "pp_xel")):
        assert _number(out, label, unit) == pytest.approx(si[key] / factor, rel=5e-4)
    assert "(of the steps)" in out


def test_limit_cycle_and_select_take_units(axis, capsys):
    status, out, err = run_main(["limit-cycle", "--config", axis, "--method", "exact",
                                 "--units", "arcsec"], capsys)
    assert status == 0, err
    assert "mdeg " not in out.replace("mdeg/s", "")
    status, out, err = run_main(["select", "--config", axis, "--units", "arcsec"], capsys)
    assert status == 0, err
    status, out, err = run_main(["select", "--units", "degrees"], capsys)
    assert status == 2 and "--units" in err


def test_csv_headers_carry_units_and_old_headers_read(axis, tmp_path, capsys):
    csv_path = tmp_path / "run.csv"
    status, _, err = run_main(["simulate", "--config", axis, *SHORT, "--out", str(csv_path)],
                              capsys)
    assert status == 0, err
    header = csv_path.read_text().splitlines()[0].split(",")
    assert header[:4] == ["t [s]", "velocity [rad/s]", "elevation_error [rad]",
                          "cross_elevation_error [rad]"]
    assert "pinion_torque [N m]" in header
    run = sw.Table.from_csv(csv_path)
    assert run.units["pinion_torque"] == "N m"
    # a file of the earlier format (bare names) reads to the same table
    old = tmp_path / "old.csv"
    old.write_text("\n".join([",".join(sw.split_header(h)[0] for h in header)]
                             + csv_path.read_text().splitlines()[1:]) + "\n")
    back = sw.Table.from_csv(old)
    assert back.columns == run.columns and back.rows == run.rows
    np.testing.assert_array_equal(back["cross_elevation_error"], run["cross_elevation_error"])
    # the sweep's CSV: every numeric column with its unit, read back bitwise
    out = tmp_path / "sweep.csv"
    status, _, err = run_main(["sweep", "--config", axis, "--rate", "0.2mdeg/s", *SHORT[2:],
                               "--workers", "1", "--no-progress", "--out", str(out)], capsys)
    assert status == 0, err
    head = out.read_text().splitlines()[0]
    assert "max_xel [rad]" in head and "rate [rad/s]" in head and ",waveform," in head
    assert sw.Table.from_csv(out).units["max_xel"] == "rad"
    assert sw.split_header("max_xel [rad]") == ("max_xel", "rad")
    assert sw.split_header("waveform") == ("waveform", None)


def test_plot_has_title_labels_and_units(axis, tmp_path, capsys, monkeypatch):
    figs = []
    monkeypatch.setattr(simulate, "save_figure", lambda fig, path: figs.append(fig))
    status, _, err = run_main(["simulate", "--config", axis, *SHORT, "--units", "arcsec",
                               "--amplitude", "0.1deg/s", "--plot",
                               str(tmp_path / "run.png")], capsys)
    assert status == 0, err
    (fig,) = figs
    assert fig._suptitle.get_text().startswith("70-m azimuth\ntracking at 0.2 mdeg/s")
    labels = [ax.get_ylabel() for ax in fig.axes] + [fig.axes[-1].get_xlabel()]
    assert labels[0] == "pointing error [arcsec]" and labels[-1] == "time [s]"
    for text in labels:
        assert "_" not in text and re.search(r"\[[^\]]+\]$", text), text


def test_plot_title_fits_the_figure_for_a_long_name(tmp_path, capsys, monkeypatch):
    """A long axis name and a gaussian dither: the title, drawn as the PNG is (120 dpi),
    lies inside the figure at both edges."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg

    path = tmp_path / "long.toml"
    name = ("70-m azimuth of the observatory's northern site, after the 2026 drive refit, "
            "with the new wheel trucks and the stiffer pinions")
    path.write_text(AXIS.replace('name = "70-m azimuth"', f'name = "{name}"'))
    figs = []
    monkeypatch.setattr(simulate, "save_figure", lambda fig, path: figs.append(fig))
    status, _, err = run_main(["simulate", "--config", str(path), *SHORT, "--amplitude",
                               "0.123456deg/s", "--waveform", "gaussian", "--plot",
                               str(tmp_path / "run.png")], capsys)
    assert status == 0, err
    (fig,) = figs
    fig.set_dpi(120)
    renderer = FigureCanvasAgg(fig).get_renderer()
    fig.draw(renderer)
    box = fig._suptitle.get_window_extent(renderer)
    assert box.x0 >= 0 and box.x1 <= fig.bbox.width, (box, fig.bbox)
    assert "northern site" in fig._suptitle.get_text()



def test_limit_cycle_says_its_verdict_once_with_rates_in_mdeg_s(tmp_path, capsys):
    path = tmp_path / "axis34.toml"
    path.write_text(AXIS_34M)
    argv = ["limit-cycle", "--config", str(path), "--rate", "0.3mdeg/s"]
    status, out, err = run_main([*argv, "--json"], capsys)
    assert status == 0, err
    exact = json.loads(out)["exact"]
    assert exact["motion"] == "sliding" and "rad/s at the friction law's input" in exact["reason"]
    status, out, err = run_main(argv, capsys)
    assert status == 0, err
    lines = out.splitlines()
    for label in ("exact stick-slip orbit: ", "describing function: "):
        line = next(ln for ln in lines if ln.startswith(label))
        assert line.count("no limit cycle") == 1, line
        assert "describing function undecided" not in line
    line = next(ln for ln in lines if ln.startswith("exact stick-slip orbit: "))
    # the sliding velocity of the JSON (SI), printed in mdeg/s to 4 digits
    assert _number(line, "steady sliding velocity", "mdeg/s") == pytest.approx(
        exact["sliding_velocity"] / MDEG, rel=5e-4)
    assert "rad/s" not in line


def test_select_says_when_no_dither_is_needed_although_none_is_feasible(tmp_path, capsys):
    path = tmp_path / "axis34.toml"
    path.write_text(AXIS_34M)
    status, out, err = run_main(["select", "--config", str(path)], capsys)
    assert status == 0, err
    # at 0.3 mdeg/s this axis slides steadily, and its 100 Hz servo admits no dither
    assert "without dither: no dither needed: no limit cycle: steady sliding" in out
    assert "verdict: no feasible dither (none is needed at this rate)" in out
    status, out, err = run_main(["select", "--config", str(path), "--rate", "0.02mdeg/s"],
                                capsys)
    assert status == 0, err
    line = next(ln for ln in out.splitlines() if ln.startswith("without dither: "))
    assert line.startswith("without dither: dither needed: stick-slip limit cycle without "
                           "it: stable stick-slip cycle (largest multiplier ")
    assert "verdict: no feasible dither\n" in out


def test_critical_rate_line_reads_as_one_sentence(tmp_path, capsys):
    path = tmp_path / "axis34.toml"
    path.write_text(AXIS_34M)
    status, out, err = run_main(["limit-cycle", "--config", str(path), "--method", "exact",
                                 "--critical"], capsys)
    assert status == 0, err
    line = out.splitlines()[-1]
    assert re.fullmatch(r"critical rate \(exact\): [0-9.]+ mdeg/s, stick-slip below it: rate "
                        r"above which stick-slip from rest stops \(.*\)", line), line


def test_a_reason_without_a_verdict_gets_one(tmp_path, capsys):
    # at 0.2 mdeg/s the 70-m axis with light motors sticks and slips without settling to a
    # stable orbit (the axis of the own-axis guide)
    path = tmp_path / "axis70.toml"
    path.write_text(AXIS + 'motor_inertia = "0.2 kg m^2"\n')
    status, out, err = run_main(["limit-cycle", "--config", str(path), "--method", "exact",
                                 "--rate", "0.2mdeg/s"], capsys)
    assert status == 0, err
    line = out.splitlines()[1]
    assert line.startswith("exact stick-slip orbit: no limit cycle found (orbit unstable"), line
    assert line.count("no limit cycle") == 1


def test_messages_are_converted_to_the_printed_units():
    text = ("steady sliding velocity 8.70374e-05 rad/s; the start-up error 2.66e-05 rad "
            "decays; error 3.9e-11 rad at 0.000674 rad/s, 47.4 Hz; amplitude (0.0001051 "
            "rad/s); cycle (amplitude 0.5, frequency 5.5 rad/s); k = -3.52e+06 N m s/rad; "
            "rest (x = 0)")
    out = display_units(text, angle="arcsec")
    assert f"velocity {8.70374e-05 / MDEG:.4g} mdeg/s" in out
    assert f"error {2.66e-05 / ARCSEC:.4g} arcsec decays" in out
    assert f"at {0.000674 / MDEG:.4g} mdeg/s, 47.4 Hz" in out
    assert f"amplitude ({0.0001051 / MDEG:.4g} mdeg/s)" in out
    # angular frequencies, compound units and other text stay as they are
    assert "frequency 5.5 rad/s" in out and "N m s/rad" in out and "(x = 0)" in out


def test_select_explains_its_constraints_in_the_printed_units(tmp_path, capsys):
    path = tmp_path / "axis34.toml"
    path.write_text(AXIS_34M)
    status, out, err = run_main(["select", "--config", str(path), "--rate", "0.02mdeg/s",
                                 "--sample-rate", "1000Hz", "--units", "arcsec"], capsys)
    assert status == 0, err
    assert "verdict" not in out  # a feasible design at this controller rate
    settling = next(ln for ln in out.splitlines() if ln.startswith("  settling: "))
    assert re.search(r"start-up remainder, [0-9.e+-]+ arcsec at most from", settling)
    # no SI angle or rate is left in the text, only the compound unit of the gain k
    assert not re.search(r"\d rad(/s)?\b(?!/)", out.replace("N m s/rad", "")), out


def test_select_says_the_chosen_dither_is_not_needed(tmp_path, capsys):
    """An 18-m axis that slides steadily at 0.3 mdeg/s: the design is still printed, and
    its line says no dither is needed."""
    path = tmp_path / "axis18.toml"
    path.write_text('name = "18-m azimuth"\nbase = "gbt"\n[parameters]\n'
                    'moving_mass = "6.0e4 kg"\ntrack_radius = "5.5 m"\n'
                    'wheel_radius = "0.25 m"\nmu = 0.003\n')
    status, out, err = run_main(["select", "--config", str(path)], capsys)
    assert status == 0, err
    assert "without dither: no dither needed" in out
    line = next(ln for ln in out.splitlines() if ln.startswith("chosen dither: "))
    assert line.endswith("(not needed at this rate: the design if one is wanted)"), line
