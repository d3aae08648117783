"""Axis files shared by the tests: a partial 70-m class axis on the built-in base."""

#: a 70-m class azimuth axis with a 200 Hz servo, given only where it differs from the
#: built-in model, in the units a person writes
AXIS_70M = """name = "70-m azimuth"
base = "gbt"
[parameters]
moving_mass = "2.7e6 kg"
track_radius = { value = "19.8 m", provenance = "measured", source = "site drawing" }
gear_stiffness = "8e4 kN m/rad"
sample_rate = "200 Hz"
"""
