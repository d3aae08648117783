"""A family of azimuth axes that are not the GBT model, for the design's accuracy study.

Each member is an axis file (the format a user writes, docs/your-axis.md) on the
built-in base, a friction law (``"karnopp"``, the paper's; ``"stribeck"`` or
``"lugre"``, the variants of :mod:`toolkit.friction.laws` built from the axis) and a
tracking rate. They span 12-100 m, 100 Hz-1 kHz controller sampling, highest
structural modes from 3 to 20 Hz (lowest 1 Hz) and both sliding and stick-slip rates.
Every value is assumed: scaled from the GBT-like base by dish size (mass about
diameter^2.4, radius of gyration about a third of the diameter, fewer and smaller
wheels on small axes, stiffer and faster drives and structure), to make axes unlike
the base rather than to describe any real telescope.

``benchmarks/bench_design_family.py`` measures the design against the reference
simulator on every member; tests/design/test_design_family.py checks the figures.
"""

from __future__ import annotations

import tempfile
from dataclasses import dataclass
from pathlib import Path

from toolkit.core.units import MDEG
from toolkit.friction.laws import lugre_gbt_like, stribeck_gbt_like
from toolkit.models.telescope import from_toml, gbt, gbt_soft_drive

__all__ = ["Member", "FAMILY", "REFERENCE", "member", "build", "design"]


@dataclass(frozen=True)
class Member:
    """One axis of the family: its axis file, friction law and tracking rate."""

    key: str
    toml: str
    law: str = "karnopp"
    rate: float = 0.3 * MDEG
    note: str = ""


def _modes(freqs, damping, participation, encoder, xel, el) -> str:
    def lst(v):
        return "[" + ", ".join(f"{x:g}" for x in v) + "]"
    return (f'mode_frequency = {lst(freqs)}\nmode_damping = {lst(damping)}\n'
            f'mode_participation = {lst(participation)}\nmode_encoder_gain = {lst(encoder)}\n'
            f'mode_cross_elevation_gain = {lst(xel)}\nmode_elevation_gain = {lst(el)}\n')


def _axis(name: str, body: str, modes: str) -> str:
    return f'name = "{name}"\nbase = "gbt"\n[parameters]\n{body.strip()}\n{modes}'


#: 64-m class, 250 Hz controller (the dither frequencies up to 25 Hz), slow tracking
AXIS_64M_250HZ = _axis("64-m azimuth, 250 Hz servo", """
moving_mass = "3.0e6 kg"
track_radius = "20 m"
wheel_radius = "0.4 m"
wheels = 16
azimuth_inertia = "7.0e8 kg m^2"
wheel_inertia = "6.0e4 kg m^2"
motor_inertia = "0.2 kg m^2"
gear_ratio = 220
gear_stiffness = "6e4 kN m/rad"
truck_stiffness = "3e5 kN m/rad"
rate_bandwidth = "0.7 Hz"
rate_integral = "0.1 Hz"
position_bandwidth = "0.25 Hz"
position_integral = "0.05 Hz"
sample_rate = "250 Hz"
""", _modes([1.6, 2.5, 4.0, 6.0], [0.02] * 4, [0.5, 0.2, 0.1, 0.05],
            [0.1, 0.1, 0.05, 0.02], [1.5, -1.0, 0.8, 1.5], [1.5, 2.5, -1.5, 0.5]))

#: 20-m class, 1 kHz controller, light and fast
AXIS_20M_1KHZ = _axis("20-m azimuth, 1 kHz servo", """
moving_mass = "2.5e5 kg"
track_radius = "6 m"
wheel_radius = "0.3 m"
wheels = 4
azimuth_inertia = "6.0e6 kg m^2"
wheel_inertia = "4.0e3 kg m^2"
motor_inertia = "0.05 kg m^2"
gear_ratio = 200
gear_stiffness = "5e4 kN m/rad"
truck_stiffness = "2.5e5 kN m/rad"
rate_bandwidth = "2.0 Hz"
rate_integral = "0.3 Hz"
position_bandwidth = "0.5 Hz"
position_integral = "0.1 Hz"
sample_rate = "1000 Hz"
""", _modes([4.0, 7.0, 11.0], [0.02] * 3, [0.4, 0.2, 0.1], [0.1, 0.05, 0.02],
            [1.2, -0.8, 1.0], [1.0, 1.5, -0.8]))

#: 12-m class, 1 kHz, the stiffest structure of the family (20 Hz)
AXIS_12M_1KHZ = _axis("12-m azimuth, 1 kHz servo", """
moving_mass = "6.0e4 kg"
track_radius = "3.5 m"
wheel_radius = "0.25 m"
wheels = 4
azimuth_inertia = "9.0e5 kg m^2"
wheel_inertia = "1.0e3 kg m^2"
motor_inertia = "0.02 kg m^2"
gear_ratio = 150
gear_stiffness = "2e4 kN m/rad"
truck_stiffness = "1.5e5 kN m/rad"
rate_bandwidth = "3.0 Hz"
rate_integral = "0.5 Hz"
position_bandwidth = "0.8 Hz"
position_integral = "0.15 Hz"
sample_rate = "1000 Hz"
""", _modes([9.0, 20.0], [0.02] * 2, [0.3, 0.1], [0.05, 0.02], [1.0, 0.6], [0.8, -0.5]))

