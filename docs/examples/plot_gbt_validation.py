"""
The chosen dither against the simulated sweep (the paper's Fig. 8)
==================================================================

:func:`toolkit.design.validation.validate` runs the reference simulator with the paper's
protocol (:data:`toolkit.simulation.protocol.PAPER_RUN` by default: from rest, the maximum absolute
error over its window) at the chosen point
and over 17 amplitudes from 1/4 to 4 times the chosen one, at the chosen frequency, with
a step of 320.618 steps per dither period. The targets: the chosen amplitude's simulated
error within 1.5 x of the sweep's minimum, and the predicted error within 2 x of the
simulated one.
"""

from toolkit.core.units import DEG, MDEG
from toolkit.design.selection import select_dither
from toolkit.design.validation import validate
from toolkit.models.telescope import gbt

model = gbt()
design = select_dither(model, rate=0.3 * MDEG)
check = validate(design, model)
print(check.table())

# %%
# The numbers behind the two targets.
udeg = MDEG * 1e-3
chosen = check.chosen_simulated_cross_elevation_error
print(f"chosen {check.chosen_amplitude / DEG:.3f} deg/s at {check.frequency:.1f} Hz: "
      f"simulated {chosen / udeg:.3f} udeg, predicted "
      f"{check.chosen_predicted_cross_elevation_error / udeg:.3f} udeg")
print(f"sweep minimum {check.sweep_minimum / udeg:.3f} udeg at "
      f"{check.sweep_best_amplitude / DEG:.3f} deg/s: chosen / minimum "
      f"{chosen / check.sweep_minimum:.2f}")
print(f"without dither {check.undithered_cross_elevation_error / udeg:.1f} udeg")
fig = check.plot()
