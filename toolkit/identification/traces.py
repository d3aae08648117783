"""What an identification shows of its logs: the residuals' units and the figure of the
measured against the simulated traces, one panel per log and signal."""

from __future__ import annotations

import numpy as np

from toolkit.core.signature import keywords
from toolkit.core.units import ARCSEC

__all__ = ["shown", "residual_lines", "plot_traces"]


@keywords
def shown(signal: str, value: float) -> str:
    """A value of a logged signal in the unit it is read in (arcsec, N m).

    Parameters
    ----------
    signal : str
        The signal's name (``"encoder_error"`` in arcsec, any other in N m).
    value : float
        Its value, SI.

    Returns
    -------
    str
    """
    if signal == "encoder_error":
        return f"{value / ARCSEC:.4g} arcsec"
    return f"{value:.4g} N m"


@keywords
def residual_lines(logs, residuals) -> list[str]:
    """One line per log: each signal's residual rms against its noise level.

    Parameters
    ----------
    logs : sequence of AxisLog
        The logs.
    residuals : sequence of dict
        Per log, ``{signal: {"rms": ..., "noise": ...}}``, SI.

    Returns
    -------
    list of str
    """
    out = []
    for lg, res in zip(logs, residuals, strict=True):
        parts = [f"{s} rms {shown(s, r['rms'])} (noise {shown(s, r['noise'])})"
                 for s, r in res.items()]
        out.append(f"residual {lg.name}: " + "; ".join(parts))
    return out


@keywords
def plot_traces(logs, traces, *, label: str, title: str):
    """Measured against simulated traces, one panel per log and signal.

    Parameters
    ----------
    logs : sequence of AxisLog
        The logs.
    traces : sequence of dict
        Per log, ``{signal: (measured, simulated)}`` at the log's samples, SI.
    label : str
        The simulated traces' legend entry.
    title : str
        The figure's title.

    Returns
    -------
    matplotlib.figure.Figure
    """
    from matplotlib.figure import Figure  # lazy: matplotlib only for a plot

    panels = [(lg, s, tr) for lg, trs in zip(logs, traces, strict=True)
              for s, tr in trs.items()]
    fig = Figure(figsize=(9, 2.4 * len(panels) + 0.6), layout="constrained")
    axes = np.atleast_1d(fig.subplots(len(panels), 1))
    for ax, (lg, s, (meas, sim)) in zip(axes, panels, strict=True):
        unit, f = ("arcsec", ARCSEC) if s == "encoder_error" else ("N m", 1.0)
        ax.plot(lg.t, meas / f, lw=0.6, color="0.55", label="measured")
        ax.plot(lg.t, sim / f, lw=0.9, color="C3", label=label)
        ax.set_ylabel(f"{s.replace('_', ' ')}\n[{unit}]")
        ax.set_title(lg.name, fontsize=9, loc="left")
        ax.grid(True, alpha=0.3)
    axes[0].legend(loc="upper right", fontsize=8)
    axes[-1].set_xlabel("time [s]")
    fig.suptitle(title)
    return fig
