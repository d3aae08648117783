"""The error budget's figure: each source's part of the pointing error against the
commanded dither amplitude, the linear predictions as lines and the simulated parts at
one dither as markers."""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np
from matplotlib.figure import Figure

from toolkit.core import checks as check
from toolkit.core.signature import keywords
from toolkit.core.units import DEG, MDEG
from toolkit.plotting.axes import new_figure

__all__ = ["fig_error_budget"]

#: how each source is drawn: label and colour
STYLE = {"friction": ("friction (what the dither leaves)", "#b2182b"),
         "dither": ("dither leakage", "#2166ac"),
         "quantisation": ("encoder quantisation", "#1b7837"),
         "sensor_noise": ("rate-sensor noise", "#762a83"),
         "wind": ("wind", "#e08214")}


@keywords
def fig_error_budget(amplitudes, predicted: Mapping, *, chosen: float | None = None,
                     simulated: Mapping | None = None, frequency: float | None = None
                     ) -> Figure:
    """The budget's parts (rms, rad, shown in udeg) against the commanded amplitude.

    Parameters
    ----------
    amplitudes : array_like
        Commanded dither amplitudes, rad/s (shown in deg/s), > 0.
    predicted : Mapping
        Source (:data:`STYLE`'s keys) -> predicted rms at each amplitude, rad (NaN where
        the prediction does not apply; a source given as one number is drawn flat).
    chosen : float, optional
        The chosen dither's amplitude, rad/s: a vertical line.
    simulated : Mapping, optional
        Source -> simulated rms at ``chosen``, rad: markers.
    frequency : float, optional
        The dither frequency, Hz, for the axis label.

    Returns
    -------
    matplotlib.figure.Figure
    """
    a = check.finite_array("amplitudes", amplitudes, positive_=True).ravel()
    fig, axes = new_figure(height=3.0)
    ax = axes[0, 0]
    udeg = 1e-3 * MDEG
    for src, values in predicted.items():
        if src not in STYLE:
            raise check.ParameterError("predicted", f"predicted holds {src!r}; allowed: "
                                                    f"{', '.join(STYLE)}")
        label, color = STYLE[src]
        y = np.broadcast_to(np.asarray(values, float), a.shape) / udeg
        if not np.any(np.isfinite(y) & (y > 0)):
            continue
        ax.plot(a / DEG, np.where(y > 0, y, np.nan), color=color, lw=1.4,
                label=f"{label}, predicted")
    if chosen is not None:
        ax.axvline(chosen / DEG, color="0.4", lw=0.8, ls="--", label="chosen dither")
        for src, value in (simulated or {}).items():
            if value is not None and value > 0 and src in STYLE:
                ax.plot([chosen / DEG], [value / udeg], "o", color=STYLE[src][1], ms=6,
                        mfc="none", label=f"{STYLE[src][0]}, simulated")
    ax.set_xscale("log")
    ax.set_yscale("log")
    at = "" if frequency is None else f" at {frequency:.4g} Hz"
    ax.set_xlabel(f"commanded dither amplitude{at} (deg/s)")
    ax.set_ylabel("rms cross-elevation error (μdeg)")
    ax.legend(fontsize=7, loc="upper left", bbox_to_anchor=(1.02, 1.0), frameon=False)
    return fig
