"""The feedback sign of the friction input: a plant that receives +F(v) (and subtracts
the friction itself) gives, with ``feedback=1``, the verdict and numbers of the same loop
written in the toolkit's convention (the input receives T = -F(v))."""

from __future__ import annotations

import numpy as np
import pytest
from test_limitcycle_loops import cubic, numbers

from tests.lazy import ct, deferred
from toolkit.analysis.limitcycle import predict_limit_cycle
from toolkit.core.checks import ParameterError
from toolkit.friction.karnopp import Karnopp
from toolkit.models.examples import pid_mass

# subclasses of python-control's nonlinearity: imported on a test's first call
CoulombFriction = deferred("toolkit.friction", "CoulombFriction")


def assert_same(a, b, label):
    """Same verdict and numbers to 1e-12: the two computations differ only by the
    sign flip, an exact operation (NaN, for numbers a method does not give, on both)."""
    assert (a.exists, a.stable, a.motion) == (b.exists, b.stable, b.motion), label
    na, nb = numbers(a), numbers(b)
    assert na.keys() == nb.keys(), label
    for k in na:
        np.testing.assert_allclose(nb[k], na[k], rtol=1e-12, atol=0, equal_nan=True,
                                   err_msg=f"{label}: {k}")


def negated(plant):
    """The same loop with its friction input entering with the opposite sign."""
    i = list(plant.input_labels).index("friction")
    B, D = np.array(plant.B), np.array(plant.D)
    B[:, i] *= -1
    D[:, i] *= -1
    return ct.ss(plant.A, B, plant.C, D, inputs=list(plant.input_labels),
                 outputs=list(plant.output_labels))


@pytest.mark.parametrize("method", ["exact", "df"])
def test_relay_of_cubic_lag_in_either_convention(method):
    law = CoulombFriction(1.0)
    ref = predict_limit_cycle(cubic(), law, method=method)
    got = predict_limit_cycle(negated(cubic()), law, method=method, feedback=1)
    assert ref.exists
    assert_same(ref, got, f"relay {method}")


def test_stick_slip_hunting_in_either_convention():
    law = Karnopp(0.5, 0.8, 1e-7)
    ref = predict_limit_cycle(pid_mass(), law, inputs={"setpoint": 1.0})
    got = predict_limit_cycle(negated(pid_mass()), law, inputs={"setpoint": 1.0}, feedback=1)
    assert ref.exists and ref.events_per_period == 2
    assert_same(ref, got, "pid mass")


def test_the_wrong_convention_is_a_different_loop():
    """Not a no-op: the relay loop taken with the other sign has no cycle of this kind."""
    law = CoulombFriction(1.0)
    ref = predict_limit_cycle(cubic(), law, method="df")
    flipped = predict_limit_cycle(cubic(), law, method="df", feedback=1)
    assert ref.exists and not (flipped.exists and flipped.period == pytest.approx(ref.period))


@pytest.mark.parametrize("bad", [0, 2, True, "negative", -1.5])
def test_bad_feedback_is_refused_by_name(bad):
    with pytest.raises(ParameterError, match="feedback") as e:
        predict_limit_cycle(cubic(), CoulombFriction(1.0), feedback=bad)
    assert e.value.parameter == "feedback"
