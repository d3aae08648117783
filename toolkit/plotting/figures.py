"""The paper's figures, drawn from the toolkit's models and results.

One function per figure of Gawronski and Parvin (1997), named after it, plus the figures
the design document adds (the design chart, the predicted limit cycle against the
simulated one, predictions against simulation). Each returns a
:class:`matplotlib.figure.Figure` (created without pyplot, so no global state and no
display is touched) with labelled axes in the units servo engineers quote: mdeg for
pointing errors and angles, mdeg/s or deg/s for rates, N m for torques, s for time.

The functions read simulation results by output name (``result["cross_elevation_error"]``
or ``result.friction``), so they work with any
:class:`toolkit.simulation.simulator.SimulationResult`
whose plant has the named outputs of the GBT model (``toolkit.models.telescope``).

References
----------
.. [1] W. Gawronski and B. Parvin, "Radiotelescope low rate tracking using dither",
   JPL / AIAA 1997: Fig. 2 (friction law, eq. 1), Fig. 4-5 (tracking at 0.3 mdeg/s
   without dither), Fig. 6 (pinion torque with dither), Fig. 7 (smooth image, eq. 12,
   and its linearisation, eq. 13), Fig. 8 (cross-elevation error against dither
   amplitude), Fig. 9 (tracking with the chosen dither), Fig. 10 (errors over 35-40 s).
"""

from __future__ import annotations

from collections.abc import Sequence

import matplotlib
import numpy as np
from matplotlib.colors import LogNorm
from matplotlib.figure import Figure

from toolkit.core import checks as check
from toolkit.core.signature import keywords
from toolkit.core.units import DEG, MDEG
from toolkit.plotting.axes import (  # noqa: F401 (the helpers re-exported)
    MAX_POINTS,
    WIDTH,
    decimate,
    new_figure,
    plain_log_ticks,
    result_axes,
    signal_scale,
    titled,
    trace,
    unit_factor,
)

__all__ = ["WIDTH", "MAX_POINTS", "OWN_AXIS_RATIO", "fig2_friction", "fig4_no_dither",
           "fig5_pinion_motion", "fig6_dither_torque", "fig7_smooth_image",
           "fig8_amplitude_sweep", "fig9_with_dither", "fig10_window", "fig_design_chart",
           "fig_limit_cycle", "fig_prediction_vs_simulation", "fig_robustness", "result_axes",
           "titled", "signal_scale", "unit_factor", "trace", "decimate", "plain_log_ticks",
           "new_figure"]

_NO = "#b2182b"  # without dither
_YES = "#2166ac"  # with dither
_PRED = "#1b7837"  # predictions


def _signal(result, name: str) -> np.ndarray:
    """An output or recorded signal of a simulation result, by name."""
    for get in (lambda: result[name], lambda: getattr(result, name),
                lambda: result.outputs[name]):
        try:
            value = get()
        except (KeyError, AttributeError, TypeError, IndexError):
            continue
        if value is not None:
            return np.asarray(value, dtype=float)
    raise check.ParameterError(
        "result", f"result has no signal named {name!r}; the figure needs a simulation "
                  f"of a plant with an output {name!r}")


def _time(result) -> np.ndarray:
    t = getattr(result, "t", None)
    if t is None:
        raise check.ParameterError(
            "result", "result has no time vector t; pass a simulation result")
    return np.asarray(t, dtype=float)


def _angle_unit(values) -> tuple[float, str]:
    """mdeg for small angles, deg once they exceed 10 deg."""
    peak = float(np.max(np.abs(values))) if np.size(values) else 0.0
    return (DEG, "deg") if peak > 10.0 * DEG else (MDEG, "mdeg")


def _rate_unit(values) -> tuple[float, str]:
    """mdeg/s for small rates, deg/s once they exceed 0.1 deg/s."""
    peak = float(np.max(np.abs(values))) if np.size(values) else 0.0
    return (DEG, "deg/s") if peak > 0.1 * DEG else (MDEG, "mdeg/s")


def _window(t, t0, t1):
    t0 = t[0] if t0 is None else t0
    t1 = t[-1] if t1 is None else t1
    if not t1 > t0:
        raise check.ParameterError(
            "window", f"the time window must have t1 > t0, got t0={t0!r}, t1={t1!r}")
    return (t >= t0) & (t <= t1)