#: 34-m class, 100 Hz controller: the dither window is 9-10 Hz
AXIS_34M_100HZ = _axis("34-m azimuth, 100 Hz servo", """
moving_mass = "3.0e5 kg"
track_radius = "7.6 m"
wheel_radius = "0.35 m"
wheels = 8
azimuth_inertia = "2.0e7 kg m^2"
wheel_inertia = "6.0e3 kg m^2"
motor_inertia = "0.08 kg m^2"
gear_ratio = 200
gear_stiffness = "1.5e4 kN m/rad"
truck_stiffness = "1e5 kN m/rad"
rate_bandwidth = "1.2 Hz"
rate_integral = "0.2 Hz"
position_bandwidth = "0.3 Hz"
position_integral = "0.06 Hz"
sample_rate = "100 Hz"
""", _modes([1.0, 2.0, 3.0], [0.02] * 3, [0.5, 0.2, 0.1], [0.1, 0.05, 0.02],
            [1.4, -0.9, 0.7], [1.2, 2.0, -1.0]))

#: 70-m class, 200 Hz controller (the 70-m axis of tests/example_axes.py with softer
#: structure so that a dither fits below the sampling limit)
AXIS_70M_200HZ = _axis("70-m azimuth, 200 Hz servo", """
moving_mass = "2.7e6 kg"
track_radius = "19.8 m"
gear_stiffness = "8e4 kN m/rad"
truck_stiffness = "5e8 N m/rad"
rate_integral = "0.08 Hz"
position_bandwidth = "0.18 Hz"
sample_rate = "200 Hz"
""", _modes([1.0, 1.6, 2.8, 5.5], [0.02] * 4, [0.5, 0.2, 0.1, 0.05],
            [0.1, 0.1, 0.05, 0.02], [1.5, -1.0, 0.8, 2.0], [1.9, 3.1, -1.9, 0.6]))

#: 45-m class, 400 Hz controller
AXIS_45M_400HZ = _axis("45-m azimuth, 400 Hz servo", """
moving_mass = "1.2e6 kg"
track_radius = "12 m"
wheel_radius = "0.35 m"
wheels = 8
azimuth_inertia = "1.5e8 kg m^2"
wheel_inertia = "2.0e4 kg m^2"
motor_inertia = "0.15 kg m^2"
gear_ratio = 220
gear_stiffness = "5e4 kN m/rad"
truck_stiffness = "2e5 kN m/rad"
rate_bandwidth = "1.0 Hz"
rate_integral = "0.15 Hz"
position_bandwidth = "0.3 Hz"
position_integral = "0.06 Hz"
sample_rate = "400 Hz"
""", _modes([2.0, 3.5, 6.0], [0.02] * 3, [0.5, 0.2, 0.1], [0.1, 0.05, 0.02],
            [1.3, -0.9, 1.1], [1.4, 2.0, -0.9]))

#: 100-m class with a 500 Hz controller and the paper's high friction corner; the
#: compliant drive chain and servo of the GBT-like variant gbt_soft_drive(), not the
#: built-in model's stiff one
AXIS_100M_500HZ = _axis("100-m azimuth, 500 Hz servo", """
mu = 0.002
a = 1.3
sample_rate = "500 Hz"
rate_bandwidth = "0.6 Hz"
gear_stiffness = "1e8 N m/rad"
truck_stiffness = "5e8 N m/rad"
rate_integral = "0.08 Hz"
position_bandwidth = "0.18 Hz"
mode_elevation_gain = [1.882, 3.1367, -1.882, 0.6273]
""", "")

#: 25-m class, 1 kHz, stiff drive chain and a 15 Hz structure
AXIS_25M_1KHZ = _axis("25-m azimuth, 1 kHz servo, stiff drives", """
moving_mass = "4.0e5 kg"
track_radius = "7.5 m"
wheel_radius = "0.3 m"
wheels = 4
azimuth_inertia = "1.4e7 kg m^2"
wheel_inertia = "5.0e3 kg m^2"
motor_inertia = "0.06 kg m^2"
gear_ratio = 200
gear_stiffness = "1.5e5 kN m/rad"
truck_stiffness = "1e6 kN m/rad"
rate_bandwidth = "1.5 Hz"
rate_integral = "0.25 Hz"
position_bandwidth = "0.4 Hz"
position_integral = "0.08 Hz"
sample_rate = "1000 Hz"
""", _modes([5.0, 9.0, 15.0], [0.02] * 3, [0.4, 0.2, 0.1], [0.1, 0.05, 0.02],
            [1.2, -0.7, 0.9], [1.0, 1.4, -0.7]))

