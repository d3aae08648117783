"""
Hunting of a PID-positioned mass: exact orbit against simulation
================================================================

A mass positioned by a PID loop, with stiction above its Coulomb friction, hunts: it
sticks short of the set-point until the integrator has built up enough force to break
it free, overshoots and sticks again. :func:`toolkit.analysis.limitcycle.predict_limit_cycle`
finds that orbit exactly (matrix exponentials and root-finding, no time stepping), and
:func:`toolkit.analysis.limitcycle.compare_with_simulation` measures the settled cycle in the
reference simulator. The describing function, which cannot represent stiction, finds
no cycle at all here.
"""

from toolkit.analysis.limitcycle import compare_with_simulation, predict_limit_cycle
from toolkit.friction.karnopp import Karnopp
from toolkit.models.examples import pid_mass

plant = pid_mass()  # m = 1 kg, kp = 4, kd = 2, ki = 2 (SI)
law = Karnopp(Tc=0.5, Ts=0.8, vc=1e-7)  # N, N, m/s
inputs = {"setpoint": 1.0}  # m

exact = predict_limit_cycle(plant, law, inputs=inputs)
print(f"exact: exists {exact.exists}, stable {exact.stable}, period {exact.period:.4f} s, "
      f"position p-p {exact.peak_to_peak['position']:.6f} m, "
      f"stuck {exact.stuck_fraction:.3f} of the period")
print(f"       {exact.events_per_period} stick-slip events per period; {exact.reason}")

df = predict_limit_cycle(plant, law, inputs=inputs, method="df")
print(f"describing function: exists {df.exists}; {df.reason}")

# %%
# The settled simulation at dt = 1 ms, measured over its last whole orbit.
sim = compare_with_simulation(plant, law, prediction=exact, inputs=inputs)
print(f"simulated period {sim.period:.4f} s, position p-p "
      f"{sim.peak_to_peak['position']:.6f} m")
print(f"relative errors of the exact prediction: period {sim.period_error:+.1e}, "
      f"p-p {sim.peak_to_peak_error['position']:+.1e}")
fig = sim.plot(("velocity", "position"))

# %%
# Every result prints as a short summary with units (and renders as a table in a
# notebook).
print(exact)