def _panel_letter(ax, letter: str) -> None:
    """The panel's letter above its top-left corner, outside the plotting area, so that
    it never covers a curve."""
    ax.text(0.0, 1.015, f"{letter})", transform=ax.transAxes, va="bottom", ha="left",
            fontsize=9, fontweight="bold")


#: a trace this many times smaller than its neighbour gets its own axis (fig10_window)
OWN_AXIS_RATIO = 100.0


@keywords
def fig2_friction(friction, *, v_max: float | None = None, coordinate: str = "wheel") -> Figure:
    """Fig. 2: friction torque against rate, the law of eq. 1a-1b.

    Parameters
    ----------
    friction : toolkit.friction.karnopp.Karnopp
        The law (``Tc``, ``Ts`` in N m, ``vc`` in rad/s).
    v_max : float, optional
        Largest rate shown, rad/s; default 4 vc.
    coordinate : str
        Name of the rate's coordinate for the axis label (the GBT model's law reads the
        wheel rate).

    Returns
    -------
    matplotlib.figure.Figure
        Sliding branches ``-Tc sgn v`` outside the band ``|v| <= vc``; inside it the
        friction balances the applied torque up to the stiction ``Ts`` (drawn as the
        range it may take).
    """
    Tc, Ts, vc = float(friction.Tc), float(friction.Ts), float(friction.vc)
    v_max = 4.0 * vc if v_max is None else check.positive("v_max", v_max)
    if v_max <= vc:
        raise check.ParameterError(
            "v_max", f"v_max must exceed the band vc = {vc:g} rad/s, got {v_max!r}")
    fig, axes = new_figure(height=2.8)
    ax = axes[0, 0]
    v = np.linspace(vc, v_max, 50)
    u = MDEG
    ax.plot(v / u, -Tc * np.ones_like(v), color="k", lw=1.6, label=r"sliding: $-T_c$ sgn $v$")
    ax.plot(-v / u, Tc * np.ones_like(v), color="k", lw=1.6)
    ax.fill_between([-vc / u, vc / u], -Ts, Ts, color="0.85",
                    label=r"$|v| \leq v_c$: $T = -\min(|T_d|, T_s)$ sgn $T_d$")
    ax.plot([0, 0], [-Ts, Ts], color="k", lw=1.6)
    ax.axhline(0, color="0.4", lw=0.6)
    # Tc's label below its level, Ts's above its own: between the two (Ts = a Tc, a
    # about 1.25) there is no room for a line of text
    for level, name, va, dy in ((Tc, "T_c", "top", -2), (Ts, "T_s", "bottom", 2)):
        ax.axhline(level, color="0.5", lw=0.6, ls=":")
        ax.axhline(-level, color="0.5", lw=0.6, ls=":")
        ax.annotate(rf"$\pm {name}$ = {level:,.0f} N m", (v_max / u, level), ha="right",
                    va=va, fontsize=8, xytext=(0, dy), textcoords="offset points")
    ax.set_xlabel(f"{coordinate} rate v (mdeg/s)")
    ax.set_ylabel("friction torque T (N m)")
    ax.set_ylim(-1.35 * Ts, 1.35 * Ts)
    # above the axes: inside, it covers the -Ts level (checked in tests/report_layout.py)
    ax.legend(loc="lower center", bbox_to_anchor=(0.5, 1.0), ncol=2, fontsize=8,
              frameon=False)
    return fig


def _error_name(output: str) -> str:
    """``"cross_elevation_error"`` -> ``"cross-elevation"`` (a panel's label)."""
    return output.removesuffix("_error").replace("_", "-")


