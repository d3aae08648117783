"""
Stick-slip of a spring-pulled mass, and a dither that frees it
==============================================================

The reference simulator takes any continuous plant that follows the
:doc:`plant convention <../conventions>`. Here: a 2 t mass on a 50 kN/m spring whose
far end is dragged at 1 mm/s, with a force input for a dither. States: spring end
``s``, position ``x``, velocity ``v``. The input named ``friction`` is what the law
drives; the output named ``velocity`` is what it reads.
"""

import control as ct
import numpy as np

from toolkit.friction.dither import Dither
from toolkit.friction.karnopp import Karnopp
from toolkit.simulation.simulator import simulate, simulate_batch

m, k = 2000.0, 5e4  # kg, N/m
plant = ct.ss(
    [[0, 0, 0], [0, 0, 1], [k / m, -k / m, 0]],
    [[0, 1, 0], [0, 0, 0], [1 / m, 0, 1 / m]],
    [[0, 1, 0], [0, 0, 1], [k, -k, 0]], 0,
    inputs=["friction", "drive_rate", "dither"],
    outputs=["position", "velocity", "spring_force"], states=["s", "x", "v"])
law = Karnopp(Tc=200.0, Ts=250.0, vc=1e-7)  # N, N, m/s

plain = simulate(plant, law, 20.0, dt=1e-3, inputs={"drive_rate": 1e-3})
print(f"without dither: stuck {plain.stuck_fraction(10, 20):.3f} of 10-20 s, "
      f"spring force p-p {plain.peak_to_peak('spring_force', 10, 20):.1f} N")
fig = plain.plot(["position", "velocity", "spring_force", "friction"])

# %%
# In stick-slip the spring force rises to the stiction level ``Ts`` and falls, in the
# slip, to ``2 Tc - Ts``. A 30 Hz dither force (ramped in over 2 s) keeps the mass
# moving.
shaken = simulate(plant, law, 20.0, dt=1e-3,
                  inputs={"drive_rate": 1e-3, "dither": Dither(400.0, 30.0, ramp=2.0)})
print(f"with a 400 N dither: stuck {shaken.stuck_fraction(10, 20):.3f}, "
      f"spring force p-p {shaken.peak_to_peak('spring_force', 10, 20):.1f} N")
fig_dither = shaken.plot(["velocity", "spring_force", "friction"])

# %%
# Many cases at once: 16 dither amplitudes on both cores, window statistics only (no
# time series kept).
amplitudes = np.linspace(0.0, 800.0, 16)
cases = [{"inputs": {"drive_rate": 1e-3, "dither": Dither(a, 30.0, ramp=2.0)}}
         for a in amplitudes]
summary = simulate_batch(plant, cases, 20.0, dt=1e-3, friction=law, summary=(10.0, 20.0))
for a, pp in zip(amplitudes, summary.peak_to_peak("spring_force"), strict=True):
    print(f"dither {a:6.1f} N: spring force p-p {pp:6.1f} N")
