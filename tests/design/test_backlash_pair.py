"""A counter-torqued two-drive azimuth: the design's dither keeps both meshes closed in
the exact simulation at every corner of the friction range, a dither above the design's
backlash limit opens the biased-down mesh, and the torque bound holds.

The axis (assumed values of a 25-m class azimuth, not GBT data): inertia 2e6 kg m^2,
two drives referred to the axis (1e5 and 1.3e5 kg m^2, mesh stiffness 5e8 and 4e8 N
m/rad, play 20 and 30 urad, mesh damping 2e5 N m s/rad), biases +-5e4 N m, a 2 Hz PI
rate loop on the motors' mean rate under a 0.2 Hz PI position loop; bearing friction
Tc = 2e4 N m, Ts = 3e4 N m nominal, the range 0.7 to 1.3 Tc with Ts/Tc from 1.2 to 1.8.
Without dither it sticks at 0.3 mdeg/s.
"""

from __future__ import annotations

import math
from dataclasses import replace

import pytest

from toolkit.analysis.backlash import Drive, GearedAxis, Servo, simulate_backlash
from toolkit.core.units import MDEG
from toolkit.design.backlash import drive_margins
from toolkit.design.choice import select_dither
from toolkit.errors import ParameterError
from toolkit.friction.karnopp import Karnopp

RATE = 0.3 * MDEG
TC, TS, BIAS = 2e4, 3e4, 5e4
CORNERS = [(c * TC, r * c * TC) for c in (0.7, 1.3) for r in (1.2, 1.8)]
SETTLE = 1.0  # s: the start of the tracking and of the dither, not counted


def _axis(*, limit=8e5, bias=BIAS, dither=None, coulomb=TC, stiction=TS):
    J, Jm = 2.0e6, 1.0e5
    kp = (J + 2.3 * Jm) * 2 * math.pi * 2.0
    kpp = 2 * math.pi * 0.2
    drives = (Drive(inertia=Jm, stiffness=5e8, play=2e-5, damping=2e5, bias=bias,
                    torque_limit=limit),
              Drive(inertia=1.3 * Jm, stiffness=4e8, play=3e-5, damping=2e5, bias=-bias,
                    torque_limit=limit))
    servo = Servo(kp=kp, ki=kp * 2 * math.pi * 2.0 / 4, feedback="rate", rate=RATE,
                  kpp=kpp, kip=kpp * 2 * math.pi * 0.2 / 4, dither=dither)
    return GearedAxis(drives=drives, inertia=J, servo=servo, coulomb=coulomb,
                      stiction=stiction)


@pytest.fixture(scope="module")
def design():
    axis = _axis()
    d = select_dither(axis.linear_plant(), Karnopp(TC, TS, 1e-9), rate=RATE,
                      check_need=True)
    assert d.feasible and d.needed
    return d


def _run(amplitude, frequency, corner, **kw):
    axis = _axis(dither=(amplitude, frequency), coulomb=corner[0], stiction=corner[1], **kw)
    return simulate_backlash(axis, t_end=SETTLE + 3.0)


@pytest.mark.slow
def test_designed_dither_keeps_both_meshes_closed_at_every_corner(design):
    axis = _axis()
    for corner in CORNERS:
        margins = drive_margins(axis, amplitude=design.amplitude, frequency=design.frequency,
                                coulomb=corner[0], stiction=corner[1])
        assert all(m.closed and m.within_limit for m in margins), (corner, margins)
        run = _run(design.amplitude, design.frequency, corner)
        assert run.limit is None
        assert run.times[-1] == SETTLE + 3.0
        # the friction reverses with the dither (the run is not trivially quiet): twice a
        # dither period at three corners (233-234 slips in 4 s at 29.8 Hz); at the
        # highest Coulomb torque with 1.8 x stiction, beyond the design's nominal
        # quench, the wheel is held most of the time and slips 17 times (measured)
        slips = sum(1 for k in run.kinds if k == ("slip",))
        assert slips > (2 if corner == CORNERS[-1] else 50) * (SETTLE + 3.0), (corner, slips)
        # ... and neither mesh ever leaves its flank, start-up included
        assert run.openings(0) == 0 and run.openings(1) == 0, corner