@keywords
def fig4_no_dither(result, *, title: str | None = None,
                   output: str = "cross_elevation_error") -> Figure:
    """Fig. 4: (a) cross-elevation pointing error and (b) pinion torque, without dither.

    Parameters
    ----------
    result : SimulationResult
        A tracking run with outputs ``cross_elevation_error`` (rad) and ``pinion_torque``
        (N m).
    title : str, optional
        Figure title.
    output : str
        The pointing error drawn in panel a (``"elevation_error"`` for an elevation
        axis).
    """
    t = _time(result)
    fig, axes = new_figure(rows=2)
    xel = _signal(result, output)
    trace(axes[0, 0], t, xel / MDEG, color=_NO, lw=0.8)
    axes[0, 0].set_ylabel(f"{_error_name(output)}\nerror (mdeg)")
    trace(axes[1, 0], t, _signal(result, "pinion_torque"), color=_NO, lw=0.8)
    axes[1, 0].set_ylabel("pinion torque (N m)")
    return _finish_two_panels(fig, axes, title)


def _pinion_angle(result, commanded):
    """The pinion angle, absolute when the commanded angle is given, and its label."""
    ang = _signal(result, "pinion_angle")
    if commanded is None:
        return ang - ang[0], "pinion angle,\nfrom start"
    c = check.finite_array("commanded", commanded)
    if c.shape != ang.shape:
        raise check.ParameterError(
            "commanded", f"commanded must have the shape of the run's time vector "
                         f"{ang.shape}, got {c.shape}")
    return ang + c, "pinion angle"


@keywords
def fig5_pinion_motion(result, *, commanded=None, title: str | None = None) -> Figure:
    """Fig. 5: (a) pinion angle and (b) pinion rate, without dither.

    Parameters
    ----------
    result : SimulationResult
        A tracking run with outputs ``pinion_angle`` (rad) and ``pinion_rate`` (rad/s).
    commanded : array_like, optional
        The commanded pinion angle at the run's times, rad, when ``pinion_angle`` is an
        error relative to it (as in ``toolkit.models.telescope``: pass
        ``model.commanded_angle(result.t, rate, coordinate="wheel")``); the absolute angle is then
        drawn. Without it the angle is drawn relative to its start.
    title : str, optional
        Figure title.
    """
    t = _time(result)
    fig, axes = new_figure(rows=2)
    _pinion_angle_panel(axes[0, 0], t, result, commanded, _NO)
    rate = _signal(result, "pinion_rate")
    fr, ur = _rate_unit(rate)
    trace(axes[1, 0], t, rate / fr, color=_NO, lw=0.8)
    axes[1, 0].set_ylabel(f"pinion rate ({ur})")
    return _finish_two_panels(fig, axes, title)


def _pinion_angle_panel(ax, t, result, commanded, color) -> None:
    ang, label = _pinion_angle(result, commanded)
    fa, ua = _angle_unit(ang)
    trace(ax, t, ang / fa, color=color, lw=0.9)
    ax.set_ylabel(f"{label} ({ua})")


def _finish_two_panels(fig, axes, title, xlabel="time (s)"):
    """Label panels a and b of a two-row figure, its lower x axis and its title."""
    axes[1, 0].set_xlabel(xlabel)
    _panel_letter(axes[0, 0], "a")
    _panel_letter(axes[1, 0], "b")
    if title:
        fig.suptitle(title, fontsize=10)
    return fig


@keywords
def fig6_dither_torque(result, *, zoom: float = 0.2, title: str | None = None) -> Figure:
    """Fig. 6: pinion torque with dither, (a) the whole run and (b) a zoom on its end.

    Parameters
    ----------
    result : SimulationResult
        A tracking run with dither, with output ``pinion_torque`` (N m).
    zoom : float
        Length of the zoomed window at the end of the run, s (0.2 s shows six periods
        of a 30 Hz dither).
    title : str, optional
        Figure title.
    """
    zoom = check.positive("zoom", zoom)
    t = _time(result)
    tq = _signal(result, "pinion_torque")
    fig, axes = new_figure(rows=2, sharex=False)
    trace(axes[0, 0], t, tq, color=_YES, lw=0.4)
    axes[0, 0].set_ylabel("pinion torque (N m)")
    axes[0, 0].set_xlabel("time (s)")
    m = t >= t[-1] - zoom
    axes[1, 0].plot(t[m], tq[m], color=_YES, lw=0.9)
    axes[1, 0].set_ylabel("pinion torque (N m)")
    return _finish_two_panels(fig, axes, title, xlabel=f"time (s), last {zoom:g} s")


