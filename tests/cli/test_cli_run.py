"""The command line doing its work: files written, JSON output, user configurations, and
bad configurations rejected with one line naming the key."""

from __future__ import annotations

import json
import re

import numpy as np
import pytest

from tests.cli_helpers import assert_usage_error, run_main
from toolkit.core.units import DEG, MDEG
from toolkit.models.schema import GBT_TOML
from toolkit.studies.sweeps import Table

SHORT = ["--duration", "6s", "--window", "4s", "6s"]


@pytest.fixture(scope="module")
def reference():
    """The run that `dither simulate` should reproduce, made through the API."""
    from toolkit.friction.dither import Dither
    from toolkit.models.telescope import gbt

    # the default step (one that resolves the dither), as the command line's
    return gbt().track(0.3 * MDEG, dither=Dither(0.18 * DEG, 30.0), duration=6.0)


def test_simulate_json_matches_the_api(capsys, reference):
    status, out, err = run_main(["simulate", "--rate", "0.3mdeg/s", "--amplitude", "0.18deg/s",
                                 "--frequency", "30Hz", *SHORT, "--json"], capsys)
    assert status == 0, err
    data = json.loads(out)
    assert data["rate"] == 0.3 * MDEG and data["amplitude"] == 0.18 * DEG
    assert data["max_xel"] == reference.max_abs("cross_elevation_error", 4.0, 6.0)
    assert data["pp_xel"] == reference.peak_to_peak("cross_elevation_error", 4.0, 6.0)
    assert data["stuck_fraction"] == reference.stuck_fraction(4.0, 6.0)
    assert data["units"]["max_xel"] == "rad"


def test_simulate_writes_csv_npz_and_png(tmp_path, capsys, reference):
    csv_path, npz_path, png = tmp_path / "run.csv", tmp_path / "run.npz", tmp_path / "run.png"
    args = ["simulate", "--amplitude", "0.18deg/s", *SHORT]
    status, out, err = run_main([*args, "--out", str(csv_path), "--plot", str(png)], capsys)
    assert status == 0, err
    assert f"wrote {csv_path}" in out and "max |cross-elevation error|" in out
    table = Table.from_csv(csv_path)
    assert len(table) == len(reference.t)
    assert np.array_equal(table["t"], reference.t)
    assert np.array_equal(table["cross_elevation_error"], reference["cross_elevation_error"])
    assert np.array_equal(table["stuck"].astype(bool), reference.stuck)
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    status, _, err = run_main([*args, "--out", str(npz_path)], capsys)
    assert status == 0, err
    with np.load(npz_path) as z:
        assert np.array_equal(z["pinion_torque"], reference["pinion_torque"])
        assert np.array_equal(z["friction"], reference.friction)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["run.csv", "run.npz", "run.png"]


def test_user_config_gives_the_same_run_as_the_built_in_model(tmp_path, capsys):
    cfg = tmp_path / "model.toml"
    cfg.write_text(GBT_TOML.read_text())
    base = ["simulate", *SHORT, "--json"]
    s1, out1, _ = run_main(base, capsys)
    s2, out2, _ = run_main([*base, "--config", str(cfg)], capsys)
    assert s1 == s2 == 0 and json.loads(out1)["max_xel"] == json.loads(out2)["max_xel"]


def _edited(tmp_path, edit) -> str:
    cfg = tmp_path / "model.toml"
    cfg.write_text(edit(GBT_TOML.read_text()))
    return str(cfg)


BAD_CONFIGS = {
    "unknown key": (lambda t: t + '\n[dish_colour]\nvalue = 1.0\nunit = "1"\n'
                    'coordinate = "none"\nprovenance = "assumed"\n', ["dish_colour"]),
    "malformed TOML": (lambda t: t.replace("[mu]", "[mu", 1), ["--config", "TOML"]),
    "missing unit": (lambda t: re.sub(r'(\[mu\]\nvalue = [^\n]*\n)unit = "1"\n', r"\1", t),
                     ["mu", "unit"]),
    "negative value": (lambda t: re.sub(r"(\[moving_mass\]\nvalue = )7.7e6", r"\g<1>-7.7e6",
                                        t), ["moving_mass"]),
    "empty file": (lambda t: "", ["--config", "missing parameter"]),
    "binary garbage": (lambda t: "\x00\x01\x02", ["--config"]),
}


