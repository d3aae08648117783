"""The elevation axis kind: the built-in 100-m class example and an axis of another size."""

import math

import numpy as np
import pytest

from toolkit.analysis.limitcycle import predict_limit_cycle
from toolkit.core.units import MDEG
from toolkit.design.selection import select_dither
from toolkit.errors import ParameterError
from toolkit.models import elevation
from toolkit.models.elevation import elevation100, from_toml, load_axis
from toolkit.models.telescope import TelescopeModel, gbt

#: a 40-m class elevation axis: lighter, stiffer, four pinions, two modes
AXIS_40M_EL = """name = "40-m elevation"
kind = "elevation"
base = "elevation100"
[parameters]
elevating_mass = "4.0e5 kg"
elevation_inertia = { value = "8e7 kg m^2", provenance = "measured", source = "FE model" }
bull_gear_radius = "6 m"
pinions = 4
unbalance_offset = "5 cm"
elevation = "30 deg"
mode_frequency = ["3.5 Hz", "7 Hz"]
mode_damping = [0.02, 0.02]
mode_participation = [0.3, 0.1]
mode_encoder_gain = [0.05, 0.02]
mode_elevation_gain = [1.3, -0.5]
mode_cross_elevation_gain = [0.1, 0.05]
rate_bandwidth = "0.8 Hz"
position_bandwidth = "0.3 Hz"
"""


@pytest.fixture(scope="module")
def axis40(tmp_path_factory):
    p = tmp_path_factory.mktemp("el") / "el40.toml"
    p.write_text(AXIS_40M_EL)
    return p


def test_builtin_example_is_an_elevation_plant_with_its_provenance():
    m = elevation100()
    assert isinstance(m, TelescopeModel) and m.kind == "elevation"
    assert m.plant_matrices.error_output == "elevation_error"
    assert m.plant.output_labels[1] == "elevation_error"
    # every parameter says where it comes from
    assert all(p.provenance in ("published", "assumed") and p.note for p in m.params.values())
    # the bearing friction law: Tc = mu r m g at the elevation axis
    v = {k: p.value for k, p in m.params.items()}
    assert m.friction.Tc == pytest.approx(v["mu"] * v["bearing_radius"] * v["elevating_mass"]
                                          * v["gravity"], rel=1e-12)
    assert m.margins().stable


def test_gravity_unbalance_biases_the_drives_and_stiffens_negatively():
    m = elevation100()
    v = {k: p.value for k, p in m.params.items()}
    mgr = v["elevating_mass"] * v["gravity"] * v["unbalance_offset"]
    n_p = v["bull_gear_radius"] / v["pinion_radius"]
    assert m.gravity_bias == pytest.approx(mgr * math.cos(v["elevation"]) / (8 * n_p), rel=1e-12)
    # the linearised unbalance is the one term that moves with the elevation: the
    # difference of two models' A is exactly the negative spring on the rigid structure
    other = m.with_values(elevation=math.radians(80.0))
    dA = other._A - m._A
    Js = v["elevation_inertia"]
    expected = mgr * (math.sin(math.radians(80.0)) - math.sin(v["elevation"])) / Js
    assert dA[5, 4] == pytest.approx(expected, rel=1e-9)
    assert np.count_nonzero(np.abs(dA) > 1e-15 * np.abs(m._A).max()) == 1


def test_steady_state_error_free_and_mesh_carries_the_friction():
    m = elevation100()
    rate = 0.3 * MDEG
    x = m.steady_state(rate)
    y = m.plant_matrices.C @ x + m.plant_matrices.D @ np.array([-m.friction.Tc, rate, 0.0])
    out = dict(zip(m.plant_matrices.outputs, y, strict=True))
    assert out["velocity"] == pytest.approx(rate, rel=1e-9)
    # integral action: no encoder error; the beam keeps the static flexure of the
    # structure under the friction torque, sum (elevation - encoder gain) q_i
    assert abs(out["encoder_error"]) < 1e-9 * rate
    q = x[6::2]
    gain = (np.array(m.params["mode_elevation_gain"].value)
            - np.array(m.params["mode_encoder_gain"].value))
    assert out["elevation_error"] == pytest.approx(float(gain @ q), rel=1e-9)
    # the meshes carry the Coulomb friction, shared by the pinions (pinion coordinate),
    # less the gravity spring's torque at the structure's small static offset
    spring = m.gravity_stiffness * x[4] / (m.drives * m.pinion_ratio)
    assert out["pinion_torque"] == pytest.approx(m.pinion_friction[0] - spring, rel=1e-9)
    assert abs(spring) < 1e-6 * m.pinion_friction[0]


def test_design_minimises_the_elevation_error():
    m = elevation100()
    d = select_dither(m, rate=0.03 * MDEG)
    assert d.feasible and d.error_output == "elevation_error"
    assert d.predicted_error == d.predicted_elevation_error
    # the built-in example stick-slips at 0.03 mdeg/s (a rate an elevation axis passes
    # near meridian transit), so it needs the dither
    assert d.needed is True
    assert "minimum predicted elevation error" in d.reason