@keywords
def fig7_smooth_image(waveforms: Sequence[str], *, x_max: float = 1.5,
                      band: float | None = None) -> Figure:
    """Fig. 7: smooth image of dry friction (eq. 12) and its linearisation (eq. 13).

    Drawn for ``Tc = 1`` against the normalised rate ``v / d0``, as in the paper, for each
    waveform (the paper's is the sine), with the raw law ``-sgn v`` for reference.

    Parameters
    ----------
    waveforms : sequence of str
        Dither waveforms, any of ``toolkit.friction.smooth_image``'s.
    x_max : float
        Largest ``|v| / d0`` shown, > 0.
    band : float, optional
        Edge of the linear band as a fraction of d0 (shaded), for example the ``v/d0``
        at which the linearisation error reaches 10 %.

    See Also
    --------
    toolkit.friction.smooth_image, toolkit.friction.linear_gain : the curves drawn.
    """
    # toolkit.friction loads scipy.special: on first use, not with the figures
    from toolkit.friction import linear_gain, smooth_image

    x_max = check.positive("x_max", x_max)
    fig, axes = new_figure(height=3.0)
    ax = axes[0, 0]
    x = np.linspace(-x_max, x_max, 601)
    ax.plot(x, -np.sign(x), color="0.6", lw=1.0, label=r"raw law $-T_c$ sgn $v$")
    styles = ["-", "-.", (0, (5, 1)), (0, (1, 1))]
    colors = ["k", "#762a83", "#e08214", "#1b7837"]
    for i, wf in enumerate(waveforms):
        ax.plot(x, smooth_image(x, 1.0, 1.0, waveform=wf), color=colors[i % 4],
                ls=styles[i % 4], lw=1.5, label=f"smooth image, {wf} dither")
    k = linear_gain(1.0, 1.0, waveform=waveforms[0])
    xl = np.linspace(-1.0, 1.0, 3)
    ax.plot(xl, k * xl, color="k", ls="--", lw=1.0,
            label=f"linearised ({waveforms[0]}), slope {k:.4f}")
    if band is not None:
        band = check.positive("band", band)
        ax.axvspan(-band, band, color=_PRED, alpha=0.12,
                   label=f"linear band |v| < {band:.2f} $d_0$")
    ax.set_xlabel(r"normalised wheel rate $v / d_0$ (1)")
    ax.set_ylabel(r"friction $\hat T / T_c$ (1)")
    ax.set_ylim(-1.3, 1.3)
    ax.legend(fontsize=7.5, loc="upper center", bbox_to_anchor=(0.5, -0.2), ncol=3,
              frameon=False)
    return fig


@keywords
def fig8_amplitude_sweep(amplitudes, simulated, *, predicted=None, predicted_amplitudes=None,
                         chosen: float | None = None, paper: float | None = 0.18 * DEG,
                         statistic: str = "maximum cross-elevation error, 35-40 s") -> Figure:
    """Fig. 8: cross-elevation error against dither amplitude, with the prediction.

    Parameters
    ----------
    amplitudes : array_like
        Commanded dither amplitudes of the simulated sweep, rad/s (azimuth rate).
    simulated : array_like
        The simulated statistic at each amplitude, rad.
    predicted : array_like, optional
        The predicted statistic, rad, at ``predicted_amplitudes`` (default: the same
        amplitudes).
    predicted_amplitudes : array_like, optional
        The amplitudes of ``predicted``, rad/s (default: ``amplitudes``).
    chosen : float, optional
        The amplitude the design selected, rad/s (marked).
    paper : float or None
        The paper's amplitude, rad/s (0.18 deg/s, marked); ``None`` to omit.
    statistic : str
        What ``simulated`` and ``predicted`` are: the axes' title, and its part
        before the first comma the y label.
    """
    a = check.finite_array("amplitudes", amplitudes, nonneg=True)
    s = check.finite_array("simulated", simulated, nonneg=True)
    if a.shape != s.shape or a.ndim != 1:
        raise check.ParameterError(
            "amplitudes", f"amplitudes and simulated must be 1-D of one length, got shapes "
                          f"{a.shape} and {s.shape}")
    fig, axes = new_figure(height=3.0)
    ax = axes[0, 0]
    ax.plot(a / DEG, s / MDEG, "o-", color=_YES, ms=4, lw=1.2, label="simulated")
    if predicted is not None:
        pa = a if predicted_amplitudes is None else check.finite_array(
            "predicted_amplitudes", predicted_amplitudes, nonneg=True)
        p = check.finite_array("predicted", predicted, nonneg=True)
        if p.shape != pa.shape:
            raise check.ParameterError(
                "predicted", f"predicted must match predicted_amplitudes in shape, got "
                             f"{p.shape} and {pa.shape}")
        ax.plot(pa / DEG, p / MDEG, "--", color=_PRED, lw=1.5, label="predicted")
    if chosen is not None:
        ax.axvline(chosen / DEG, color=_PRED, lw=1.0,
                   label=f"chosen {chosen / DEG:.3g} deg/s")
    if paper is not None:
        ax.axvline(paper / DEG, color="0.4", lw=1.0, ls=":",
                   label=f"paper {paper / DEG:.3g} deg/s")
    ax.set_yscale("log")
    ax.set_xlabel("dither amplitude, commanded (deg/s)")
    ax.set_ylabel(f"{statistic.split(',')[0]}\n(mdeg)")
    ax.set_title(statistic, fontsize=9)
    ax.legend(fontsize=8)
    return fig


