"""A plant given as checked matrices (``toolkit.linear.plant.PlantMatrices``) is analysed
exactly as the ``control.StateSpace`` it stands for.

The models keep their plant as matrices so that the design and the predictors need no
python-control object; every result must be the same floats either way. Checked on the
two-mass axis and the PID-positioned mass of ``toolkit.models.examples`` (not the GBT model),
and on the 70-m axis file through the model.
"""

from __future__ import annotations

import numpy as np
import pytest

from tests.example_axes import AXIS_70M
from tests.lazy import ct
from toolkit.analysis.limitcycle import critical_rate, predict_limit_cycle
from toolkit.core.units import MDEG
from toolkit.friction.dither import Dither
from toolkit.friction.karnopp import Karnopp
from toolkit.linear.averaged import _close, as_loop, averaged_system
from toolkit.linear.plant import PlantMatrices, check_plant, plant_matrices, plant_of
from toolkit.models.examples import pid_mass, two_mass


def _with_dither(p):
    """The two-mass axis with a dither input added to its rate command."""
    B = np.hstack([p.B, p.B[:, 1:2]])
    D = np.hstack([p.D, p.D[:, 1:2]])
    return ct.ss(p.A, B, p.C, D, inputs=["friction", "rate", "dither"],
                 outputs=list(p.output_labels))


@pytest.mark.parametrize("method", ["exact", "df"])
def test_limit_cycle_is_the_same_from_matrices(method):
    plant, law, inputs = pid_mass(), Karnopp(0.5, 0.8, 1e-7), {"setpoint": 1.0}
    pm = check_plant(plant)
    for feedback in (-1, 1):
        a = predict_limit_cycle(plant, law, inputs=inputs, method=method, feedback=feedback,
                                samples=2000)
        b = predict_limit_cycle(pm, law, inputs=inputs, method=method, feedback=feedback,
                                samples=2000)
        assert (a.exists, a.motion, a.stable) == (b.exists, b.motion, b.stable)
        np.testing.assert_equal((a.period, a.amplitude, a.peak_to_peak),
                                (b.period, b.amplitude, b.peak_to_peak))
    if method == "exact":  # the mass hunts (the docs' example); compared above
        assert predict_limit_cycle(pm, law, inputs=inputs, samples=2000).exists


def test_critical_rate_accepts_matrices():
    plant, law = pid_mass(), Karnopp(0.5, 0.8, 1e-7)
    pm = check_plant(plant)
    with pytest.raises(ValueError, match="rate_input"):
        critical_rate(pm, law)  # pid_mass has no 'rate' input: named as before
    with pytest.raises(ValueError, match="rate_input"):
        critical_rate(plant, law)


def test_closed_averaged_loop_matches_python_control_feedback():
    """The averaged loop closed in numpy is python-control's positive feedback
    ``friction = k velocity + extra`` (to rounding: ct.feedback solves with I - K D)."""
    p = _with_dither(two_mass())
    loop = as_loop(p)
    K = np.zeros((len(loop.inputs), len(loop.outputs)))
    K[loop.i_f, loop.o_v] = -37.5
    ref = ct.feedback(ct.ss(loop.A, loop.B, loop.C, loop.D), K, sign=1)
    for got, want in zip(_close(loop, -37.5), (ref.A, ref.B, ref.C, ref.D), strict=True):
        np.testing.assert_allclose(got, want, rtol=1e-14, atol=1e-14 * np.abs(want).max())
    av = averaged_system(p, Karnopp(1.0, 1.3, 1e-6), Dither(0.05, 30.0), rate=1e-3)
    assert isinstance(av.matrices, PlantMatrices) and isinstance(av.sys, ct.StateSpace)
    np.testing.assert_array_equal(np.asarray(av.sys.A), av.matrices.A)
    assert list(av.sys.state_labels) == list(p.state_labels)


def test_model_from_axis_file_analyses_without_building_its_statespace(tmp_path):
    """The design of the 70-m axis from its matrices is that of its python-control
    plant, to the last bit, and never builds the python-control object."""
    from types import SimpleNamespace

    from toolkit.design.selection import select_dither
    from toolkit.models.telescope import from_toml

    path = tmp_path / "axis.toml"
    path.write_text(AXIS_70M)
    m = from_toml(path)
    assert plant_of(m) is m.plant_matrices
    rate = 0.3 * MDEG
    d = select_dither(m, rate=rate, frequencies=[30.0], sample_rate=1000.0)
    assert m._plant is None  # the design never asked for the python-control object
    as_statespace = SimpleNamespace(plant=m.plant, friction=m.friction,
                                    sample_rate=m.sample_rate, params=m.params)
    ref = select_dither(as_statespace, rate=rate, frequencies=[30.0], sample_rate=1000.0)
    assert d.feasible and d.to_dict() == ref.to_dict()


def test_matrices_that_do_not_agree_in_shape_are_refused():
    A, B, C, D = np.zeros((2, 2)), np.zeros((2, 2)), np.zeros((1, 2)), np.zeros((1, 2))
    with pytest.raises(ValueError, match="agree in shape") as info:
        plant_matrices(A, B[:1], C, D, ["friction", "rate"], ["velocity"], ["x", "v"])
    assert info.value.parameter == "plant"
    with pytest.raises(ValueError, match="agree in shape"):
        plant_matrices(A, B, C, D, ["friction"], ["velocity"], ["x", "v"])
    pm = plant_matrices(A + [[0, 1], [0, -1]], B + [[0, 0], [1, 0]], C + [[0, 1]], D,
                        ["friction", "rate"], ["velocity"], ["x", "v"])
    assert (pm.friction, pm.velocity, pm.n) == (0, 0, 2)
    with pytest.raises(ValueError, match="friction"):
        plant_matrices(A, B, C, D, ["u", "rate"], ["velocity"], ["x", "v"])
