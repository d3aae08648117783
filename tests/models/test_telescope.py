"""The GBT-like azimuth model: structure of the plant, parameters, linear loop, bad input."""

from __future__ import annotations

import math
import tomllib

import numpy as np
import pytest

from tests.lazy import ct
from toolkit.core.units import DEG, LBF_IN, MDEG
from toolkit.models import telescope
from toolkit.models.schema import GBT_TOML, INPUTS, OUTPUTS, SCHEMA
from toolkit.models.telescope import from_toml, gbt, gbt_soft_drive


@pytest.fixture(scope="module")
def model():
    return gbt()


def test_plant_signals(model):
    P = model.plant
    assert isinstance(P, ct.StateSpace)
    assert list(P.input_labels) == list(INPUTS)
    assert list(P.output_labels) == list(OUTPUTS)
    iv, jf = P.output_labels.index("velocity"), P.input_labels.index("friction")
    # relative degree one from friction to the wheel rate, no feedthrough
    assert P.D[iv, jf] == 0.0
    assert (P.C @ P.B)[iv, jf] > 0.0
    assert np.all(P.D == 0.0)


def test_every_parameter_documented(model):
    assert set(model.params) == set(SCHEMA)
    for name, p in model.params.items():
        assert p.provenance in ("published", "assumed", "calibrated"), name
        assert p.coordinate in ("azimuth", "wheel", "motor", "none"), name
        assert p.unit, name
        assert len(p.note) > 10, f"{name} has no source or reason"
    # the published facts
    assert model.params["moving_mass"].provenance == "published"
    assert model.params["track_radius"].value == 32.0
    assert model.params["vc"].value == pytest.approx(0.67 * MDEG, rel=1e-15)


def test_friction_from_eq_2_3(model):
    v = {k: p.value for k, p in model.params.items()}
    Tc = v["mu"] * v["wheel_radius"] * v["moving_mass"] * v["gravity"]
    assert model.friction.Tc == pytest.approx(Tc, rel=1e-15)
    assert model.friction.Ts == pytest.approx(v["a"] * Tc, rel=1e-15)
    assert 0.0012 <= v["mu"] <= 0.002 and 1.2 <= v["a"] <= 1.3  # published ranges
    # the paper's check: friction below 5642 N m (50,000 lb-in) at the pinion
    Tc_pinion, Ts_pinion = model.pinion_friction
    assert Ts_pinion < 50_000 * LBF_IN
    assert model.wheel_ratio == pytest.approx(32.0 / v["wheel_radius"], rel=1e-15)


def test_linear_loop_stable_with_margins(model):
    m = model.margins()
    assert m.stable
    assert np.all(np.linalg.eigvals(model.plant.A).real < 0)
    # a well-damped design: 6 dB gain margin and 40 deg phase margin on both loops,
    # and no closed-loop pole with less than 1 % damping
    assert m.rate_gain_margin > 2.0 and m.rate_phase_margin > 40.0
    assert m.position_gain_margin > 2.0 and m.position_phase_margin > 40.0
    assert m.min_damping > 0.01
    assert m.position_crossover < m.rate_crossover


def test_steady_state_is_equilibrium(model):
    r = 0.3 * MDEG
    x = model.steady_state(r)
    u = np.array([-model.friction.Tc, r, 0.0])
    dx = model.plant.A @ x + model.plant.B @ u
    assert np.max(np.abs(dx)) < 1e-12 * max(1.0, np.max(np.abs(x)))
    y = model.plant.C @ x
    out = dict(zip(OUTPUTS, y, strict=True))
    # every rate at the commanded one, no pointing error, pinion carries Coulomb friction
    assert out["velocity"] == pytest.approx(model.wheel_ratio * r, rel=1e-9)
    assert abs(out["encoder_error"]) < 1e-12
    assert abs(out["cross_elevation_error"]) < 1e-12
    assert out["pinion_torque"] == pytest.approx(model.friction.Tc / model.drives, rel=1e-9)


def test_constant_rate_states_bounded(model):
    """Relative coordinates: under a constant rate the friction-free response settles."""
    r = 1.0 * MDEG
    resp = ct.forced_response(model.linear_loop()[:, "rate"], T=np.linspace(0, 200, 4001),
                              U=r)
    x_end = resp.states[:, -1]
    x_ss = np.linalg.solve(model.plant.A, -model.plant.B[:, 1] * r)
    assert np.allclose(x_end, x_ss, rtol=1e-6, atol=1e-9 * np.abs(x_ss).max())


