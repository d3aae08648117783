"""The design document shows an axis file's drives: their arrangement, biases, and the
chosen dither's backlash and torque margins (a table); nothing for one lumped drive."""

from __future__ import annotations

import pytest

from reports.context import Context, Options
from reports.drives import drive_arrangement
from reports.markup import num
from tests.example_axes import AXIS_70M
from tests.models.test_drives import PAIRED
from toolkit.core.units import MDEG
from toolkit.design.drives import drive_report

#: the paired drives on the built-in base's mass, which sticks at 0.3 mdeg/s (the
#: 5e6 kg axis of the models' tests slides: no dither is designed for it)
PAIRED_GBT = PAIRED.replace('moving_mass = "5e6 kg"\n', "").replace(
    "70-m azimuth, paired drives", "100-m azimuth, paired drives")


def _ctx(tmp_path, text):
    tmp_path.mkdir(parents=True, exist_ok=True)
    path = tmp_path / "axis.toml"
    path.write_text(text)
    return Context(Options(config=path, out=tmp_path / "out", rate=0.3 * MDEG, quick=True),
                   progress=lambda s: None)


def test_the_drives_table_states_the_margins_of_the_chosen_dither(tmp_path):
    ctx = _ctx(tmp_path, PAIRED_GBT)
    assert ctx.needed and ctx.feasible
    text = drive_arrangement(ctx)
    rep = drive_report(ctx.model, amplitude=ctx.design.amplitude,
                       frequency=ctx.design.frequency)
    assert "<tab-drives>" in text and "east (paired with west)" in text
    assert "16 drives: east x8 (paired with west), west x8 (paired with east)" in text
    for i in range(2):
        lash, torque = rep.worst(i)
        assert f"[{num(lash, digits=3)}]" in text and f"[{num(torque, digits=3)}]" in text
    assert rep.closed and rep.torque_margin > 1
    assert "every biased mesh stays closed" in text
    # a weaker bias: the design is capped at the backlash limit over 1.1 and keeps the
    # meshes closed; a bias the reversing friction alone overcomes: no dither can, and
    # the document says the design is not safe to try
    capped = _ctx(tmp_path / "capped", PAIRED_GBT.replace("4e4 N m", "2.5e4 N m"))
    text = drive_arrangement(capped)
    assert capped.drives_design.bound_by == "backlash" and capped.drives_design.safe
    assert "capped at" in text and "every biased mesh stays closed" in text
    weak = _ctx(tmp_path / "weak", PAIRED_GBT.replace("4e4 N m", "1e4 N m"))
    text = drive_arrangement(weak)
    assert not weak.drives_design.safe
    assert "a mesh may open" in text and "opens one alone" in text


@pytest.mark.parametrize("text", [AXIS_70M, 'name = "GBT-like azimuth"\nbase = "gbt"\n'])
def test_one_lumped_drive_has_no_drives_text(tmp_path, text):
    assert drive_arrangement(_ctx(tmp_path, text)) == ""
