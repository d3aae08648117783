"""The document's small pieces of text: numbers and units that never break or misround,
ratios never taken against a numerically zero error, counts that agree with their verb,
a parameter also shown as the axis file wrote it, and the design chart titled with its
axis."""

from __future__ import annotations

import numpy as np

from reports import markup, sections, snippets
from tests.lazy import LazyModule
from toolkit.core.units import DEG, MDEG
from toolkit.models.schema import Parameter

#: the figures' module (with matplotlib), imported when a test first draws
figs = LazyModule("toolkit.plotting.figures")


def test_a_number_and_its_unit_are_one_box():
    assert markup.num(0.356 * DEG, "deg/s", factor=DEG) == "#box[0.356 deg/s]"
    assert markup.plain(markup.num(2.5e-7 * MDEG, "mdeg", factor=MDEG)) == "2.5 × 10−7 mdeg"
    assert markup.num(3.0) == "3"  # no unit, no box


def test_rounding_carries_into_the_exponent():
    # 9.9996e8 to three digits is 1 × 10^9 (never "10 × 10^8"), and so at every power
    assert markup.fmt(9.9996e8, 3) == "1 × 10#super[9]"
    assert markup.fmt(9.99996e-6, 3) == "1 × 10#super[−5]"
    assert markup.fmt(999.96, 3) == "1000" and markup.fmt(0.099996, 3) == "0.1"
    assert markup.fmt(1.2345e9, 3) == "1.23 × 10#super[9]"


def test_ratios_against_a_numerically_zero_error_are_not_taken():
    big, tiny = 0.5 * MDEG, 8e-17 * MDEG  # the sliding axis's undithered error
    assert snippets.negligible(tiny) and not snippets.negligible(1e-3 * MDEG)
    assert snippets.compare(tiny, big) == "— (numerically zero)"
    assert snippets.compare(big, tiny) == "— (numerically zero)"
    assert snippets.compare(big, big / 706) == "706~×"
    assert snippets.compare(big / 3, big) == "3~× larger"


def test_a_count_agrees_with_its_verb():
    assert snippets.plural(1, "is", "are") == "1 is"
    assert snippets.plural(4, "is", "are") == "4 are"
    assert snippets.plural(0, "is", "are") == "0 are"


def test_a_parameter_is_also_shown_as_the_file_wrote_it():
    feet = Parameter(17.98, "m", "none", "measured", origin="axis.toml", given="59 ft")
    shown = sections._param_value(feet)
    assert shown.startswith("#box[17.98 m]") and "(file: 59 ft)" in shown
    # in the unit shown, or inherited from the base, it is not repeated
    kg = Parameter(2.5e6, "kg", "none", "measured", origin="axis.toml", given="2.5e6 kg")
    assert "file:" not in sections._param_value(kg)
    base = Parameter(17.98, "m", "none", "assumed", origin="base gbt.toml", given="59 ft")
    assert "file:" not in sections._param_value(base)
    inertia = Parameter(9.987e8, "kg m^2", "azimuth", "assumed", origin="axis.toml",
                        given="2.37e10 lb ft^2")
    assert "(file: 2.37e10 lb ft²)" in sections._param_value(inertia)


def test_the_design_chart_is_titled_with_its_axis():
    a = np.geomspace(0.05, 5, 6) * DEG
    f = np.geomspace(20, 200, 5)
    e = np.outer(f, a) * 1e-9
    title = "Design chart, 64-m azimuth, sine dither at 0.02 mdeg/s"
    fig = figs.fig_design_chart(a, f, e, title=title)
    assert fig._suptitle is not None and fig._suptitle.get_text() == title
    assert figs.fig_design_chart(a, f, e)._suptitle is None  # no title unless asked
