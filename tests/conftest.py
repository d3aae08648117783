"""Fixtures shared by the test modules: the GBT-like model and its chosen dither.

Session scope: each test process (one per pytest-xdist worker) builds them once and
hands the same objects to every module; nothing crosses a process boundary, so whether
they pickle does not matter. The tests only read them (the model keeps its parameters in
a read-only mapping; the design is a frozen dataclass).
"""

from __future__ import annotations

import pytest

from toolkit.core.units import MDEG

#: tracking rate of the paper's results (section IV), azimuth, rad/s
GBT_RATE = 0.3 * MDEG


@pytest.fixture(scope="session")
def model():
    """The GBT-like model, ``toolkit.models.telescope.gbt()`` with its defaults."""
    from toolkit.models.telescope import gbt

    return gbt()


@pytest.fixture(scope="session")
def design(model):
    """``toolkit.design.selection.select_dither(model, rate=GBT_RATE)`` (``design.rate`` holds
    it)."""
    from toolkit.design.selection import select_dither

    return select_dither(model, rate=GBT_RATE)