def test_limit_cycle_below_onset_and_sliding_above():
    m = elevation100()
    slow = predict_limit_cycle(m, rate=0.03 * MDEG)
    fast = predict_limit_cycle(m, rate=0.1 * MDEG)
    assert slow.exists and slow.period > 0
    assert not fast.exists


def test_own_axis_file_loads_by_kind_and_keeps_base_values(axis40):
    m = load_axis(axis40)
    base = elevation100()
    assert m.kind == "elevation" and m.name == "40-m elevation"
    assert m.drives == 4 and len(m.params["mode_frequency"].value) == 2
    assert m.params["elevation_inertia"].provenance == "measured"
    assert m.params["mu"].value == base.params["mu"].value
    assert m.params["mu"].origin.startswith("base ")
    assert m.margins().stable
    d = select_dither(m, rate=0.03 * MDEG)
    assert d.feasible and d.error_output == "elevation_error"
    # the structure constraint reads this axis's own highest mode, 7 Hz
    assert d.mode_frequency == pytest.approx(7.0)


def test_azimuth_files_still_load_as_azimuth():
    from toolkit.models.schema import GBT_TOML

    m = load_axis(GBT_TOML)
    assert type(m) is TelescopeModel
    assert m.plant_matrices.error_output == ""
    assert m.plant_matrices.C.tobytes() == gbt().plant_matrices.C.tobytes()


@pytest.mark.parametrize("body, key", [
    ('elevation = 45', "elevation"),            # an angle without its unit
    ('pinions = 2.5', "pinions"),
    ('gear_damping = 1.2', "gear_damping"),
    ('track_radius = "32 m"', "track_radius"),  # an azimuth key
    ('mode_frequency = ["2 Hz"]', "mode_frequency"),  # one list shorter than the others
])
def test_bad_elevation_input_names_the_key(tmp_path, body, key):
    p = tmp_path / "bad.toml"
    p.write_text(f'name = "x"\nkind = "elevation"\nbase = "elevation100"\n[parameters]\n{body}\n')
    with pytest.raises(ParameterError) as exc:
        from_toml(p)
    assert key in str(exc.value)


def test_template_loads_as_it_stands(tmp_path):
    p = tmp_path / "starter.toml"
    p.write_text(elevation.template())
    m = from_toml(p)
    base = elevation100()
    assert m.name == "my elevation axis"
    assert np.array_equal(m._A, base._A)


def test_azimuth_loader_refuses_an_elevation_file_naming_kind():
    from toolkit.models.telescope import from_toml as azimuth

    with pytest.raises(ParameterError) as exc:
        azimuth(elevation.ELEVATION_TOML)
    assert exc.value.parameter == "kind"


def test_an_azimuth_file_may_say_its_kind(tmp_path):
    p = tmp_path / "az.toml"
    p.write_text('name = "GBT-like azimuth"\nkind = "azimuth"\nbase = "gbt"\n[parameters]\n')
    assert np.array_equal(load_axis(p)._A, gbt()._A)


def test_the_example_file_states_what_its_numbers_give():
    # the reasons in data/elevation100.toml quote the drive's locked mode and motor speed
    m = elevation100()
    locked = math.sqrt(m.stiffnesses["gear"] / m.inertias["motor"]) / (2 * math.pi)
    assert f"{locked:.1f} Hz" == "4.0 Hz" and "at 4.0 Hz" in m.params["gear_stiffness"].note
    rpm = math.radians(18.0 / 60.0) * m.value("gear_ratio") * m.pinion_ratio * 60 / (2 * math.pi)
    assert rpm == pytest.approx(900.0, rel=1e-12) and "900 rpm" in m.params["gear_ratio"].note
    # 3e6 kg at a 26 m radius of gyration, within 2 %
    assert m.value("elevation_inertia") == pytest.approx(3.0e6 * 26.0**2, rel=0.02)


def test_exact_limit_cycle_matches_the_reference_simulation():
    # the exact stick-slip orbit of the built-in example at 0.03 mdeg/s against the
    # reference simulator's settled cycle at 1 ms: the period to within the resolution of
    # reading the stick onsets at the 1 ms samples (each onset up to a sample late, so a
    # difference up to two samples, and half a sample for the simulator's own period),
    # the p-p elevation error to 0.2 % (measured: onsets 6.287, 6.289 and 6.290 s apart
    # against 6.2877 s, p-p 5e-4 apart)
    m = elevation100()
    rate = 0.03 * MDEG
    lc = predict_limit_cycle(m, rate=rate)
    res = m.track(rate, duration=55.0)  # settled from 30 s on (multiplier 0.156)
    t, stuck = np.asarray(res.t), np.asarray(res.stuck)
    onsets = t[1:][stuck[1:] & ~stuck[:-1] & (t[1:] > 30.0)]
    assert len(onsets) >= 3
    assert np.all(np.abs(np.diff(onsets) - lc.period) <= 2.5e-3)
    pp = res.peak_to_peak("elevation_error", 30.0, 55.0)
    assert pp == pytest.approx(lc.peak_to_peak["elevation_error"], rel=2e-3)
    # the elevation error is the axis's: the cross-coupling is far smaller
    assert lc.peak_to_peak["cross_elevation_error"] < 0.01 * lc.peak_to_peak["elevation_error"]