def test_overrides_and_unknown_key():
    m = gbt(mu=0.002, a=1.3)
    assert m.friction.ratio == pytest.approx(1.3)
    assert m.params["mu"].value == 0.002
    with pytest.raises(ValueError, match="nope"):
        gbt(nope=1.0)
    with pytest.raises(ValueError, match="gear_damping"):
        gbt(gear_damping=1.0)
    with pytest.raises(ValueError, match="azimuth_inertia"):
        gbt(azimuth_inertia=-1.0)


def test_commanded_angle(model):
    t = np.array([0.0, 10.0])
    assert model.commanded_angle(t, 0.3 * MDEG)[1] == pytest.approx(3 * MDEG)
    assert model.commanded_angle(t, 0.3 * MDEG, coordinate="wheel")[1] == pytest.approx(
        3 * MDEG * model.wheel_ratio)


# ---------------------------------------------------------------- from_toml bad input
def _write(tmp_path, table):
    lines = []
    for key, entry in table.items():
        lines.append(f"[{key}]")
        for k, v in entry.items():
            if isinstance(v, str):
                lines.append(f'{k} = "{v}"')
            else:
                lines.append(f"{k} = {v!r}")
    path = tmp_path / "model.toml"
    path.write_text("\n".join(lines) + "\n")
    return path


@pytest.fixture()
def table():
    with open(GBT_TOML, "rb") as fh:
        return tomllib.load(fh)


def test_from_toml_roundtrip(tmp_path, table, model):
    m = from_toml(_write(tmp_path, table))
    assert np.array_equal(m.plant.A, model.plant.A)


def test_from_toml_units_converted(tmp_path, table):
    table["vc"] = dict(table["vc"], value=0.67e-3, unit="deg/s")
    table["elevation"] = dict(table["elevation"], value=math.pi / 4, unit="rad")
    m = from_toml(_write(tmp_path, table))
    assert m.friction.vc == pytest.approx(0.67 * MDEG, rel=1e-12)
    assert m.params["elevation"].value == pytest.approx(45 * DEG, rel=1e-12)


@pytest.mark.parametrize("key, change, match", [
    ("bogus", {"value": 1.0, "unit": "1", "coordinate": "none", "provenance": "assumed"},
     "bogus"),
    ("azimuth_inertia", {"value": -4e9}, "azimuth_inertia"),
    ("wheel_inertia", {"value": 0.0}, "wheel_inertia"),
    ("gear_stiffness", {"value": -1.0}, "gear_stiffness"),
    ("truck_stiffness", {"value": -5e8}, "truck_stiffness"),
    ("gear_damping", {"value": 1.0}, "gear_damping"),
    ("truck_damping", {"value": -0.1}, "truck_damping"),
    ("mode_damping", {"value": [0.02, 1.5, 0.02, 0.02]}, r"mode_damping\[1\]"),
    ("mode_frequency", {"value": [1.0, 2.0]}, "same length"),
    ("mu", {"unit": "kg"}, "mu"),
    ("vc", {"unit": "mdeg"}, "vc"),
    ("mu", {"provenance": "guessed"}, "mu.provenance"),
    ("mu", {"coordinate": "sky"}, "mu.coordinate"),
])
def test_from_toml_bad(tmp_path, table, key, change, match):
    table[key] = dict(table.get(key, {}), **change)
    with pytest.raises(ValueError, match=match):
        from_toml(_write(tmp_path, table))


def test_from_toml_missing_unit(tmp_path, table):
    del table["azimuth_inertia"]["unit"]
    with pytest.raises(ValueError, match="azimuth_inertia.*unit"):
        from_toml(_write(tmp_path, table))


def test_from_toml_missing_key(tmp_path, table):
    del table["gear_ratio"]
    with pytest.raises(ValueError, match="gear_ratio"):
        from_toml(_write(tmp_path, table))


def test_from_toml_not_a_file(tmp_path):
    with pytest.raises(ValueError, match="path"):
        from_toml(tmp_path / "absent.toml")


