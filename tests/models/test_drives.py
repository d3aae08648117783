"""Drives in axis files (``[[drives]]``): read with units and provenance, checked by
name, the lumped model unchanged bit for bit without them (and with one plain group),
the margins' bound consistent with its amplitude limit, and ``dither config check``
showing the arrangement, biases and margins.

The paired axis is invented (not GBT data): a 5e6 kg azimuth on the built-in base with
two groups of 8 drives, 4.5e8 and 4e8 N m/rad, 3 mdeg of play, biases +-4e4 N m and
motors limited to 4e5 N m at the pinion.
"""

from __future__ import annotations

import json

import numpy as np
import pytest

from tests.cli_helpers import assert_usage_error, run_main
from tests.example_axes import AXIS_34M, AXIS_70M
from toolkit.core.units import MDEG
from toolkit.design.drives import axis_drive_margins, drive_report
from toolkit.design.selection import select_dither
from toolkit.errors import ParameterError
from toolkit.models.telescope import from_toml, gbt

#: one pytest-xdist worker runs this module (tests/conftest.py): two tests read the
#  weak-bias design of the ``weak_bias`` fixture
ONE_WORKER = True

PAIRED = """name = "70-m azimuth, paired drives"
base = "gbt"

[parameters]
moving_mass = "5e6 kg"

[[drives]]
name = "east"
count = 8
backlash = { value = "3 mdeg", provenance = "measured", source = "feeler gauge" }
bias = "4e4 N m"
pair = "west"
torque_limit = "4e5 N m"

[[drives]]
name = "west"
count = 8
gear_stiffness = "4e8 N m/rad"
backlash = "3 mdeg"
bias = "-4e4 N m"
pair = "east"
torque_limit = "4e5 N m"
"""

ONE_GROUP = """
[[drives]]
name = "all"
count = 16
backlash = "2 mdeg"
torque_limit = "1e6 N m"
"""


def _write(tmp_path, text, name="axis.toml"):
    p = tmp_path / name
    p.write_text(text)
    return p


def _same_plant(a, b):
    for x, y in zip((a.plant.A, a.plant.B, a.plant.C, a.plant.D),
                    (b.plant.A, b.plant.B, b.plant.C, b.plant.D), strict=True):
        assert np.array_equal(np.asarray(x), np.asarray(y))
    assert a.friction.Tc == b.friction.Tc and a.friction.Ts == b.friction.Ts


@pytest.mark.parametrize("text", [None, AXIS_70M, AXIS_34M])
def test_one_plain_group_is_the_lumped_drive_bit_for_bit(tmp_path, text):
    plain = gbt() if text is None else from_toml(_write(tmp_path, text, "plain.toml"))
    body = 'name = "GBT-like azimuth"\nbase = "gbt"\n' if text is None else text
    grouped = from_toml(_write(tmp_path, body + ONE_GROUP, "grouped.toml"))
    assert plain.drive_arrangement is None and grouped.drive_arrangement is not None
    _same_plant(plain, grouped)
    a = select_dither(plain, rate=0.3 * MDEG)
    b = select_dither(grouped, rate=0.3 * MDEG)
    assert (a.amplitude, a.frequency, a.waveform) == (b.amplitude, b.frequency, b.waveform)


def test_paired_groups_are_read_with_units_provenance_and_shares(tmp_path):
    m = from_toml(_write(tmp_path, PAIRED))
    arr = m.drive_arrangement
    east, west = arr.groups
    assert east.backlash.value == pytest.approx(3 * MDEG, rel=1e-15)
    assert east.backlash.provenance == "measured" and west.backlash.provenance == "assumed"
    assert east.gear_stiffness.value == 4.5e8 and west.gear_stiffness.value == 4e8
    # the lumped gear is the drives' total: its mean per drive, origin "drives"
    assert m.params["gear_stiffness"].value == pytest.approx((8 * 4.5e8 + 8 * 4e8) / 16)
    assert m.params["gear_stiffness"].origin.startswith("drives")
    assert m.stiffnesses["gear"] == pytest.approx(8 * 4.5e8 + 8 * 4e8, rel=1e-15)
    assert sum(g.count * arr.share(i) for i, g in enumerate(arr.groups)) == \
        pytest.approx(1.0, rel=1e-15)
    assert arr.share(0) / arr.share(1) == pytest.approx(4.5 / 4.0, rel=1e-15)


