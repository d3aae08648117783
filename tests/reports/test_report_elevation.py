"""The design document of an elevation axis speaks of the elevation: its model section,
subtitle, loop table and words (bearing, not wheel), the errata on the paper's azimuth
axis kept as they are."""

from __future__ import annotations

import pytest

from reports import build, sections
from reports.context import Context, Options
from toolkit.core.units import MDEG
from toolkit.models.elevation import ELEVATION_TOML, elevation100


@pytest.fixture(scope="module")
def ctx(tmp_path_factory):
    return Context(Options(config=ELEVATION_TOML, out=tmp_path_factory.mktemp("el"),
                           rate=0.03 * MDEG, quick=True), progress=lambda s: None)


def test_model_section_describes_the_elevation_axis(ctx):
    sec = sections.model(ctx)
    m = elevation100()
    assert "The model is the elevation axis of a telescope" in sec.body
    assert "position loop (elevation encoder, PI)" in sec.body
    assert "azimuth" not in sec.body and "wheel" not in sec.body
    # its numbers are the model's
    assert f"{m.drives} drives" in sec.body
    assert build._subtitle(ctx) == "100-m class elevation, elevation tracking at 0.03 mdeg/s"


def test_sections_read_bearing_for_wheel_but_the_errata_keep_the_paper(ctx):
    bodies = ["= Friction\n\nthe wheels stick when the wheel rate is zero; azimuth rate",
              "= Errata, assumptions and reproducibility\n\nthe paper's wheel rate\n\n"
              "*Assumptions.* the friction of all wheels"]
    out = build._in_axis_words(ctx, bodies)
    assert out[0] == ("= Friction\n\nthe bearings stick when the bearing rate is zero; "
                      "elevation rate")
    assert out[1] == ("= Errata, assumptions and reproducibility\n\nthe paper's wheel rate"
                      "\n\n*Assumptions.* the friction of all bearings")


def test_summary_of_an_elevation_axis_that_slides_states_its_elevation_error(tmp_path):
    from reports import summary
    from tests.models.test_elevation import AXIS_40M_EL

    path = tmp_path / "el40.toml"
    path.write_text(AXIS_40M_EL)
    ctx40 = Context(Options(config=path, out=tmp_path / "out", rate=0.02 * MDEG, quick=True),
                    progress=lambda s: None)
    assert not ctx40.needed  # the 40-m axis slides steadily at 0.02 mdeg/s
    body = summary.summary(ctx40).body
    assert "*Axis:* elevation of 40-m elevation" in body
    assert "maximum\nelevation error is" in body and "cross-elevation" not in body
