"""The linear analysis under the averaged system: convention checks, frequency responses
and steady state of toolkit.linear.averaged.LinearLoop."""

from __future__ import annotations

import numpy as np
import pytest

from tests.design.test_design_plants import two_mass_plant
from tests.lazy import ct
from toolkit.linear.averaged import LinearLoop, as_loop, exogenous_vector


def _mass(c=1.0, J=2.0):
    return ct.ss([[-c / J]], [[1.0 / J, 0.5 / J]], [[1.0], [3.0]], [[0.0, 0.0], [0.0, 0.0]],
                 inputs=["friction", "dither"], outputs=["velocity", "cross_elevation_error"])


def test_freqresp_matches_python_control():
    p = two_mass_plant()
    loop = LinearLoop(p)
    w = np.array([0.3, 12.0, 188.5, 1000.0])
    H = loop.freqresp(w, ["dither", "friction"], ["velocity", "cross_elevation_error"])
    ref = ct.frequency_response(p, w)
    for a, i in enumerate(["dither", "friction"]):
        for b, o in enumerate(["velocity", "cross_elevation_error"]):
            want = ref.complex[p.output_labels.index(o), p.input_labels.index(i)]
            # both are one LU solve per frequency on an 8-state system: round-off only
            np.testing.assert_allclose(H[:, b, a], want, rtol=1e-9)


def test_steady_outputs_match_dcgain():
    p = two_mass_plant()
    loop = LinearLoop(p)
    u = exogenous_vector(loop, rate=1e-5)
    y = loop.steady_outputs(u)
    want = p.dcgain() @ u
    # the same linear solve in two forms (Schur vs direct): round-off only
    np.testing.assert_allclose(y, want, rtol=1e-8, atol=1e-12 * np.abs(want).max())


def test_steady_outputs_with_rigid_body_mode_unseen():
    # add a ramping angle state seen by no watched output (an absolute angle)
    p = two_mass_plant()
    n = p.nstates
    A = np.zeros((n + 1, n + 1))
    A[:n, :n] = p.A
    A[n, 3] = 1.0  # the wheel angle integrates the wheel rate (state 3)
    B = np.vstack([p.B, np.zeros((1, 3))])
    C = np.hstack([p.C, np.zeros((p.noutputs, 1))])
    C = np.vstack([C, np.eye(1, n + 1, n)])
    D = np.vstack([p.D, np.zeros((1, 3))])
    q = ct.ss(A, B, C, D, inputs=p.input_labels, outputs=list(p.output_labels) + ["angle"])
    loop = LinearLoop(q)
    u = exogenous_vector(loop, rate=1e-5)
    y = loop.steady_outputs(u)
    np.testing.assert_allclose(y[:p.noutputs], p.dcgain() @ u, rtol=1e-8,
                               atol=1e-12 * np.abs(p.dcgain() @ u).max())


def test_model_with_plant_attribute_is_accepted():
    class Model:
        plant = two_mass_plant()

    assert as_loop(Model()).n == 8


@pytest.mark.parametrize("make, match", [
    (lambda: ct.ss([[-1.0]], [[1.0]], [[1.0]], [[0.0]], inputs=["torque"],
                   outputs=["velocity"]), "'friction'"),
    (lambda: ct.ss([[-1.0]], [[1.0]], [[1.0]], [[0.0]], inputs=["friction"],
                   outputs=["speed"]), "'velocity'"),
    (lambda: ct.ss([[-1.0]], [[1.0]], [[1.0]], [[0.5]], inputs=["friction"],
                   outputs=["velocity"]), "feedthrough"),
    (lambda: ct.ss([[0.5]], [[1.0]], [[1.0]], [[0.0]], 0.01, inputs=["friction"],
                   outputs=["velocity"]), "continuous"),
    (lambda: ct.ss([[np.nan]], [[1.0]], [[1.0]], [[0.0]], inputs=["friction"],
                   outputs=["velocity"]), "finite"),
    (lambda: ct.ss([[0.2]], [[1.0]], [[1.0]], [[0.0]], inputs=["friction"],
                   outputs=["velocity"]), "not asymptotically stable"),
    (lambda: ct.ss([[0.0]], [[1.0]], [[1.0]], [[0.0]], inputs=["friction"],
                   outputs=["velocity"]), "not asymptotically stable"),
])
def test_plant_convention_errors_name_the_plant(make, match):
    with pytest.raises(ValueError, match=match) as err:
        LinearLoop(make())
    assert "plant" in str(err.value)


def test_plant_type_error():
    with pytest.raises(TypeError, match="plant must be a control.StateSpace"):
        LinearLoop(ct.tf([1], [1, 1]))


@pytest.mark.parametrize("kw, match", [
    ({"rate": 0.0}, "rate must be > 0"),
    ({"rate": -1e-5}, "rate must be > 0"),
    ({"inputs": {"setpoint": 1.0}}, "no input named 'setpoint'"),
    ({"inputs": {"friction": 1.0}}, "must not set 'friction'"),
    ({"inputs": {"dither": float("nan")}}, "inputs\\['dither'\\] must be finite"),
])
def test_exogenous_vector_errors(kw, match):
    with pytest.raises(ValueError, match=match):
        exogenous_vector(LinearLoop(_mass()), **kw)