def test_margins_bound_meets_its_own_amplitude_limit(tmp_path):
    m = from_toml(_write(tmp_path, PAIRED))
    d = select_dither(m, rate=0.3 * MDEG)
    ms = axis_drive_margins(m, amplitude=d.amplitude, frequency=d.frequency)
    assert all(x.closed and x.within_limit for x in ms)
    for x in ms:
        # at the amplitude limit the bound equals the bias (margin 1), above it is not
        # closed; likewise the torque limit
        at = axis_drive_margins(m, amplitude=x.amplitude_limit, frequency=d.frequency)
        assert at[x.drive].backlash_margin == pytest.approx(1.0, rel=1e-9)
        t = axis_drive_margins(m, amplitude=x.torque_amplitude_limit, frequency=d.frequency)
        assert t[x.drive].torque_margin == pytest.approx(1.0, rel=1e-9)
    over = axis_drive_margins(m, amplitude=1.1 * min(x.amplitude_limit for x in ms),
                              frequency=d.frequency)
    assert not all(x.closed for x in over)
    # the stiffer group carries more of the gear torque: the smaller margin
    assert ms[0].backlash_margin < ms[1].backlash_margin
    rep = drive_report(m, amplitude=d.amplitude, frequency=d.frequency)
    assert rep.closed and rep.backlash_margin == min(x.backlash_margin for x in ms)


def test_a_linear_bias_schedule_lowers_the_margin(tmp_path):
    sched = PAIRED.replace('pair = "west"\n', 'pair = "west"\nbias_schedule = "linear"\n'
                                              'bias_release = "2e6 N m"\n')
    m0, m1 = from_toml(_write(tmp_path, PAIRED, "a.toml")), from_toml(
        _write(tmp_path, sched, "b.toml"))
    kw = {"amplitude": 0.01, "frequency": 90.0}
    a, b = axis_drive_margins(m0, **kw), axis_drive_margins(m1, **kw)
    u = a[0].motor_peak - 4e4  # the servo torque bound of one drive
    assert b[0].bias == pytest.approx(4e4 * (1 - u / 2e6), rel=1e-12)
    assert b[0].backlash_margin < a[0].backlash_margin
    assert b[1].backlash_margin == a[1].backlash_margin  # the partner keeps its bias


@pytest.mark.parametrize(("edit", "name"), [
    (("count = 8", "count = 7"), "drives"),
    (('pair = "east"', 'pair = "north"'), "drives[1].pair"),
    (('"-4e4 N m"', '"4e4 N m"'), "drives[0].bias"),
    (('backlash = "3 mdeg"', "backlash = 5e-5"), "drives[1].backlash"),
    (('backlash = "3 mdeg"', 'backlash = "3 N m"'), "drives[1].backlash"),
    (('pair = "east"', 'pair = "east"\nspeed = 1'), "drives[1].speed"),
    (('pair = "east"', 'pair = "east"\nbias_schedule = "linear"'), "drives[1].bias_release"),
    (('torque_limit = "4e5 N m"\n\n', 'torque_limit = "-1 N m"\n\n'),
     "drives[0].torque_limit"),
])
def test_bad_drives_are_refused_by_name(tmp_path, edit, name):
    text = PAIRED.replace(*edit)
    assert text != PAIRED
    with pytest.raises(ParameterError) as exc:
        from_toml(_write(tmp_path, text))
    assert exc.value.parameter == name, str(exc.value)


def test_config_check_shows_drives_and_margins(tmp_path, capsys):
    p = _write(tmp_path, PAIRED)
    status, out, err = run_main(["config", "check", "--config", str(p)], capsys)
    assert status == 0, err
    assert "drives (axis.toml): 16 drives: east x8 (paired with west)" in out
    assert "backlash 3 mdeg, bias 4e+04 N m, torque limit 4e+05 N m" in out
    assert "east: backlash margin" in out and "torque margin" in out
    status, out, err = run_main(["config", "check", "--config", str(p), "--json"], capsys)
    data = json.loads(out)
    dr = data["drives"]
    assert [g["name"] for g in dr["groups"]] == ["east", "west"]
    assert dr["groups"][0]["provenance"]["backlash"] == "measured"
    m = from_toml(p)
    d = select_dither(m, rate=0.3 * MDEG)
    ms = axis_drive_margins(m, amplitude=d.amplitude, frequency=d.frequency)
    assert dr["margins"][0]["backlash_margin"] == ms[0].backlash_margin
    assert dr["margins"][1]["torque_margin"] == ms[1].torque_margin
    assert data["units"]["drives.groups.backlash"] == "rad"
    # a file without drives: no drive lines, no key
    q = _write(tmp_path, AXIS_70M, "plain.toml")
    status, out, _ = run_main(["config", "check", "--config", str(q)], capsys)
    assert status == 0 and "drives (" not in out
    status, out, _ = run_main(["config", "check", "--config", str(q), "--json"], capsys)
    assert "drives" not in json.loads(out)


