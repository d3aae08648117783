"""The plant convention check shared by the simulator, the linear loop and the
limit-cycle predictor (toolkit.linear.plant.check_plant)."""

import numpy as np
import pytest

from tests.lazy import ct
from toolkit.analysis.limitcycle import predict_limit_cycle
from toolkit.friction.karnopp import Karnopp
from toolkit.linear.averaged import LinearLoop
from toolkit.linear.plant import FRICTION, VELOCITY, PlantMatrices, PlantTypeError, check_plant
from toolkit.simulation.simulator import discretize


def wheel(D=None, A=None, dt=None):
    """A damped wheel on a spring: states (angle, rate); inputs friction, rate command."""
    A = [[0.0, 1.0], [-4.0, -2.0]] if A is None else A
    B = [[0.0, 0.0], [1.0, 3.0]]
    C = [[1.0, 0.0], [0.0, 1.0]]
    D = np.zeros((2, 2)) if D is None else D
    args = (A, B, C, D) if dt is None else (A, B, C, D, dt)
    return ct.ss(*args, inputs=["rate", "friction"], outputs=["angle", "velocity"],
                 states=["theta", "omega"], name="wheel")


def test_good_plant_is_split():
    p = wheel()
    pm = check_plant(p)
    assert isinstance(pm, PlantMatrices)
    assert (pm.friction, pm.velocity, pm.exogenous) == (1, 1, (0,))
    assert pm.inputs[pm.friction] == FRICTION and pm.outputs[pm.velocity] == VELOCITY
    assert pm.inputs == ("rate", "friction") and pm.outputs == ("angle", "velocity")
    assert pm.states == ("theta", "omega") and pm.name == "wheel" and pm.n == 2
    for got, want in ((pm.A, p.A), (pm.B, p.B), (pm.C, p.C), (pm.D, p.D)):
        assert got.dtype == np.float64
        np.testing.assert_array_equal(got, want)
    # copies: changing the returned matrices leaves the plant alone
    pm.A[0, 0] = 99.0
    assert p.A[0, 0] == 0.0


def test_feedthrough_from_exogenous_inputs_is_allowed():
    D = np.zeros((2, 2))
    D[1, 0] = 0.5  # rate -> velocity: a dither added at the law's input
    assert check_plant(wheel(D=D)).D[1, 0] == 0.5


# each rejection: (plant, exception, pattern naming the parameter, the value and what
# is allowed); the parameter is called "model_or_plant" here to see that it is used
BAD = {
    "not a StateSpace": (lambda: ct.tf([1], [1, 1]), PlantTypeError,
                         r"model_or_plant must be a control\.StateSpace .*input named "
                         r"'friction'.*output named 'velocity'.*got TransferFunction"),
    "discrete": (lambda: wheel(dt=0.01), ValueError,
                 r"model_or_plant must be continuous \(dt = 0\).*dt=0\.01"),
    "static gain": (lambda: ct.ss([], [], [], [[0.0]], inputs=["friction"],
                                  outputs=["velocity"]), ValueError,
                    "model_or_plant must have at least one state, got a static gain"),
    "NaN in A": (lambda: wheel(A=[[0.0, 1.0], [np.nan, -2.0]]), ValueError,
                 r"model_or_plant\.A must be finite, got a 2x2 matrix containing NaN"),
    "inf in D": (lambda: wheel(D=[[0.0, np.inf], [0.0, 0.0]]), ValueError,
                 r"model_or_plant\.D must be finite"),
    "no friction": (lambda: ct.ss([[-1.0]], [[1.0]], [[1.0]], [[0.0]], inputs=["torque"],
                                  outputs=["velocity"]), ValueError,
                    r"model_or_plant inputs must include exactly one named 'friction'.*"
                    r"\['torque'\]"),
    "no velocity": (lambda: ct.ss([[-1.0]], [[1.0]], [[1.0]], [[0.0]],
                                  inputs=["friction"], outputs=["speed"]), ValueError,
                    r"model_or_plant outputs must include exactly one named 'velocity'.*"
                    r"\['speed'\]"),
    "feedthrough": (lambda: wheel(D=[[0.0, 0.0], [0.0, 0.25]]), ValueError,
                    r"model_or_plant D\['velocity', 'friction'\] must be 0 \(no "
                    r"feedthrough.*got 0\.25"),
}


@pytest.mark.parametrize("case", sorted(BAD))
def test_rejection_names_parameter_value_and_allowed(case):
    make, exc, pattern = BAD[case]
    with pytest.raises(exc, match=pattern):
        check_plant(make(), name="model_or_plant")


def test_type_error_is_also_a_value_error():
    # the simulator has always raised ValueError for a non-StateSpace plant, the linear
    # analyses TypeError: the one exception is both
    with pytest.raises(TypeError):
        check_plant(np.eye(2))
    with pytest.raises(ValueError, match="plant must be a control.StateSpace"):
        check_plant(np.eye(2))


@pytest.mark.parametrize("case", sorted(BAD))
def test_every_consumer_gives_the_shared_message(case):
    """The simulator, the linear loop and the limit-cycle predictor reject a bad plant
    with the same words, since they call the same check."""
    make, exc, _ = BAD[case]
    with pytest.raises(exc) as ref:
        check_plant(make())
    fr = Karnopp(1.0, 1.3, 1e-6)
    for call in (lambda p: discretize(p, 1e-3), LinearLoop,
                 lambda p: predict_limit_cycle(p, fr)):
        with pytest.raises(exc) as err:
            call(make())
        assert str(err.value) == str(ref.value)