@keywords
def fig9_with_dither(result, *, commanded=None, title: str | None = None,
                     output: str = "cross_elevation_error") -> Figure:
    """Fig. 9: (a) cross-elevation error and (b) pinion angle with the chosen dither.

    Parameters
    ----------
    result : SimulationResult
        A tracking run with dither, with outputs ``cross_elevation_error`` (rad) and
        ``pinion_angle`` (rad).
    commanded : array_like, optional
        The commanded pinion angle, rad, as for :func:`fig5_pinion_motion`.
    title : str, optional
        Figure title.
    output : str
        The pointing error drawn in panel a (``"elevation_error"`` for an elevation
        axis).
    """
    t = _time(result)
    fig, axes = new_figure(rows=2)
    trace(axes[0, 0], t, _signal(result, output) / MDEG, color=_YES, lw=0.6)
    axes[0, 0].set_ylabel(f"{_error_name(output)}\nerror (mdeg)")
    _pinion_angle_panel(axes[1, 0], t, result, commanded, _YES)
    return _finish_two_panels(fig, axes, title)


@keywords
def fig10_window(without, with_dither, *, t0: float = 35.0, t1: float = 40.0) -> Figure:
    """Fig. 10: (a) elevation and (b) cross-elevation errors over ``[t0, t1]``, without
    and with dither.

    Parameters
    ----------
    without, with_dither : SimulationResult
        Tracking runs with outputs ``elevation_error`` and ``cross_elevation_error``
        (rad).
    t0, t1 : float
        The window, s (the paper's 35-40 s, once the motion is stationary).
    """
    fig, axes = new_figure(rows=2)
    t_off, t_on = _time(without), _time(with_dither)
    m_off, m_on = _window(t_off, t0, t1), _window(t_on, t0, t1)
    for row, (name, what) in enumerate((("elevation_error", "elevation"),
                                         ("cross_elevation_error", "cross-elevation"))):
        ax = axes[row, 0]
        traces = [(t_off[m_off], _signal(without, name)[m_off] / MDEG, _NO, "without dither"),
                  (t_on[m_on], _signal(with_dither, name)[m_on] / MDEG, _YES, "with dither")]
        peaks = [float(np.max(np.abs(y))) if y.size else 0.0 for _, y, _, _ in traces]
        # a trace far smaller than the other would be a flat line on its scale: it gets
        # its own axis (right, in udeg, coloured as the trace)
        own = int(np.argmin(peaks)) if min(peaks) * OWN_AXIS_RATIO < max(peaks) else None
        lines = []
        for k, (tt, y, color, label) in enumerate(traces):
            if k == own:
                ax2 = ax.twinx()
                lines += trace(ax2, tt, y * 1e3, color=color, lw=0.8,
                                label=f"{label} (max |e| {1e3 * peaks[k]:.3g} μdeg, right "
                                      "axis)")
                ax2.set_ylabel(f"{what} error\n{label} (μdeg)", color=color)
                ax2.tick_params(axis="y", colors=color)
                # the larger trace drawn over the dense small one, not hidden beneath it
                ax.set_zorder(ax2.get_zorder() + 1)
                ax.patch.set_visible(False)
            else:
                lines += trace(ax, tt, y, color=color, lw=0.8,
                                label=f"{label} (max |e| {peaks[k]:.3g} mdeg)")
        ax.set_ylabel(f"{what}\nerror (mdeg)")
        # above the panel, right of its letter: "best" places it by the left axis's
        # trace only and covers the other one's
        ax.legend(lines, [ln.get_label() for ln in lines], fontsize=7.5, loc="lower right",
                  bbox_to_anchor=(1.0, 1.0), ncol=1, frameon=False, borderaxespad=0.2,
                  handlelength=1.5)
    axes[1, 0].set_xlabel("time (s)")
    for ax, letter in ((axes[0, 0], "a"), (axes[1, 0], "b")):
        _panel_letter(ax, letter)
    return fig