def test_loop_responses_against_python_control(model):
    """The rate-loop and position-loop responses behind margins(), against the same loops
    assembled independently with python-control from the closed-loop plant: the rate loop
    broken at the motor torque, the position loop at the position-PI output."""
    P = model.plant
    labels = list(P.state_labels)
    iE, iZ, iWm = (labels.index(k) for k in ("position_integral", "rate_integral",
                                               "motor_rate"))
    Kv, Kvi = model.gains["rate_p"], model.gains["rate_i"]
    Kp, Kpi = model.gains["position_p"], model.gains["position_i"]
    Jm, n = model.inertias["motor"], model.wheel_ratio
    mech = [i for i in range(P.nstates) if i not in (iE, iZ)]
    # Recover the mechanics: remove the motor-torque terms the controller put in row iWm.
    A = P.A.copy()
    tm = np.zeros(P.nstates)
    tm[iWm] = -Kv
    tm[iZ] = Kvi
    tm[iE] = Kv * n * Kpi
    enc = P.C[list(P.output_labels).index("encoder_error")]
    tm -= Kv * n * Kp * enc
    A[iWm] -= tm / Jm
    G = ct.ss(A[np.ix_(mech, mech)], (np.eye(P.nstates)[mech, iWm] / Jm)[:, None],
              np.vstack([np.eye(P.nstates)[iWm, mech], enc[mech]]), np.zeros((2, 1)))
    f = np.array([0.01, 0.2, 1.0, 3.0, 7.0, 30.0])
    s = 2j * np.pi * f
    g = np.array([G(x) for x in s])[:, :, 0]  # python-control's own evaluation
    c_rate = Kv + Kvi / s
    ref_rate = c_rate * g[:, 0]
    ref_pos = (Kp + Kpi / s) * n * c_rate * g[:, 1] / (1 + ref_rate)
    L_rate, L_pos = model.loop_responses(f)
    # the same rational functions evaluated by two linear solves: agreement to rounding
    assert np.allclose(L_rate, ref_rate, rtol=1e-9, atol=0)
    assert np.allclose(L_pos, ref_pos, rtol=1e-9, atol=0)


def _response_30hz(model) -> tuple[float, float, dict]:
    """Amplitudes of the friction-free loop's response to the paper's dither (0.18 deg/s,
    30 Hz): wheel rate, rigid-dish rate (rad/s) and every output."""
    P = model.plant
    s = 2j * np.pi * 30.0
    x = np.linalg.solve(s * np.eye(P.nstates) - P.A, P.B[:, 2]) * (0.18 * DEG)
    lab = list(P.state_labels)
    wheel, dish = abs(x[lab.index("wheel_rate")]), abs(x[lab.index("structure_rate")])
    return wheel, dish, dict(zip(P.output_labels, np.abs(P.C @ x), strict=True))


def test_dither_reaches_the_dish_through_the_stiff_drives(model):
    """The paper's explanation on the built-in model, as a property of the friction-free
    loop at 30 Hz: the 0.18 deg/s dither moves the wheels at over 5 x the slow wheel rate
    of 0.3 mdeg/s tracking (9.4 x: they reverse every cycle), puts over 2 x the stiction
    torque on each pinion (breakaway in both directions), and the stiff truck
    attachment carries the motion to the dish (its rate above half the wheels'), so the
    beam's linear leakage is the size of the paper's dithered errors: within 2 x of
    0.08 mdeg cross-elevation (0.044 mdeg) and of 0.014 mdeg elevation (0.0142 mdeg), the
    bands of the calibration's targets."""
    wheel, dish, out = _response_30hz(model)
    assert wheel > 5 * model.wheel_ratio * 0.3 * MDEG
    assert dish > wheel / 2
    assert 0.5 <= out["cross_elevation_error"] / (0.08 * MDEG) <= 2.0
    assert 0.5 <= out["elevation_error"] / (0.014 * MDEG) <= 2.0
    assert out["pinion_torque"] > 2 * model.pinion_friction[1]


def test_compliant_drives_move_wheels_not_dish():
    """On the variant with compliant drives (gbt_soft_drive) the local wheel-truck mode
    lies below 30 Hz: the dither moves the wheels at 20 x the slow wheel rate, the rigid
    dish 50 x less than the wheels, the beam by under 0.001 mdeg, and puts about 3 x the
    stiction torque on each pinion: the dish is isolated from the dither, which is why
    that variant's dithered errors are far below the paper's."""
    soft = gbt_soft_drive()
    wheel, dish, out = _response_30hz(soft)
    assert wheel > 10 * soft.wheel_ratio * 0.3 * MDEG
    assert dish < wheel / 20
    assert out["cross_elevation_error"] < 0.001 * MDEG
    assert out["elevation_error"] < 0.001 * MDEG
    assert out["pinion_torque"] > 2 * soft.pinion_friction[1]


