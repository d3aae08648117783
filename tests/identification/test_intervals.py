"""The 95 % intervals of mu and a hold the truth, on two non-GBT axes and several noise
seeds: logs made by an independent simulation (the reference simulator at 0.25 ms, the
fit's replays at 1 ms and 0.5 ms) of a slow track with stick-slip and a breakaway test,
with sensor noise."""

from __future__ import annotations

import warnings

import pytest

from tests.example_axes import AXIS_70M
from tests.identification.log_helpers import (
    AXIS_45M,
    TRUE_A,
    TRUE_MU,
    breakaway,
    make_angle_current_log,
    make_log,
    slow_track,
)
from toolkit.core.units import MDEG
from toolkit.errors import IdentificationWarning
from toolkit.identification.fit import identify
from toolkit.identification.logs import log_from_columns
from toolkit.models.telescope import from_toml

#: the 70-m axis's friction and torque constant (tests/identification/test_identify.py)
MU_70, A_70, KT_70 = 0.0016, 1.3, 95.0


def _axis(tmp_path, text, name):
    path = tmp_path / name
    path.write_text(text)
    return from_toml(path)


def _logs_45m(model, seed):
    return [log_from_columns(make_log(model, slow_track(), duration=30.0, seed=seed),
                             name="track.csv"),
            log_from_columns(make_log(model, breakaway(), duration=10.0, seed=seed + 1),
                             name="breakaway.csv")]


def _logs_70m(model, seed):
    return [log_from_columns(make_angle_current_log(
                model, cmd, duration=dur, seed=s, mu=MU_70, a=A_70, torque_constant=KT_70),
                name=name, torque_constant=KT_70)
            for name, cmd, dur, s in (("track", slow_track(0.1 * MDEG), 40.0, seed),
                                      ("breakaway", breakaway(0.02 * MDEG, 0.1 * MDEG),
                                       15.0, seed + 1))]


@pytest.mark.slow
@pytest.mark.parametrize(("axis", "seed"), [("45m", 3), ("45m", 5), ("70m", 3), ("70m", 5)])
def test_mu_and_a_within_their_intervals_and_3_percent(tmp_path, axis, seed):
    if axis == "45m":
        model = _axis(tmp_path, AXIS_45M, "axis-45m.toml")
        logs, truth = _logs_45m(model, seed), {"mu": TRUE_MU, "a": TRUE_A}
    else:
        model = _axis(tmp_path, AXIS_70M, "axis-70m.toml")
        logs, truth = _logs_70m(model, seed), {"mu": MU_70, "a": A_70}
    with warnings.catch_warnings():
        warnings.simplefilter("error", IdentificationWarning)  # both excited, fit good
        res = identify(model, logs)
    for key, true in truth.items():
        lo, hi = res.intervals[key]
        assert lo <= true <= hi, (key, lo, true, hi)
        assert res.values[key] == pytest.approx(true, rel=0.03)
        # informative: the half-width well inside the 3 % asked
        assert hi / lo - 1 < 0.01, (key, lo, hi)
