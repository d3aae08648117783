import math

import numpy as np
import pytest

from toolkit.core import units
from toolkit.friction.karnopp import Karnopp


def test_quantity_parsing_to_si():
    assert units.parse_quantity("0.3mdeg/s", "rate") == pytest.approx(0.3e-3 * math.pi / 180)
    assert units.parse_quantity("30 Hz", "frequency") == 30.0
    assert units.parse_quantity("50000lb-in", "torque") == pytest.approx(5649.1, rel=1e-4)


@pytest.mark.parametrize("text", ["0.3", "0.3furlong/s", "0.3mdeg", "abc"])
def test_quantity_parsing_rejects(text):
    with pytest.raises(ValueError, match="rate"):
        units.parse_quantity(text, "rate", name="rate")


def test_karnopp_law_branches():
    law = Karnopp(Tc=1.0, Ts=1.25, vc=1e-3)
    assert law(0.5) == -1.0 and law(-0.5) == 1.0
    assert law(0.0, Td=0.7) == -0.7          # stuck: balances the applied torque
    assert law(0.0, Td=-3.0) == 1.25         # stuck: capped at stiction
    np.testing.assert_array_equal(law(np.array([2e-3, -2e-3]), 0.0), [-1.0, 1.0])


def test_karnopp_from_rolling_eq2_eq3():
    law = Karnopp.from_rolling(mu=0.0015, wheel_radius=0.5, normal_force=1e6, a=1.2)
    assert law.Tc == pytest.approx(750.0)
    assert law.Ts == pytest.approx(900.0)


@pytest.mark.parametrize("kw, name", [
    (dict(Tc=-1.0, Ts=1.0, vc=1e-3), "Tc"),
    (dict(Tc=1.0, Ts=0.5, vc=1e-3), "Ts"),
    (dict(Tc=1.0, Ts=1.2, vc=0.0), "vc"),
    (dict(Tc=float("nan"), Ts=1.2, vc=1e-3), "Tc"),
])
def test_karnopp_rejects(kw, name):
    with pytest.raises(ValueError, match=name):
        Karnopp(**kw)
