"""
The GBT-like axis without dither: the stick-slip cycle
======================================================

At the paper's tracking rate of 0.3 mdeg/s the built-in GBT-like azimuth model
(:func:`toolkit.models.telescope.gbt`) sticks and slips. The exact method predicts the settled
orbit, its stability and the fraction of time the wheels are stuck, without a long
simulation; the reference simulator shows what the paper's 35-40 s window of a run from
rest looks like. The critical rate is the tracking rate above which stick-slip from rest
stops.
"""

from toolkit.analysis.limitcycle import critical_rate, predict_limit_cycle
from toolkit.core.units import MDEG
from toolkit.models.telescope import gbt
from toolkit.plotting import figures

model = gbt()
rate = 0.3 * MDEG
lc = predict_limit_cycle(model.plant, model.friction, rate=rate)
print(f"exists {lc.exists}, stable {lc.stable}, period {lc.period:.2f} s, "
      f"{lc.events_per_period} stick-slips per period")
print(f"p-p cross-elevation error {lc.peak_to_peak['cross_elevation_error'] / MDEG:.4f} mdeg, "
      f"stuck fraction {lc.stuck_fraction:.3f}, "
      f"largest multiplier {abs(lc.multipliers[0]):.3f}")

# %%
# The describing function of the Coulomb relay cannot represent stiction: it predicts a
# different cycle and says so.
df = predict_limit_cycle(model.plant, model.friction, rate=rate, method="df")
print(f"describing function: period {df.period:.2f} s, p-p cross-elevation "
      f"{df.peak_to_peak['cross_elevation_error'] / MDEG:.3f} mdeg")
print(df.reason)
fig_df = df.plot()

# %%
# The paper's run: 40 s from rest at dt = 1 ms, statistics over 35-40 s.
run = model.track(rate)
print(f"35-40 s: p-p cross-elevation {run.peak_to_peak('cross_elevation_error', 35, 40) / MDEG:.3f}"
      f" mdeg, max elevation {run.max_abs('elevation_error', 35, 40) / MDEG:.3f} mdeg, "
      f"stuck {run.stuck_fraction(35, 40):.3f}")
fig4 = figures.fig4_no_dither(run)

# %%
# Where stick-slip from rest stops (bisection on the exact method, to 1 %).
crit = critical_rate(model, bracket=(0.25 * MDEG, 0.5 * MDEG))
print(f"critical rate {crit.rate / MDEG:.3f} mdeg/s")
