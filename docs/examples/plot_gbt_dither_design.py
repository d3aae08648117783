"""
Choosing the dither for the GBT-like axis, and checking it
==========================================================

The paper chose its 0.18 deg/s, 30 Hz dither by sweeping simulations (its Fig. 8).
:func:`toolkit.design.selection.select_dither` predicts the choice from linear analysis of the
loop; the constraint table is its reasoning. The reference simulator then runs the
chosen dither from rest, as the paper's protocol (:data:`toolkit.simulation.protocol.PAPER_RUN`)
switches it on, at a step that resolves it.
"""

from toolkit.core.units import DEG, MDEG
from toolkit.design.selection import design_chart, select_dither
from toolkit.models.telescope import gbt
from toolkit.plotting import figures
from toolkit.simulation.protocol import PAPER_RUN

model = gbt()
rate = 0.3 * MDEG
design = select_dither(model, rate=rate)
print(f"{design.waveform} dither, {design.amplitude / DEG:.4f} deg/s at "
      f"{design.frequency:.1f} Hz")
print(f"predicted max cross-elevation error "
      f"{design.predicted_cross_elevation_error / MDEG * 1e3:.3f} udeg")
print(design.table())

# %%
# The predicted error over amplitude and frequency, with the feasible region and the
# chosen point.
chart = design_chart(model, rate=rate)
fig_chart = chart.plot()

# %%
# The simulator with the chosen dither, without dither, and with the paper's dither.
dt = 1.0e-4  # s: about 320 steps per dither period
off = model.track(rate)
on = model.track(rate, dither=design.dither(ramp=PAPER_RUN.ramp), dt=dt)
paper = model.track(rate, dither=PAPER_RUN.dither(), dt=dt)
for name, r in (("no dither", off), ("chosen dither", on), ("paper's dither", paper)):
    print(f"{name:>15}: max |cross-elevation| over 35-40 s "
          f"{r.max_abs('cross_elevation_error', 35, 40) / MDEG * 1e3:8.3f} udeg, "
          f"max |elevation| {r.max_abs('elevation_error', 35, 40) / MDEG * 1e3:8.3f} udeg")
fig10 = figures.fig10_window(off, on)