@keywords
def fig_design_chart(amplitudes, frequencies, error, *, chosen: tuple[float, float] | None = None,
                     feasible=None, budget: float | None = None,
                     title: str | None = None,
                     output: str = "cross_elevation_error") -> Figure:
    """The design chart: predicted maximum cross-elevation error over amplitude and
    frequency, from linear analysis, with the chosen point.

    Parameters
    ----------
    amplitudes : array_like, shape (n,)
        Commanded dither amplitudes, rad/s.
    frequencies : array_like, shape (m,)
        Dither frequencies, Hz.
    error : array_like, shape (m, n)
        Predicted maximum cross-elevation error, rad (NaN where the method has no
        prediction, drawn blank).
    chosen : (amplitude, frequency), optional
        The design point, rad/s and Hz.
    feasible : array_like of bool, shape (m, n), optional
        Where every constraint holds (the rest is hatched).
    budget : float, optional
        Pointing budget, rad (drawn as a contour).
    title : str, optional
        The figure's title, e.g. the axis and its rate (wrapped to the figure's width).
    output : str
        The pointing error ``error`` is (``"elevation_error"`` for an elevation axis),
        for the colour bar's label.
    """
    a = check.finite_array("amplitudes", amplitudes, positive_=True)
    f = check.finite_array("frequencies", frequencies, positive_=True)
    e = np.asarray(error, dtype=float)
    if e.shape != (f.size, a.size):
        raise check.ParameterError(
            "error", f"error must have shape (len(frequencies), len(amplitudes)) = "
                     f"{(f.size, a.size)}, got {e.shape}")
    fig, axes = new_figure(height=3.4)
    ax = axes[0, 0]
    ax.grid(False)
    emd = np.ma.masked_invalid(e / MDEG)
    if emd.count() == 0:
        raise check.ParameterError(
            "error", "error holds no finite prediction to draw")
    lo, hi = float(emd.min()), float(emd.max())
    lo = max(lo, hi * 1e-4) if hi > 0 else 1e-6
    levels = np.geomspace(lo, max(hi, lo * 1.01), 12)

    cs = ax.contourf(a / DEG, f, np.ma.maximum(emd, lo), levels=levels, cmap="viridis",
                     norm=LogNorm(lo, levels[-1]))
    cb = fig.colorbar(cs, ax=ax, format="%.2g")
    cb.set_label(f"predicted max {_error_name(output)}\nerror (mdeg)", fontsize=8)
    if feasible is not None:
        ok = np.asarray(feasible, dtype=bool)
        if ok.shape != e.shape:
            raise check.ParameterError(
                "feasible", f"feasible must have shape {e.shape}, got {ok.shape}")
        with matplotlib.rc_context({"hatch.linewidth": 0.4, "hatch.color": "0.8"}):
            ax.contourf(a / DEG, f, (~ok).astype(float), levels=[0.5, 1.5], colors="none",
                        hatches=["///"])
        ax.contour(a / DEG, f, ok.astype(float), levels=[0.5], colors="w", linewidths=1.0)
    if budget is not None:
        c = ax.contour(a / DEG, f, emd.filled(np.nan), levels=[budget / MDEG], colors="r",
                       linewidths=1.0)
        ax.clabel(c, fmt=f"budget {budget / MDEG:.3g} mdeg", fontsize=7)
    if chosen is not None:
        ax.plot(chosen[0] / DEG, chosen[1], "*", color="r", ms=12, mec="w",
                label=f"chosen: {chosen[0] / DEG:.3g} deg/s, {chosen[1]:.3g} Hz")
        ax.legend(fontsize=8, loc="upper right", framealpha=0.9)
    ax.set_xscale("log")
    ax.set_yscale("log")
    plain_log_ticks(ax.xaxis, a / DEG)
    plain_log_ticks(ax.yaxis, f)
    ax.set_xlabel("dither amplitude, commanded (deg/s)")
    ax.set_ylabel("dither frequency (Hz)")
    return titled(fig, title, None) if title else fig


