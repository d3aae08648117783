"""The meshes of an axis file's drives in a simulated run: closed under the design's
dither, the simulated dip within the design's bound, open well above the backlash limit;
and what the command line prints and writes of it."""

from __future__ import annotations

import json

import numpy as np
import pytest
from cli_helpers import run_main

from tests.models.test_drives import PAIRED
from toolkit.core.units import DEG, MDEG
from toolkit.design.drives import axis_drive_margins
from toolkit.design.selection import select_dither
from toolkit.errors import ParameterError
from toolkit.friction.dither import Dither
from toolkit.models.contacts import simulated_contacts
from toolkit.models.telescope import from_toml, gbt

RATE = 0.3 * MDEG
RUN = {"duration": 6.0}
#: the dither's ramp-in, s: switched on abruptly, its start-up transient opens the meshes
#: of this axis in the first 71 ms although the steady dither keeps them closed
RAMP = 1.0


@pytest.fixture(scope="module")
def paired_file(tmp_path_factory):
    p = tmp_path_factory.mktemp("drives") / "paired.toml"
    p.write_text(PAIRED)
    return p, from_toml(p)


@pytest.fixture(scope="module")
def paired(paired_file):
    p, m = paired_file
    d = select_dither(m, rate=RATE)
    return p, m, d, axis_drive_margins(m, amplitude=d.amplitude, frequency=d.frequency)


def _run(m, amplitude, frequency, ramp=RAMP):
    res = m.track(RATE, dither=Dither(amplitude, frequency, ramp=ramp), **RUN)
    return simulated_contacts(m, t=res.t, pinion_torque=res["pinion_torque"])


@pytest.mark.slow
def test_design_dither_keeps_meshes_closed_within_the_bound(paired):
    _, m, d, ms = paired
    cs = _run(m, d.amplitude, d.frequency)
    assert [c.name for c in cs] == ["east", "west"] and all(c.closed for c in cs)
    for c, x in zip(cs, ms, strict=True):
        # the design's bound: |s Tg| <= bias / margin, so the simulated torque on the flank
        # never falls below 1 - 1/margin of the bias (an upper bound: the run dips less)
        assert c.static == x.bias
        assert c.margin >= 1.0 - 1.0 / x.backlash_margin - 1e-9


@pytest.mark.slow
def test_a_dither_well_above_the_backlash_limit_opens_a_mesh(paired):
    _, m, d, ms = paired
    over = 4.0 * min(x.amplitude_limit for x in ms)
    cs = _run(m, over, d.frequency)
    assert any(not c.closed for c in cs)
    first = [c for c in cs if not c.closed][0]
    # the steady dither opens it, again and again, to the end of the run
    assert first.openings > 10 and first.last_open > RUN["duration"] - 0.1
    assert first.margin < 0.0
    # the design's dither switched on abruptly opens the meshes in its start-up only
    abrupt = _run(m, d.amplitude, d.frequency, ramp=0.0)
    assert any(not c.closed for c in abrupt)
    assert all(c.last_open < 0.1 for c in abrupt if not c.closed)


def test_lumped_drive_gives_none_and_bad_traces_are_refused(paired_file):
    _, m = paired_file
    assert simulated_contacts(gbt(), t=[0.0, 1.0], pinion_torque=[1.0, 2.0]) is None
    with pytest.raises(ParameterError) as exc:
        simulated_contacts(m, t=[0.0, 1.0, 2.0], pinion_torque=[1.0, 2.0])
    assert exc.value.parameter == "pinion_torque"
    with pytest.raises(ParameterError):
        simulated_contacts(m, t=[0.0, 1.0], pinion_torque=[1.0, np.nan])
    # a sign change of the gear torque that stays within the bias: closed; a reversal
    # larger than the bias: open, at the first sample past zero
    share = m.drive_arrangement.share(0)
    bias = float(m.drive_arrangement.groups[0].bias.value)
    tg = np.array([0.0, -0.5, 0.5, -0.5]) * bias / share / m.drives
    assert simulated_contacts(m, t=[0.0, 1.0, 2.0, 3.0], pinion_torque=tg)[0].closed
    c = simulated_contacts(m, t=[0.0, 1.0, 2.0, 3.0], pinion_torque=3 * tg)[0]
    assert c.first_open == 1.0 and c.last_open == 3.0 and c.openings == 2
    assert c.margin == pytest.approx(-0.5)


@pytest.mark.slow
def test_simulate_prints_and_writes_the_contacts(paired, capsys):
    p, m, d, _ = paired
    argv = ["simulate", "--config", str(p), "--rate", "0.3mdeg/s", "--amplitude",
            f"{d.amplitude / DEG!r}deg/s", "--frequency", f"{d.frequency!r}Hz",
            "--duration", "3s", "--window", "2s", "3s"]
    status, out, err = run_main(argv, capsys)
    assert status == 0, err
    assert "east: mesh OPENS" in out and "--ramp 1s" in out
    argv += ["--ramp", "1s"]
    status, out, err = run_main(argv, capsys)
    assert status == 0, err
    assert "east: mesh closed throughout" in out and "west: mesh closed throughout" in out
    assert "--ramp 1s" not in out
    status, out, err = run_main([*argv, "--json"], capsys)
    data = json.loads(out)
    assert [c["name"] for c in data["drive_contacts"]] == ["east", "west"]
    assert data["units"]["static"] == "N m" and data["units"]["first_open"] == "s"
    assert all(c["first_open"] is None for c in data["drive_contacts"])
