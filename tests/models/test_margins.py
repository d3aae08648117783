"""Margins only for a loop that closes stably: an unstable axis gets its verdict, the
unstable closed-loop poles and the loop that goes unstable, never a margin."""

from __future__ import annotations

import math

import numpy as np
import pytest

from tests.example_axes import AXIS_34M
from toolkit.models.margins import Margins, describe_poles, loop_margins
from toolkit.models.telescope import from_toml, gbt, gbt_soft_drive

MARGIN_FIELDS = ("rate_gain_margin", "rate_phase_margin", "rate_crossover",
                 "position_gain_margin", "position_phase_margin", "position_crossover",
                 "min_damping")

#: the margins of the GBT-like axis with compliant drives (the built-in model of that
#: time) and of the 34-m axis as they were computed before the stability verdict was
#: added (they must not move)
BEFORE = {
    "gbt_soft_drive": (math.inf, 79.44253180500338, 0.4269425608593086, 7.752647437323452,
            51.08480497284612, 0.2024195353648984, 0.023782087865520173),
    "34m": (math.inf, 75.77518976756535, 0.31278405499365064, 2.5273366889008866,
            43.63627220965496, 0.2281884976829719, 0.020050404322499143),
}

#: a 34-m class axis (not the GBT's structure) whose position loop is too fast
AXIS_34M_FAST = AXIS_34M.replace('name = "34-m azimuth"', 'name = "34-m fast"').replace(
    'position_bandwidth = "0.18 Hz"', 'position_bandwidth = "2 Hz"')


@pytest.fixture(scope="module")
def axis34(tmp_path_factory):
    path = tmp_path_factory.mktemp("axes") / "a34.toml"
    path.write_text(AXIS_34M)
    return from_toml(path)


@pytest.fixture(scope="module")
def fast34(tmp_path_factory):
    path = tmp_path_factory.mktemp("axes") / "fast34.toml"
    path.write_text(AXIS_34M_FAST)
    return from_toml(path)


def _unstable_eigs(model):
    p = np.linalg.eigvals(model.plant.A)
    return np.sort_complex(p[p.real >= 0])


def test_stable_margins_unchanged(axis34):
    for name, model in (("gbt_soft_drive", gbt_soft_drive()), ("34m", axis34)):
        m = model.margins()
        assert m.stable and m.unstable_loop is None and m.instability is None
        assert m.unstable_poles.size == 0
        # to 1e-12: the crossover is a root found by iteration, whose last digit moves
        # with the BLAS and LAPACK builds (measured: one unit in the 16th digit)
        for k, want in zip(MARGIN_FIELDS, BEFORE[name], strict=True):
            got = getattr(m, k)
            assert got == want or abs(got - want) <= 1e-12 * abs(want), (name, k, got, want)


@pytest.mark.parametrize("build, over", [
    (gbt_soft_drive, {"position_bandwidth": 50.0}), (gbt, {"position_bandwidth": 3.0}),
    (gbt, {"rate_bandwidth": 20.0}), (gbt, {"position_integral": 1.0})])
def test_unstable_gbt_variants_have_no_margins(build, over):
    model = build(**over)
    m = model.margins()
    assert not m.stable
    for k in MARGIN_FIELDS:
        assert getattr(m, k) is None, k
    # the poles listed are numpy's eigenvalues of the closed loop with Re >= 0
    want = _unstable_eigs(model)
    got = np.sort_complex(m.unstable_poles)
    assert want.size > 0 and got.shape == want.shape
    assert np.all(np.abs(got - want) <= 1e-9 * np.abs(want))
    # the rate loop closed alone is stable: the position loop's closure breaks it
    assert m.unstable_loop == "position"
    text = repr(m)
    assert "UNSTABLE" in text and "unstable: poles" in text
    assert "margin" not in text.replace("Margins of", "") and "crossover" not in text
    assert "damping" not in text


def test_fifty_hz_position_loop_poles_and_text():
    """A 50 Hz position loop on the axis with compliant drives: its drive modes near
    11-20 Hz go unstable (the stiff drives of the built-in model keep it stable)."""
    m = gbt_soft_drive(position_bandwidth=50.0).margins()
    # 9.2 +- 30.5j rad/s: 4.86 Hz, growing 9.2 1/s
    assert m.instability == ("closing the position loop (the rate loop alone is stable): "
                             "unstable poles 9.2 +- 30.5j rad/s (4.86 Hz, growing 9.2 1/s)")


def test_non_gbt_axis_unstable(fast34):
    m = fast34.margins()
    assert not m.stable and m.unstable_loop == "position"
    assert all(getattr(m, k) is None for k in MARGIN_FIELDS)
    want = _unstable_eigs(fast34)
    got = np.sort_complex(m.unstable_poles)
    assert np.all(np.abs(got - want) <= 1e-9 * np.abs(want))


def test_rate_loop_alone_poles_are_the_open_position_limit():
    """The rate loop closed alone: the poles of the whole loop as the position gains go
    to zero (less the encoder integral's and the common angle's poles near zero)."""
    alone = np.sort_complex(gbt()._rate_loop_poles())
    weak = np.linalg.eigvals(gbt(position_bandwidth=1e-9)._A)
    weak = np.sort_complex(weak[np.abs(weak) > 1e-3])
    assert alone.shape == weak.shape
    assert np.all(np.abs(alone - weak) <= 1e-6 * np.abs(alone))
    assert np.all(alone.real < 0)


def test_unstable_rate_loop_names_the_rate_loop():
    f = np.logspace(-1, 1, 50)
    L = 2.0 / (2j * np.pi * f)
    bad = np.array([0.5 + 3j, 0.5 - 3j, -1.0])
    m = loop_margins(f, L, L, bad, bad)
    assert m.unstable_loop == "rate" and not m.stable
    assert all(getattr(m, k) is None for k in MARGIN_FIELDS)
    assert "closing the rate loop (position loop open)" in m.instability
    # stable as a whole but the rate loop alone is not: no margins for either loop
    good = np.array([-1.0 + 2j, -1.0 - 2j])
    m = loop_margins(f, L, L, good, bad)
    assert m.stable and m.unstable_loop == "rate" and m.rate_gain_margin is None
    assert m.position_gain_margin is None and "rate loop closed alone" in m.instability
    m = loop_margins(f, L, L, good, good)
    assert m.instability is None and m.rate_phase_margin == pytest.approx(90.0, abs=0.1)


def test_describe_poles():
    assert describe_poles([]) == "none"
    text = describe_poles([2.0, 0.5 + 2 * np.pi * 3j, 0.5 - 2 * np.pi * 3j])
    assert text == ("2 rad/s (0 Hz, growing 2 1/s); 0.5 +- 18.8j rad/s (3 Hz, growing "
                    "0.5 1/s)")


def test_margins_still_a_keyword_dataclass():
    m = Margins(1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 0.1, np.array([-1.0 + 0j]))
    assert m.stable and m.unstable_poles.size == 0 and m.unstable_loop is None
