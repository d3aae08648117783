"""Axis files shared by the tests: partial 70-m and 34-m class axes on the built-in base.

Both give their own drive chain and servo (truck stiffness, loop corners, elevation
coupling): their behaviour is theirs, not the built-in GBT-like model's calibration."""

#: the compliant drive chain and servo these axes share (and other tests' axes on the
#: built-in base that keep their own), not the built-in model's
OWN_DRIVES = """truck_stiffness = "5e8 N m/rad"
rate_integral = "0.08 Hz"
position_bandwidth = "0.18 Hz"
mode_elevation_gain = [1.882, 3.1367, -1.882, 0.6273]
"""

#: a 70-m class azimuth axis with a 200 Hz servo, given only where it differs from the
#: built-in model, in the units a person writes
AXIS_70M = """name = "70-m azimuth"
base = "gbt"
[parameters]
moving_mass = "2.7e6 kg"
track_radius = { value = "19.8 m", provenance = "measured", source = "site drawing" }
gear_stiffness = "8e4 kN m/rad"
sample_rate = "200 Hz"
""" + OWN_DRIVES


#: a 34-m class axis (light, fast servo) that slides steadily at 0.3 mdeg/s and
#: stick-slips at 0.02 mdeg/s
AXIS_34M = """name = "34-m azimuth"
base = "gbt"
[parameters]
moving_mass = "3.0e5 kg"
track_radius = "7.6 m"
gear_stiffness = "2e4 kN m/rad"
sample_rate = "100 Hz"
""" + OWN_DRIVES