@pytest.mark.slow
def test_dither_above_the_backlash_limit_opens_the_mesh(design):
    axis = _axis()
    corner = CORNERS[0]
    margins = drive_margins(axis, amplitude=design.amplitude, frequency=design.frequency,
                            coulomb=corner[0], stiction=corner[1])
    limit = min(m.amplitude_limit for m in margins)
    weakest = min(margins, key=lambda m: m.amplitude_limit).drive
    assert design.amplitude < limit
    # the bound is an upper bound: just above it the mesh may still hold, at 1.5 x it
    # opens in every dither period
    run = _run(1.5 * limit, design.frequency, corner)
    assert run.limit is None
    assert run.openings(weakest, after=SETTLE) >= 3.0 * design.frequency
    # the other mesh, with its larger limit, holds at 1.5 x the weakest's
    other = 1 - weakest
    if 1.5 * limit < margins[other].amplitude_limit:
        assert run.openings(other, after=SETTLE) == 0


@pytest.mark.slow
def test_torque_bound_is_an_upper_bound_and_the_limit_is_reported(design):
    corner = CORNERS[-1]
    m = drive_margins(_axis(), amplitude=design.amplitude, frequency=design.frequency,
                      coulomb=corner[0], stiction=corner[1])
    peak = max(x.motor_peak for x in m)
    assert _run(design.amplitude, design.frequency, corner, limit=1.02 * peak).limit is None
    run = _run(design.amplitude, design.frequency, corner, limit=0.5 * peak)
    assert run.limit is not None and run.limit[0] < SETTLE + 3.0
    low = drive_margins(_axis(limit=0.5 * peak), amplitude=design.amplitude,
                        frequency=design.frequency, coulomb=corner[0], stiction=corner[1])
    assert not any(x.within_limit for x in low)


def test_unbiased_drives_have_no_backlash_margin_and_bad_input_is_named():
    m = drive_margins(_axis(bias=0.0), amplitude=1e-3, frequency=30.0)
    assert all(x.backlash_margin == 0.0 and not x.closed for x in m)
    with pytest.raises(ParameterError, match="frequency"):
        drive_margins(_axis(), amplitude=1e-3, frequency=0.0)
    with pytest.raises(ParameterError, match="stiction"):
        drive_margins(_axis(), amplitude=1e-3, frequency=30.0, coulomb=2.0, stiction=1.0)
    with pytest.raises(ParameterError, match="servo"):
        replace(_axis(), servo=Servo(kp=1.0, ki=0.0)).linear_plant()


@pytest.mark.slow
def test_geared_design_keeps_its_margin_or_is_refused_by_the_backlash(design):
    from toolkit.design.backlash import select_geared_dither

    law = Karnopp(TC, TS, 1e-9)
    ok = select_geared_dither(_axis(), law, rate=RATE, corners=CORNERS, margin=1.1)
    assert ok.feasible and ok.bound_by == ""
    assert ok.design.amplitude == design.amplitude  # the constraint did not bind
    assert min(m.backlash_margin for ms in ok.margins for m in ms) >= 1.1
    # a smaller bias: the design's dither breaks the bound at the high corners; capped
    # at the limit over 1.1 no dither meets the design's other targets
    weak = select_geared_dither(_axis(bias=4e4), law, rate=RATE, corners=CORNERS,
                                margin=1.1)
    assert not weak.feasible and weak.bound_by == "backlash"
    assert weak.max_amplitude < design.amplitude
    plain = drive_margins(_axis(bias=4e4), amplitude=design.amplitude,
                          frequency=design.frequency, coulomb=CORNERS[-1][0],
                          stiction=CORNERS[-1][1])
    assert min(m.backlash_margin for m in plain) < 1.0
    assert weak.max_amplitude == pytest.approx(
        min(m.amplitude_limit for m in plain) / 1.1, rel=0.02)