def test_config_check_names_a_bad_drive_on_one_line(tmp_path, capsys):
    p = _write(tmp_path, PAIRED.replace('pair = "east"', 'pair = "north"'))
    status, out, err = run_main(["config", "check", "--config", str(p)], capsys)
    assert_usage_error(status, out, err, "drives[1].pair", "north")


def test_template_documents_drives_and_still_loads(tmp_path):
    from toolkit.models.starter import template

    text = template()
    assert "# [[drives]]" in text and "#   backlash = " in text and "#   bias = " in text
    # uncommented, the example loads with its pair
    body = text.replace("# [[drives]]", "[[drives]]")
    lines = []
    inside = False
    for line in body.splitlines():
        if line == "[[drives]]":
            inside = True
        elif inside and line.startswith("#   ") and " = " in line:
            line = line[4:]
        lines.append(line)
    m = from_toml(_write(tmp_path, "\n".join(lines)))
    assert m.drive_arrangement.paired and m.drive_arrangement.count == 16


def test_a_groups_own_friction_enters_the_lumped_law_by_its_count(tmp_path):
    text = PAIRED.replace('pair = "west"\n', 'pair = "west"\nmu = 0.001\n').replace(
        'pair = "east"\n', 'pair = "east"\nmu = { value = 0.002, provenance = "measured" }\n')
    m = from_toml(_write(tmp_path, text))
    base = from_toml(_write(tmp_path, PAIRED, "base.toml"))
    assert m.params["mu"].value == pytest.approx(0.0015, rel=1e-15)
    assert m.params["mu"].origin.startswith("drives")
    assert m.friction.Tc == pytest.approx(base.friction.Tc, rel=1e-12)  # mean of 1 and 2
    lopsided = from_toml(_write(tmp_path, text.replace("mu = 0.001", "mu = 0.0015"),
                                "lop.toml"))
    assert lopsided.friction.Tc == pytest.approx(base.friction.Tc * 0.00175 / 0.0015,
                                                 rel=1e-12)
    with pytest.raises(ParameterError, match="mu range"):
        from_toml(_write(tmp_path, text.replace('[parameters]\n', '[parameters]\nmu = '
                                                '{ min = 0.0012, max = 0.002 }\n'), "r.toml"))


ELEVATION_PAIRED = """name = "100-m elevation, paired pinions"
kind = "elevation"
base = "elevation100"

[[drives]]
name = "left"
count = 4
backlash = "2 mdeg"
bias = "3000 N m"
pair = "right"
torque_limit = "2e4 N m"

[[drives]]
name = "right"
count = 4
backlash = "2 mdeg"
bias = "-3000 N m"
pair = "left"
torque_limit = "2e4 N m"
"""