def test_user_model_with_other_modes(tmp_path, table):
    """A user's file with two modes and other drives builds and stays consistent."""
    for key in ("mode_frequency", "mode_damping", "mode_participation", "mode_encoder_gain",
                "mode_cross_elevation_gain", "mode_elevation_gain"):
        table[key] = dict(table[key], value=table[key]["value"][:2])
    table["wheels"] = dict(table["wheels"], value=8)
    m = from_toml(_write(tmp_path, table))
    assert m.plant.nstates == 12
    assert m.drives == 8
    assert m.margins().stable
    x = m.steady_state(1.0 * MDEG)
    y = dict(zip(m.plant.output_labels, m.plant.C @ x, strict=True))
    assert y["pinion_torque"] == pytest.approx(m.friction.Tc / 8, rel=1e-9)


@pytest.mark.parametrize("kw, match", [
    ({"rate": float("nan")}, "rate"),
    ({"rate": 1e-6, "start": "moving"}, "start"),
    ({"rate": "fast"}, "rate"),
])
def test_track_bad_input(model, kw, match):
    with pytest.raises((ValueError, TypeError), match=match):
        model.track(**kw)


def test_pickle_roundtrip(model):
    import pickle

    m2 = pickle.loads(pickle.dumps(model))
    assert np.array_equal(m2.plant.A, model.plant.A)
    assert m2.friction == model.friction


def test_absolute_angle_from_run(model):
    r = 0.5 * MDEG
    res = model.track(r, duration=2.0, states=True)
    ang = model.absolute(res, "pinion_angle", r)
    assert np.allclose(ang, model.wheel_ratio * r * res.t + res["pinion_angle"], rtol=0,
                       atol=1e-15)
    # pinion_angle is the wheel-angle state, relative to the commanded wheel angle
    iw = list(model.plant.state_labels).index("wheel_angle")
    assert np.array_equal(res["pinion_angle"], res.states[:, iw])
    # starting at rest, the absolute pinion angle is 0 until the wheels break away
    assert ang[0] == 0.0
    with pytest.raises(ValueError, match="output"):
        model.absolute(res, "velocity", r)


def test_from_toml_invalid_syntax_and_values(tmp_path, table):
    bad = tmp_path / "broken.toml"
    bad.write_text("[mu\nvalue = 1\n")
    with pytest.raises(ValueError, match="not valid TOML"):
        from_toml(bad)
    table["gear_ratio"] = dict(table["gear_ratio"], value="large")
    with pytest.raises(TypeError, match="gear_ratio"):
        from_toml(_write(tmp_path, table))


def test_override_mode_lengths_checked():
    with pytest.raises(ValueError, match="same length"):
        gbt(mode_frequency=[1.0, 2.0])
    m = gbt(mode_frequency=[1.3, 2.0, 3.5, 8.0])
    assert m.params["mode_frequency"].provenance == "assumed"
    assert m.margins().stable


def test_one_built_in_model_and_its_compliant_variant():
    """gbt() is the built-in model (its file is the base of ``base = "gbt"``);
    gbt_dithered() is its old name, with a deprecation warning; gbt_soft_drive() differs
    from it only in the compliant drive chain and servo of the undithered calibration."""
    m = gbt()
    with pytest.warns(DeprecationWarning, match="gbt_dithered\\(\\) is now gbt\\(\\)"):
        old = telescope.gbt_dithered(mu=0.002)
    assert np.array_equal(old.plant.A, gbt(mu=0.002).plant.A) and old.name == m.name
    soft = gbt_soft_drive()
    differ = {k for k in SCHEMA if soft.params[k].value != m.params[k].value}
    assert differ == {"truck_stiffness", "gear_stiffness", "rate_integral",
                      "position_bandwidth", "mode_elevation_gain"}
    assert soft.params["truck_stiffness"].value == 5e8 and m.params["truck_stiffness"].value == 2e10
    assert soft.name == "GBT-like azimuth, compliant drives"