#: 15-m class, 250 Hz controller
AXIS_15M_250HZ = _axis("15-m azimuth, 250 Hz servo", """
moving_mass = "1.0e5 kg"
track_radius = "4.5 m"
wheel_radius = "0.25 m"
wheels = 4
azimuth_inertia = "2.0e6 kg m^2"
wheel_inertia = "1.5e3 kg m^2"
motor_inertia = "0.03 kg m^2"
gear_ratio = 160
gear_stiffness = "1.5e4 kN m/rad"
truck_stiffness = "1e5 kN m/rad"
rate_bandwidth = "2.0 Hz"
rate_integral = "0.3 Hz"
position_bandwidth = "0.6 Hz"
position_integral = "0.1 Hz"
sample_rate = "250 Hz"
""", _modes([3.0, 6.0], [0.02] * 2, [0.4, 0.15], [0.08, 0.03], [1.2, 0.8], [0.9, -0.6]))

#: the members: axis, law, rate
FAMILY = (
    Member("64m-250Hz", AXIS_64M_250HZ, "karnopp", 0.1 * MDEG, "slow tracking"),
    Member("20m-1kHz", AXIS_20M_1KHZ, "karnopp", 0.3 * MDEG),
    Member("20m-1kHz-slow", AXIS_20M_1KHZ, "karnopp", 0.05 * MDEG),
    Member("12m-1kHz-stribeck", AXIS_12M_1KHZ, "stribeck", 0.1 * MDEG),
    Member("34m-100Hz", AXIS_34M_100HZ, "karnopp", 0.05 * MDEG),
    Member("70m-200Hz-lugre", AXIS_70M_200HZ, "lugre", 0.1 * MDEG),
    Member("45m-400Hz-stribeck", AXIS_45M_400HZ, "stribeck", 0.2 * MDEG),
    Member("100m-500Hz", AXIS_100M_500HZ, "karnopp", 0.3 * MDEG, "the paper's high mu, a"),
    Member("25m-1kHz-stribeck", AXIS_25M_1KHZ, "stribeck", 0.1 * MDEG),
    Member("15m-250Hz-lugre", AXIS_15M_250HZ, "lugre", 0.2 * MDEG),
)

#: the built-in models, for comparison
REFERENCE = ("gbt", "gbt-soft-drive")

#: axes with a LuGre contact studied apart (not in the recorded family run): key ->
#: (the member whose axis and rate it takes, micro-slip distance at the wheel rim, m;
#: assumed, the range of :func:`toolkit.friction.laws.lugre_gbt_like`)
LUGRE_CHECKS = {"gbt-lugre-1um": ("gbt", 1e-6), "gbt-lugre-5um": ("gbt", 5e-6),
                "64m-250Hz-lugre": ("64m-250Hz", 5e-6),
                "45m-400Hz-lugre": ("45m-400Hz-stribeck", 5e-6)}


def member(key: str) -> Member:
    """The member named ``key`` (a :data:`FAMILY` key, one of :data:`REFERENCE` or of
    :data:`LUGRE_CHECKS`)."""
    if key == "gbt":
        return Member("gbt", "", "karnopp", 0.3 * MDEG)
    if key == "gbt-soft-drive":
        return Member("gbt-soft-drive", "", "karnopp", 0.3 * MDEG)
    if key in LUGRE_CHECKS:
        base = member(LUGRE_CHECKS[key][0])
        return Member(key, base.toml, "lugre", base.rate)
    for m in FAMILY:
        if m.key == key:
            return m
    raise KeyError(key)


def build(key: str):
    """``(model, law)`` of the member ``key``: the telescope model read from its axis
    file, and the friction law the simulator runs (None: the model's Karnopp law)."""
    m = member(key)
    if key in LUGRE_CHECKS:
        base, microslip = LUGRE_CHECKS[key]
        model, _ = build(base)
        return model, lugre_gbt_like(model, microslip=microslip)
    if key == "gbt":
        model = gbt()
    elif key == "gbt-soft-drive":
        model = gbt_soft_drive()
    else:
        with tempfile.TemporaryDirectory() as tmp:
            path = Path(tmp) / "axis.toml"
            path.write_text(m.toml)
            model = from_toml(path)
    law = {"karnopp": None, "stribeck": stribeck_gbt_like,
           "lugre": lugre_gbt_like}[m.law]
    return model, (None if law is None else law(model))


#: the designs :func:`design` made, by member key and options
_DESIGNS: dict = {}


def design(key: str, **options):
    """``(model, design)`` of the member ``key``: its model (:func:`build`) and
    ``select_dither(model, rate=<the member's rate>, law=<its law>, **options)``.

    Made once per test process and options: several tests read the same design (the
    64-m axis over the paper's friction range, each member's nominal design), which
    costs up to a second each time. The tests only read them (a design is a frozen
    dataclass; the model keeps its parameters in a read-only mapping). The options are
    told apart by their ``repr`` (numbers, strings, None and tuples, lists and dicts of
    them: floats print to the last digit); a design that raises is not kept.
    """
    # imported here: collecting the modules that only build the axes stays light
    from toolkit.design.selection import select_dither

    k = (key, repr(sorted(options.items())))
    if k not in _DESIGNS:
        model, law = build(key)
        _DESIGNS[k] = model, select_dither(model, rate=member(key).rate, law=law, **options)
    return _DESIGNS[k]