@pytest.mark.slow
def test_an_elevation_file_has_drives_preloaded_by_gravity(tmp_path, capsys):
    from toolkit.models.elevation import elevation100
    from toolkit.models.elevation import from_toml as elevation_file

    plain = elevation100()
    one = elevation_file(_write(tmp_path, 'name = "100-m class elevation"\nkind = '
                                          '"elevation"\nbase = "elevation100"\n[[drives]]\n'
                                          'count = 8\nbacklash = "2 mdeg"\n', "one.toml"))
    _same_plant(plain, one)  # one plain group: the lumped drive, bit for bit
    m = elevation_file(_write(tmp_path, ELEVATION_PAIRED))
    assert m.drive_arrangement.count == 8
    kw = {"amplitude": 1e-3, "frequency": 24.0}
    left, right = axis_drive_margins(m, **kw)
    # the static torque of each mesh is its bias plus the gravity preload
    assert left.bias == pytest.approx(3000.0 + m.gravity_bias, rel=1e-15)
    assert right.bias == pytest.approx(-3000.0 + m.gravity_bias, rel=1e-15)
    assert left.backlash_margin > right.backlash_margin  # gravity helps the left flank
    assert left.backlash_margin == pytest.approx(left.bias / left.mesh_demand, rel=1e-15)
    # without a counter-torque bias gravity alone holds the meshes on one flank
    free = elevation_file(_write(tmp_path, ELEVATION_PAIRED.replace('bias = "3000 N m"\n', "")
                                 .replace('bias = "-3000 N m"\n', "").replace(
                                     'pair = "right"\n', "").replace('pair = "left"\n', ""),
                                 "free.toml"))
    a, _ = axis_drive_margins(free, **kw)
    assert a.bias == free.gravity_bias and a.backlash_margin == pytest.approx(
        free.gravity_bias / a.mesh_demand, rel=1e-15)
    for edit, name in (((("count = 4", "count = 3"),), "drives"),
                       ((('backlash = "2 mdeg"\nbias = "-3000', 'mu = 0.002\nbacklash = "2 '
                          'mdeg"\nbias = "-3000'),), "drives")):
        text = ELEVATION_PAIRED
        for e in edit:
            text = text.replace(*e)
        with pytest.raises(ParameterError) as exc:
            elevation_file(_write(tmp_path, text, "bad.toml"))
        assert exc.value.parameter == name
    status, out, err = run_main(["config", "check", "--config",
                                 str(tmp_path / "axis.toml")], capsys)
    assert status == 0, err
    # motors limited to 2e4 N m cannot take any dither that meets the design's targets
    assert "gravity preload 866.8 N m per drive" in out
    assert "no feasible dither at 0.3 mdeg/s within the drives' limits" in out
    strong = _write(tmp_path, ELEVATION_PAIRED.replace("2e4 N m", "2e6 N m").replace(
        '"3000 N m"', '"2e4 N m"').replace('"-3000 N m"', '"-2e4 N m"'), "strong.toml")
    status, out, err = run_main(["config", "check", "--config", str(strong)], capsys)
    assert status == 0, err
    assert "left: backlash margin" in out and "right: backlash margin" in out


@pytest.fixture(scope="module")
def weak_bias(tmp_path_factory):
    """The paired-drive file on the GBT mass with a weak bias (2.5e4 N m), its model
    and its drive-capped design, made once for the tests that read them."""
    from toolkit.design.drives import select_for_drives

    text = PAIRED.replace('moving_mass = "5e6 kg"\n', "").replace("4e4 N m", "2.5e4 N m")
    path = _write(tmp_path_factory.mktemp("weak"), text, "w.toml")
    model = from_toml(path)
    return path, model, select_for_drives(model, rate=0.3 * MDEG)


def test_the_design_of_a_file_with_drives_keeps_within_their_limits(tmp_path, weak_bias):
    from toolkit.design.drives import select_for_drives

    gbt_mass = PAIRED.replace('moving_mass = "5e6 kg"\n', "")
    m = from_toml(_write(tmp_path, gbt_mass, "ok.toml"))
    ok = select_for_drives(m, rate=0.3 * MDEG)
    plain = select_dither(m, rate=0.3 * MDEG)
    assert ok.safe and ok.bound_by == ""
    assert (ok.design.amplitude, ok.design.frequency) == (plain.amplitude, plain.frequency)
    # a weaker bias: the lumped design's dither would open the meshes; capped at the
    # backlash limit over 1.1 the design moves (0.287 deg/s at 73.3 Hz) and keeps them
    _, weak_m, weak = weak_bias
    lumped = select_dither(weak_m, rate=0.3 * MDEG)
    before = axis_drive_margins(weak_m, amplitude=lumped.amplitude,
                                frequency=lumped.frequency)
    assert min(x.backlash_margin for x in before) < 1.0
    assert weak.safe and weak.bound_by == "backlash" and weak.design.feasible
    assert weak.design.amplitude <= weak.max_amplitude < lumped.amplitude
    after = axis_drive_margins(weak_m, amplitude=weak.design.amplitude,
                               frequency=weak.design.frequency)
    assert all(x.closed and x.within_limit for x in after)
    assert all(weak.design.amplitude <= x.amplitude_limit / 1.1 * (1 + 1e-12) for x in after)
    with pytest.raises(ParameterError, match="drive_margin"):
        select_for_drives(m, rate=0.3 * MDEG, drive_margin=1.0)
    with pytest.raises(ParameterError, match="drives"):
        select_for_drives(gbt(), rate=0.3 * MDEG)


def test_dither_select_of_a_file_with_drives_is_the_capped_design(capsys, weak_bias):
    p, _, capped = weak_bias
    d = capped.design
    status, out, err = run_main(["select", "--config", str(p), "--json"], capsys)
    assert status == 0, err
    data = json.loads(out)
    assert data["amplitude"] == d.amplitude and data["frequency"] == d.frequency
    assert "drive" in data["binding"]
