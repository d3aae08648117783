"""A calibration's search never starts from a value the parameter cannot take, and a fit
that misses its targets is never written as calibrated."""

from __future__ import annotations

import tomllib

import pytest

from toolkit.calibration.optimiser import FitResult
from toolkit.calibration.targets import FreeParameter, Target
from toolkit.calibration.writer import write_calibrated
from toolkit.errors import ParameterError
from toolkit.models.telescope import from_toml, gbt


@pytest.mark.parametrize("name, bounds, where", [
    ("mu", (0.0, 0.003), "parameters.mu.bounds[0]"),       # 0 on a positive parameter
    ("mu", (-1.0, 1.0), "parameters.mu.bounds[0]"),
    ("a", (0.5, 2.0), "parameters.a.bounds[0]"),            # stiction below Coulomb
    ("gear_damping", (0.1, 1.5), "parameters.gear_damping.bounds[1]"),
])
def test_bounds_outside_the_parameters_range_are_refused(name, bounds, where):
    with pytest.raises(ParameterError) as info:
        FreeParameter(name, bounds=bounds)
    assert info.value.parameter == where
    assert str(info.value).startswith(f"{where}: {name} must")


def test_grid_values_and_scale_factors_are_checked_too():
    with pytest.raises(ParameterError, match=r"parameters.mu.values\[1\]: mu must be > 0"):
        FreeParameter("mu", values=(0.001, 0.0))
    with pytest.raises(ParameterError, match=r"parameters.mode_damping.scale\[0\]: a scale"):
        FreeParameter("mode_damping", bounds=(0.0, 2.0))
    # bounds inside the range are taken as given
    assert FreeParameter("mu", bounds=(0.0001, 0.003)).bounds == (0.0001, 0.003)


def _fit(met: bool):
    target = Target("rate_bandwidth", value=0.3465, tolerance=0.02)
    after = [0.3465 if met else 0.5]
    return FitResult(values={"mu": 0.0017}, model=gbt(), targets=[target], before=[0.4],
                     after=after, cost=0.0 if met else 1.0, evaluations=5)


@pytest.mark.parametrize("met, provenance", [(True, "calibrated"), (False, "assumed")])
def test_a_fit_that_misses_is_written_as_assumed(tmp_path, met, provenance):
    out = write_calibrated(_fit(met), out=tmp_path / "fit.toml")
    text = out.read_text()
    entry = tomllib.loads(text)["parameters"]["mu"]
    assert entry["provenance"] == provenance
    assert ("NOT all met, so the values are written as assumed" in text) == (not met)
    model = from_toml(out)  # loads as it is
    assert model.params["mu"].provenance == provenance
    assert model.params["mu"].value == 0.0017