@keywords
def fig_limit_cycle(cycle, *, run=None, window: tuple[float, float] = (35.0, 40.0),
                    output: str = "cross_elevation_error") -> Figure:
    """The settled limit cycle, simulated and exact, and what a short window shows of it.

    Panel a) the wheel rate (mdeg/s) and b) ``output`` (mdeg) over one orbit; c) with
    ``run``, the run from rest and its window.

    Parameters
    ----------
    cycle : toolkit.analysis.limitcycle.SimulatedCycle
        From :func:`toolkit.analysis.limitcycle.compare_with_simulation`: the last whole orbit of
        a settled run and the exact orbit aligned on it.
    run : SimulationResult, optional
        A run from rest (the paper's 40 s); drawn in a second panel with ``window``
        shaded and its peak-to-peak stated, beside the orbit's.
    window : (float, float)
        The window of ``run``, s.
    output : str
        The output shown (rad).

    Returns
    -------
    matplotlib.figure.Figure
        The figure.
    """
    if output not in cycle.outputs or "velocity" not in cycle.outputs:
        raise check.ParameterError(
            "cycle", f"cycle must hold the outputs 'velocity' and {output!r}, has "
                     f"{', '.join(cycle.outputs)}")
    exact = cycle.aligned_prediction()
    rows = 3 if run is not None else 2
    fig = Figure(figsize=(WIDTH, 1.75 * rows + 0.3), layout="constrained")
    axes = fig.subplots(rows, 1, squeeze=False)[:, 0]
    for ax in axes:
        ax.grid(True, lw=0.4, alpha=0.5)
    name = output.replace("_", " ")
    pp_sim = cycle.peak_to_peak[output] / MDEG
    for ax, nm, f, unit in ((axes[0], "velocity", MDEG, "mdeg/s"), (axes[1], output, MDEG,
                                                                        "mdeg")):
        trace(ax, cycle.t, cycle.outputs[nm] / f, color=_NO, lw=1.0,
               label=f"simulated, last orbit of a {cycle.duration:.0f} s run")
        if exact is not None:
            ax.plot(exact[0], exact[1][nm] / f, "--", color=_PRED, lw=1.0,
                    label="exact orbit (no time stepping)")
        ax.set_ylabel(("wheel rate" if nm == "velocity" else name.replace(
            "cross elevation", "cross-elevation")) + f"\n({unit})")
        ax.set_xlim(0, cycle.t[-1])
    axes[0].legend(fontsize=7.5, loc="lower center", bbox_to_anchor=(0.5, 1.0), ncol=2,
                   frameon=False)
    axes[0].set_xlabel("time in orbit (s)")
    axes[1].set_xlabel(f"time in orbit (s); period {cycle.period:.4g} s, "
                       f"{cycle.events_per_period} stick-slips")
    axes[1].set_title(f"peak-to-peak over the orbit {pp_sim:.3g} mdeg", loc="right",
                      fontsize=7.5, pad=2)
    _panel_letter(axes[0], "a")
    _panel_letter(axes[1], "b")
    if run is not None:
        ax = axes[2]
        t = _time(run)
        y = _signal(run, output) / MDEG
        trace(ax, t, y, color=_NO, lw=0.9, label="run from rest")
        m = _window(t, *window)
        ax.axvspan(window[0], window[1], color="0.85", zorder=0)
        ax.set_title(f"run from rest; shaded {window[0]:g}-{window[1]:g} s: peak-to-peak "
                     f"{np.ptp(y[m]):.3g} mdeg", loc="right", fontsize=7.5, pad=2)
        ax.set_xlim(t[0], t[-1])
        ax.set_xlabel("time from rest (s)")
        ax.set_ylabel(name.replace("cross elevation", "cross-elevation") + "\n(mdeg)")
        _panel_letter(ax, "c")
    return fig


