"""An axis whose friction-free loop is unstable: `dither config check` gives the verdict and
the unstable poles, never a margin; `dither report` refuses it as bad input."""

from __future__ import annotations

import json
import re

import numpy as np
import pytest

from tests.cli_helpers import assert_usage_error, run_main
from tests.example_axes import AXIS_34M, AXIS_70M
from toolkit.models.schema import GBT_SOFT_DRIVE_TOML
from toolkit.models.telescope import from_toml

#: a GBT-based axis with a 50 Hz position loop on the compliant-drive variant (outside the
#: range of real telescopes, so its plausibility warning is silenced), one with a 3 Hz
#: position loop on the built-in base, and a 34-m class axis with a 2 Hz one
UNSTABLE = {
    "gbt50": 'name = "fast position loop"\nbase = "{soft}"\n'
             '[plausibility]\nignore = ["position_bandwidth"]\n[parameters]\n'
             'position_bandwidth = "50 Hz"\n',
    "gbt3": 'name = "fast position loop"\nbase = "gbt"\n[parameters]\n'
            'position_bandwidth = "3 Hz"\n',
    "34m": AXIS_34M.replace('name = "34-m azimuth"', 'name = "34-m fast"')
           .replace('position_bandwidth = "0.18 Hz"', 'position_bandwidth = "2 Hz"'),
}
MARGIN_FIELDS = ("rate_gain_margin", "rate_phase_margin", "rate_crossover",
                 "position_gain_margin", "position_phase_margin", "position_crossover",
                 "min_damping")


@pytest.fixture(params=sorted(UNSTABLE))
def unstable_file(request, tmp_path):
    path = tmp_path / f"{request.param}.toml"
    path.write_text(UNSTABLE[request.param].replace("{soft}", str(GBT_SOFT_DRIVE_TOML)))
    return path


def _eigs(path):
    p = np.linalg.eigvals(from_toml(path).plant.A)
    return np.sort_complex(p[p.real >= 0])


def test_check_text_unstable(unstable_file, capsys):
    status, out, err = run_main(["config", "check", "--config", str(unstable_file)], capsys)
    assert status == 0, err
    loop = out[out.index("linear loop (friction removed)"):]
    assert "UNSTABLE" in loop and "closing the position loop" in loop
    # no margin, crossover or damping figure (the parameter table has none of these)
    figure = re.compile(r"(margin|crossover|damping ratio)s?\b[^;\n]*?(\d|inf)")
    assert not figure.search(loop), figure.search(loop)
    # each pole pair printed: real +- imag rad/s, frequency Hz, growth rate 1/s
    shown = re.findall(r"([-\d.e+]+) \+- ([\d.e+]+)j rad/s \(([\d.e+]+) Hz, growing "
                       r"([-\d.e+]+) 1/s\)", loop)
    want = [p for p in _eigs(unstable_file) if p.imag > 0]
    assert len(shown) == len(want) > 0
    for (re_, im, hz, grow), p in zip(shown, sorted(want, key=lambda p: -p.real),
                                      strict=True):
        assert float(re_) == pytest.approx(p.real, rel=5e-3)
        assert float(im) == pytest.approx(p.imag, rel=5e-3)
        assert float(hz) == pytest.approx(p.imag / (2 * np.pi), rel=5e-3)
        assert float(grow) == float(re_)


def test_check_json_unstable(unstable_file, capsys):
    status, out, err = run_main(["config", "check", "--config", str(unstable_file), "--json"],
                                capsys)
    assert status == 0, err
    data = json.loads(out)
    m = data["margins"]
    assert m["stable"] is False and m["unstable_loop"] == "position"
    for k in MARGIN_FIELDS:
        assert m[k] is None, k
    got = np.sort_complex([complex(p["real"], p["imag"]) for p in m["unstable_poles"]])
    want = _eigs(unstable_file)
    assert got.shape == want.shape and want.size > 0
    assert np.all(np.abs(got - want) <= 1e-9 * np.abs(want))
    units = data["units"]
    assert units["unstable_poles"] == "rad/s" and units["margins.unstable_poles"] == "rad/s"


def test_check_stable_unchanged(tmp_path, capsys):
    path = tmp_path / "a70.toml"
    path.write_text(AXIS_70M)
    status, out, _ = run_main(["config", "check", "--config", str(path), "--json"], capsys)
    m = json.loads(out)["margins"]
    assert m["stable"] is True and m["unstable_poles"] == [] and m["unstable_loop"] is None
    assert (m["rate_gain_margin"], m["rate_phase_margin"], m["position_gain_margin"],
            m["position_phase_margin"], m["min_damping"]) == (
        "inf", 79.07962351490852, 8.316841804384074, 50.73534009537969,
        0.021398925984218182)
    status, out, _ = run_main(["config", "check", "--config", str(path)], capsys)
    assert "linear loop (friction removed): stable, lowest closed-loop damping ratio 0.0214" \
        in out
    assert "position loop: gain margin 8.32 (18.4 dB), phase margin 50.7 deg" in out


def test_report_refuses_unstable_axis(unstable_file, tmp_path, capsys):
    status, out, err = run_main(["report", "--config", str(unstable_file), "--quick",
                                 "--out", str(tmp_path / "out")], capsys)
    assert_usage_error(status, out, err, "--config", unstable_file.name, "does not close "
                       "stably", "closing the position loop", "unstable poles", "1/s")
    assert "margin " not in err.replace("no margins", "")
    assert not (tmp_path / "out").exists() or not any((tmp_path / "out").iterdir())