@pytest.mark.parametrize("case", list(BAD_CONFIGS))
def test_bad_config_exits_2_naming_the_key(case, tmp_path, capsys):
    edit, names = BAD_CONFIGS[case]
    path = _edited(tmp_path, edit)
    status, out, err = run_main(["simulate", "--config", path, *SHORT], capsys)
    assert_usage_error(status, out, err, "dither simulate: error: --config", *names)


def test_sweep_writes_a_csv_and_resumes_from_its_cache(tmp_path, capsys):
    out_csv, cache = tmp_path / "sweep.csv", tmp_path / "cache"
    argv = ["sweep", "--amplitude", "0,0.18deg/s", "--rate", "0.1,0.3mdeg/s", *SHORT,
            "--cache", str(cache), "--out", str(out_csv), "--workers", "1"]
    status, out, err = run_main(argv, capsys)
    assert status == 0, err
    table = Table.from_csv(out_csv)
    assert len(table) == 4 and len(list(cache.iterdir())) == 4
    assert list(table["amplitude"]) == [0.0, 0.0, 0.18 * DEG, 0.18 * DEG]
    assert list(table["rate"]) == [0.1 * MDEG, 0.3 * MDEG] * 2
    assert "wrote" in out
    status, out, err = run_main([*argv, "--json"], capsys)
    assert status == 0, err
    data = json.loads(out)
    assert data["cases"] == 4 and data["rows"] == table.rows


def test_sweep_over_waveforms(capsys):
    status, out, err = run_main(["sweep", "--amplitude", "0.18deg/s", "--waveform",
                                 "sine,square", *SHORT, "--json", "--workers", "1"], capsys)
    assert status == 0, err
    rows = json.loads(out)["rows"]
    assert [r["waveform"] for r in rows] == ["sine", "square"]
    assert rows[0]["max_xel"] != rows[1]["max_xel"]


def test_sweep_range_syntax(capsys):
    status, out, err = run_main(["sweep", "--amplitude", "0:0.2:3deg/s", *SHORT, "--json",
                                 "--workers", "1"], capsys)
    assert status == 0, err
    amps = [r["amplitude"] for r in json.loads(out)["rows"]]
    assert amps == [0.0, 0.1 * DEG, 0.2 * DEG]


def test_monte_carlo_from_the_command_line(tmp_path, capsys):
    from toolkit.friction.dither import Dither
    from toolkit.models.telescope import gbt
    from toolkit.studies.sweeps import robustness

    out_csv = tmp_path / "mc.csv"
    status, out, err = run_main(["sweep", "--monte-carlo", "3", "--seed", "5", "--amplitude",
                                 "0.18deg/s", "--frequency", "30Hz", *SHORT, "--workers", "1",
                                 "--out", str(out_csv), "--json"], capsys)
    assert status == 0, err
    data = json.loads(out)
    ref = robustness(gbt(), design_or_dither=Dither(0.18 * DEG, 30.0), n=3, seed=5,
                     duration=6.0, window=(4.0, 6.0), workers=1, progress=False)
    assert data["n"] == 3 and data["worst_max_xel"] == ref.worst_max_xel
    assert data["n_cycling"] == ref.n_cycling
    assert Table.from_csv(out_csv).rows == ref.table.rows


MODEL_ERRORS = {
    # the built-in model's controller samples at 1 kHz: 600 Hz is above its Nyquist
    "dither above the controller's Nyquist": (["select", "--frequency", "600Hz"],
                                              ["--frequency", "Nyquist"]),
    # the simulator needs >= 8 steps per dither period: 200 Hz at 1 ms has 5
    "dither too fast for the step": (["simulate", "--amplitude", "0.18deg/s", "--frequency",
                                      "200Hz", "--dt", "1ms", *SHORT], ["--frequency"]),
    "sweep dither too fast for the step": (["sweep", "--amplitude", "0.18deg/s",
                                            "--frequency", "200Hz", "--dt", "1ms", *SHORT,
                                            "--workers", "1",
                                            "--no-progress"], ["--frequency"]),
}


