"""The paper's dithered run defined once (toolkit.simulation.protocol): its fields reach every
user, and the choice of no ramp-in (toolkit.studies.ramp) holds on a 70-m class axis and on
the built-in GBT-like model (the window result nearest the stationary one)."""

from __future__ import annotations

import numpy as np
import pytest

from tests.example_axes import AXIS_70M
from toolkit.calibration import paper as calibrate
from toolkit.calibration.fitting import Settings
from toolkit.core.checks import ParameterError
from toolkit.core.units import DEG, MDEG
from toolkit.models.telescope import from_toml, gbt
from toolkit.simulation.protocol import PAPER_RUN, RunProtocol
from toolkit.studies import ramp
from toolkit.studies.ramp import ramp_study


@pytest.fixture(scope="module")
def axis70(tmp_path_factory):
    path = tmp_path_factory.mktemp("axis") / "70m.toml"
    path.write_text(AXIS_70M)
    return from_toml(path)


def test_one_protocol_everywhere():
    """The calibration, the general fit's and the design's defaults read PAPER_RUN."""
    d = calibrate.dither(amplitude_deg_s=0.18)
    assert (d.amplitude, d.frequency, d.ramp) == (pytest.approx(PAPER_RUN.amplitude),
                                                  PAPER_RUN.frequency, PAPER_RUN.ramp)
    assert (calibrate.WINDOW, calibrate.DURATION) == (PAPER_RUN.window, PAPER_RUN.duration)
    s = Settings()
    assert (s.duration, s.window, s.dither_ramp, s.dt) == (
        PAPER_RUN.duration, PAPER_RUN.window, PAPER_RUN.ramp, PAPER_RUN.dt)
    assert "switched on at t = 0" in PAPER_RUN.describe()
    assert "0.3 mdeg/s" in PAPER_RUN.describe()


def test_bad_protocol_named():
    with pytest.raises(ParameterError) as e:
        RunProtocol(rate=0.3 * MDEG, duration=40.0, window=(35.0, 45.0), frequency=30.0,
                    amplitude=0.18 * DEG)
    assert e.value.parameter == "window[1]"
    with pytest.raises(ParameterError) as e:
        RunProtocol(rate=0.3 * MDEG, duration=40.0, window=(1.0, 5.0), frequency=30.0,
                    amplitude=0.18 * DEG, ramp=2.0)
    assert e.value.parameter == "window[0]"
    with pytest.raises(ParameterError) as e:
        ramp_study(None, ramps=(0.0, 36.0))
    assert e.value.parameter == "ramps"


def test_no_ramp_is_stationary_on_the_70m_axis(axis70):
    """On the 70-m axis the window result with the dither switched on at t = 0 is the
    stationary one: the same maxima 40 s later within 3 % (measured 1.3 %: the residual
    is the leakage, which needs no start-up), and so is a 5 s ramp's."""
    st = ramp_study(axis70, ramps=(0.0, 5.0), later=(40.0,))
    np.testing.assert_allclose(st.stationary_ratio(), 1.0, atol=0.03)
    np.testing.assert_allclose(st.max_el[:, 0], st.max_el[:, -1], rtol=0.03)
    assert st.windows == ((35.0, 40.0), (75.0, 80.0))


@pytest.mark.slow
def test_no_ramp_nearest_stationary_on_the_built_in_model():
    """On gbt() (stiff drives) at the paper's 0.18 deg/s every ramp-in leaves more of the slow
    start-up in 35-40 s than none: the window maximum over the stationary one (115-120 s)
    rises with the ramp (measured 1.28, 1.56, 1.68, 2.54 for 0, 1, 2, 5 s); the elevation
    error, which the structural modes carry, is its stationary value at every ramp
    (within 3 %, measured 2 %): switching on at t = 0 rings nothing that lasts."""
    st = ramp_study(gbt())
    r = st.stationary_ratio()
    assert np.all(np.diff(r) > 0.0), r
    assert r[0] < 1.5
    np.testing.assert_allclose(st.max_el[:, 0], st.max_el[:, -1], rtol=0.03)


@pytest.mark.slow
def test_protocol_command_prints_the_table(axis70, tmp_path, capsys):
    path = tmp_path / "70m.toml"
    path.write_text(AXIS_70M)
    assert ramp.main(["--config", str(path), "--amplitude", "0.3"]) == 0
    out = capsys.readouterr().out
    assert "| ramp (s) | xel 35-40 s" in out and "switched on at t = 0" in out