@keywords
def fig_prediction_vs_simulation(names: Sequence[str], predicted, simulated, *,
                                 unit: str = "mdeg", factor: float = MDEG) -> Figure:
    """Predicted against simulated values on log-log axes, with the line of equality and
    a factor-2 band.

    Parameters
    ----------
    names : sequence of str
        One label per quantity.
    predicted, simulated : array_like
        The values, in SI (divided by ``factor`` for display).
    unit, factor : str, float
        Display unit and its size in SI (default mdeg).
    """
    p = check.finite_array("predicted", predicted, positive_=True) / factor
    s = check.finite_array("simulated", simulated, positive_=True) / factor
    if not (len(names) == p.size == s.size):
        raise check.ParameterError(
            "names", f"names, predicted and simulated must have one length, got "
                     f"{len(names)}, {p.size}, {s.size}")
    fig, axes = new_figure(height=3.2)
    ax = axes[0, 0]
    lo, hi = min(p.min(), s.min()) / 2.5, max(p.max(), s.max()) * 2.5
    xs = np.geomspace(lo, hi, 3)
    ax.fill_between(xs, xs / 2, xs * 2, color="0.9", label="within a factor 2")
    ax.plot(xs, xs, color="0.4", lw=0.8, label="prediction = simulation")
    markers = "osD^v<>ph*"
    for i, name in enumerate(names):
        ax.plot(s[i], p[i], markers[i % len(markers)], ms=6, label=name)
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.set_xlim(lo, hi)
    ax.set_ylim(lo, hi)
    ax.set_xlabel(f"simulated ({unit})")
    ax.set_ylabel(f"predicted ({unit})")
    ax.legend(fontsize=7.5, loc="upper left", bbox_to_anchor=(1.02, 1.0), frameon=False)
    return fig


@keywords
def fig_robustness(rate, mu, cycling, quenched) -> Figure:
    """Monte Carlo robustness of a dither: each random case in the (tracking rate, mu)
    plane, marked by whether it limit-cycles without dither and is quenched with it.

    Parameters
    ----------
    rate : array_like
        Tracking rate of each case, rad/s (azimuth).
    mu : array_like
        Friction coefficient of each case (1), paper eq. 2.
    cycling, quenched : array_like of bool
        Whether the case limit-cycles without dither, and is quenched with it.

    See Also
    --------
    toolkit.studies.sweeps.robustness : the study whose cases these are.
    """
    r = check.finite_array("rate", rate, positive_=True)
    m = check.finite_array("mu", mu, positive_=True)
    cyc = np.asarray(cycling, dtype=bool)
    q = np.asarray(quenched, dtype=bool)
    if not (r.shape == m.shape == cyc.shape == q.shape) or r.ndim != 1:
        raise check.ParameterError(
            "rate", f"rate, mu, cycling and quenched must be 1-D of one length, got "
                    f"shapes {r.shape}, {m.shape}, {cyc.shape}, {q.shape}")
    fig, axes = new_figure(height=2.8)
    ax = axes[0, 0]
    groups = ((cyc & q, "o", _YES, "limit-cycles without dither, quenched"),
              (cyc & ~q, "X", _NO, "limit-cycles without dither, not quenched"),
              (~cyc, ".", "0.5", "no limit cycle without dither"))
    for sel, marker, color, label in groups:
        ax.scatter(r[sel] / MDEG, m[sel], marker=marker, color=color, s=28,
                   label=f"{label} ({int(sel.sum())})")
    ax.set_xlabel("tracking rate (mdeg/s)")
    ax.set_ylabel("friction coefficient $\\mu$ (1)")
    ax.legend(fontsize=7.5, loc="upper left", bbox_to_anchor=(1.02, 1.0), frameon=False)
    return fig