@pytest.mark.parametrize("case", list(MODEL_ERRORS))
def test_bad_input_found_by_the_toolkit_names_the_option(case, capsys):
    argv, names = MODEL_ERRORS[case]
    status, out, err = run_main(argv, capsys)
    assert_usage_error(status, out, err, *names)


def test_limit_cycle_json_matches_the_api(capsys):
    from toolkit.analysis.limitcycle import predict_limit_cycle
    from toolkit.models.telescope import gbt

    status, out, err = run_main(["limit-cycle", "--rate", "0.3mdeg/s", "--method", "exact",
                                 "--json"], capsys)
    assert status == 0, err
    data = json.loads(out)
    model = gbt()
    ref = predict_limit_cycle(model.plant, model.friction, inputs={"rate": 0.3 * MDEG},
                              method="exact")
    assert data["exact"]["exists"] == ref.exists
    assert data["exact"]["period"] == ref.period
    assert data["exact"]["peak_to_peak"]["cross_elevation_error"] == \
        ref.peak_to_peak["cross_elevation_error"]
    assert "df" not in data


def test_limit_cycle_text_reports_both_methods(capsys):
    status, out, err = run_main(["limit-cycle", "--rate", "0.3mdeg/s"], capsys)
    assert status == 0, err
    assert "exact stick-slip orbit" in out and "describing function" in out
    assert "p-p cross-elevation error" in out
    # a plain stable stick-slip cycle from rest carries no note; the DF states its
    # Coulomb-level assumption
    exact_part, df_part = out.split("describing function:", 1)
    assert "note:" not in exact_part
    assert "note: stiction is not representable" in df_part


def test_report_rejects_a_bad_config_before_building(tmp_path, capsys):
    path = _edited(tmp_path, BAD_CONFIGS["unknown key"][0])
    status, out, err = run_main(["report", "--config", path, "--out", str(tmp_path / "o")],
                                capsys)
    assert_usage_error(status, out, err, "dish_colour")
    assert not (tmp_path / "o").exists()


def test_select_json_matches_the_api(capsys):
    from toolkit.design.selection import select_dither
    from toolkit.models.telescope import gbt

    status, out, err = run_main(["select", "--rate", "0.3mdeg/s", "--json"], capsys)
    assert status == 0, err
    data = json.loads(out)
    ref = select_dither(gbt(), rate=0.3 * MDEG)
    assert data["feasible"] is True
    assert (data["amplitude"], data["frequency"], data["waveform"]) == \
        (ref.amplitude, ref.frequency, ref.waveform)
    assert data["predicted_cross_elevation_error"] == ref.predicted_cross_elevation_error
    assert [c["name"] for c in data["constraints"]] == [c.name for c in ref.constraints]
    assert data["units"]["amplitude"] == "rad/s"


def test_select_text_gives_the_choice_and_its_reasons(capsys):
    status, out, err = run_main(["select", "--frequency", "30Hz"], capsys)
    assert status == 0, err
    assert "chosen dither: sine" in out and "at 30 Hz" in out
    assert "constraint" in out and "breakaway" in out


@pytest.mark.slow
def test_report_builds_the_pdf_at_the_rate_given(tmp_path, capsys):
    """`dither report` hands its options to the report builder: a quick build at a rate
    written in arcsec/s (1.08 arcsec/s = 0.3 mdeg/s) gives a PDF titled with that rate."""
    pypdf = pytest.importorskip("pypdf")
    out = tmp_path / "out"
    status, _, err = run_main(["report", "--quick", "--rate", "1.08arcsec/s", "--out",
                               str(out)], capsys)
    assert status == 0, err
    pdf = out / "dither-design_quick.pdf"  # the default rate, written another way
    assert pdf.read_bytes()[:5] == b"%PDF-"
    first = pypdf.PdfReader(pdf).pages[0].extract_text()
    assert "azimuth tracking at 0.3 mdeg/s" in first
