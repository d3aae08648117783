"""
Smooth images and describing functions of dithered friction
============================================================

A dither averages the relay ``T = -Tc sgn(v)`` into a smooth law of the slow rate
``v``: the arcsine of the paper's eq. 12 for a sine, a saturation for a triangle, a
dead-zone relay for a square wave and an error function for Gaussian noise. Near zero
each image is a viscous gain (eq. 13); this example computes where that straight line
stays within 5 % and 10 %, and where each describing function peaks.
"""

import numpy as np

from toolkit.friction import (
    describing_function_peak,
    linear_band,
    linear_gain,
    linearisation_error,
    smooth_image,
)
from toolkit.plotting import figures

Tc, d0 = 1.0, 1.0  # N m and rad/s: everything below scales with Tc and d0
for waveform in ("sine", "triangle", "square", "gaussian"):
    image = smooth_image(np.array([0.25, 0.5, 0.75]), Tc, d0, waveform=waveform)
    print(f"{waveform:>8}: T_hat(0.25, 0.5, 0.75 d0) = {np.round(image, 4)} Tc, "
          f"slope at 0 = {linear_gain(Tc, d0, waveform=waveform):.4f} Tc/d0")

# %%
# The linear band: the paper says the tangent is "good for v < 0.5 d0". For the sine
# the relative error at ``v = d0/2`` is exactly ``1 - 3/pi``.
print(f"sine error at d0/2: {linearisation_error(0.5, waveform='sine'):.6f} "
      f"(1 - 3/pi = {1 - 3 / np.pi:.6f})")
for waveform in ("sine", "gaussian"):
    print(f"{waveform:>8}: 5 % band up to {linear_band(tol=0.05, waveform=waveform):.6f} d0, "
          f"10 % band up to {linear_band(tol=0.10, waveform=waveform):.6f} d0")

# %%
# The describing function of the dithered law is not largest at small amplitude for
# the sine: it peaks above the small-signal slope.
for waveform in ("sine", "triangle", "square", "gaussian"):
    a_peak, n_peak = describing_function_peak(Tc, d0, waveform=waveform)
    print(f"{waveform:>8}: peak N = {n_peak:.6f} Tc/d0 at A = {a_peak:.6f} d0")
ratio = describing_function_peak(Tc, d0)[1] / abs(linear_gain(Tc, d0))
print(f"sine peak / small-signal slope = {ratio:.3f}")

# %%
# The paper's Fig. 7, for all four waveforms, with the sine's 10 % band marked.
fig = figures.fig7_smooth_image(("sine", "triangle", "square", "gaussian"),
                                band=linear_band(tol=0.10))
