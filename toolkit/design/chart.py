"""The design chart: the predicted maximum cross-elevation error over an (amplitude,
frequency) grid around a design, with the feasible region and the chosen point
(:func:`design_chart`, :class:`DesignChart`).
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

from toolkit.core import checks as check
from toolkit.core import summary as _summary
from toolkit.core.signature import keywords
from toolkit.core.threads import single_blas
from toolkit.design.choice import select_dither
from toolkit.design.predictor import DitherPredictor, friction_of
from toolkit.design.results import DitherDesign
from toolkit.design.settings import DesignSettings, with_options

__all__ = ["DesignChart", "design_chart"]


@keywords
@dataclass(frozen=True, repr=False)
class DesignChart(_summary.Summary):
    """Predicted maximum cross-elevation error over an (amplitude, frequency) grid.

    Parameters
    ----------
    amplitudes, frequencies, cross_elevation_error, predicted, feasible, masks, design
        The attributes of the same names.
    elevation_error
        The attribute of the same name.

    Attributes
    ----------
    amplitudes : numpy.ndarray
        Commanded amplitudes, rad/s, shape (na,).
    frequencies : numpy.ndarray
        Frequencies, Hz, shape (nf,).
    cross_elevation_error : numpy.ndarray
        Predicted maximum error, rad, shape (nf, na); NaN where ``predicted`` is False.
    predicted : numpy.ndarray of bool
        Where the prediction applies (the dither reverses the wheel).
    feasible : numpy.ndarray of bool
        Where every constraint holds.
    masks : dict of str to numpy.ndarray of bool
        Each constraint's own region.
    design : DitherDesign
        The chosen point.
    elevation_error : numpy.ndarray or None
        The predicted maximum elevation error, rad, as ``cross_elevation_error``; kept
        for a design of the elevation error (an elevation axis), else None.
    """

    amplitudes: np.ndarray
    frequencies: np.ndarray
    cross_elevation_error: np.ndarray
    predicted: np.ndarray
    feasible: np.ndarray
    masks: dict
    design: DitherDesign
    elevation_error: np.ndarray | None = None

    @property
    def error(self) -> np.ndarray:
        """The predicted error the design minimises (its ``error_output``: the
        elevation error of an elevation axis, where it is kept), rad."""
        if (getattr(self.design, "error_output", "") == "elevation_error"
                and self.elevation_error is not None):
            return self.elevation_error
        return self.cross_elevation_error

    def _summary(self):
        finite = self.cross_elevation_error[np.isfinite(self.cross_elevation_error)]
        best = float(finite.min()) if finite.size else None
        return (f"DesignChart: {self.frequencies.size} x {self.amplitudes.size} "
                f"(frequency x amplitude) grid, {self.design.waveform} dither", [
                    ("amplitudes", self.amplitudes, "deg/s"),
                    ("frequencies", self.frequencies, "Hz"),
                    ("predicted points", int(np.count_nonzero(self.predicted)), ""),
                    ("feasible points", int(np.count_nonzero(self.feasible)), ""),
                    ("least predicted max |cross-el|", best, "mdeg"),
                    ("chosen amplitude", self.design.amplitude, "deg/s"),
                    ("chosen frequency", self.design.frequency, "Hz"),
                    ("constraints", tuple(self.masks), "")])

    def plot(self, ax=None, *, amplitude_unit: str = "deg/s", error_unit: str = "mdeg"):
        """Contour map of the predicted error (log scales), feasible region, chosen point;
        returns a ``matplotlib.figure.Figure``.

        Parameters
        ----------
        ax : matplotlib Axes, optional
            Draw there instead of on a new figure.
        amplitude_unit : {"deg/s", "mdeg/s", "arcsec/s", "rad/s"}
            Unit of the amplitude axis.
        error_unit : {"mdeg", "arcsec", "deg", "rad"}
            Unit of the error (``dither --units``).
        """
        from toolkit.plotting import figures  # matplotlib: loaded when a chart is drawn

        ua = figures.unit_factor("amplitude_unit", amplitude_unit,
                                 ("deg/s", "mdeg/s", "arcsec/s", "rad/s"))
        ue = figures.unit_factor("error_unit", error_unit, ("mdeg", "arcsec", "deg", "rad"))
        fig, (a,) = figures.result_axes(ax, 1, height=4.2)
        a.grid(False)
        A, F = np.meshgrid(self.amplitudes / ua, self.frequencies)
        Z = np.where(self.predicted, self.cross_elevation_error / ue, np.nan)
        with np.errstate(divide="ignore", invalid="ignore"):
            logz = np.log10(Z)
        cs = a.contourf(A, F, logz, levels=20, cmap="viridis")
        cb = fig.colorbar(cs, ax=a)
        cb.set_label(f"log10 predicted max |cross-elevation error| [{error_unit}]")
        a.contour(A, F, self.feasible.astype(float), levels=[0.5], colors="w", linewidths=1.5)
        if self.design.feasible:
            a.plot([self.design.amplitude / ua], [self.design.frequency], "r*", ms=14,
                   label=f"chosen: {self.design.amplitude / ua:.3g} {amplitude_unit}, "
                         f"{self.design.frequency:.3g} Hz")
            a.legend(loc="upper left", fontsize=8)
        a.set_xscale("log")
        a.set_yscale("log")
        figures.plain_log_ticks(a.xaxis, self.amplitudes / ua)
        figures.plain_log_ticks(a.yaxis, self.frequencies)
        a.set_xlabel(f"commanded dither amplitude [{amplitude_unit}]")
        a.set_ylabel("dither frequency [Hz]")
        rate = self.design.rate
        at = "" if rate is None else f" at {_summary.show(rate, unit='mdeg/s')} mdeg/s"
        return figures.titled(fig, f"Design chart, {self.design.waveform} dither{at}: "
                                   f"predicted max cross-elevation error; white: edge of "
                                   f"the feasible region", ax)


@keywords
@single_blas
def design_chart(model_or_plant, friction=None, *, rate=None, amplitudes=None,
                 frequencies=None, settings: DesignSettings | None = None,
                 **options) -> DesignChart:
    """Predicted maximum cross-elevation error over an (amplitude, frequency) grid.

    Parameters
    ----------
    model_or_plant, friction, rate
        As for :func:`~toolkit.design.selection.select_dither` (``rate`` and every
        parameter after it keyword-only).
    amplitudes : array_like, optional
        Commanded amplitudes, rad/s; default 60 log-spaced from 1/20 to 20 times the
        chosen one (around the breakaway amplitudes when nothing is feasible).
    frequencies : array_like, optional
        Frequencies, Hz; default 40 log-spaced from half the structural limit to the
        sampling limit (or 20 x the structural limit).
    settings : DesignSettings, optional
        The design's options, as for :func:`~toolkit.design.selection.select_dither`
        (its candidate frequencies and amplitudes choose the design; the chart's grid is
        ``amplitudes`` x ``frequencies``).
    **options
        Fields of :class:`~toolkit.design.settings.DesignSettings` by keyword, set on
        ``settings``.

    Returns
    -------
    DesignChart

    See Also
    --------
    toolkit.design.selection.select_dither : the design at the chart's chosen point.
    toolkit.design.selection.DitherPredictor.evaluate : the grid's predictions.
    """
    friction = friction_of(model_or_plant, friction)
    settings = with_options(settings, **options)
    design = select_dither(model_or_plant, friction, rate=rate, settings=settings)
    # the design records the sample rate and the structural mode it was made with
    sr = design.sample_rate
    f_struct = settings.min_mode_ratio * design.mode_frequency
    if frequencies is None:
        lo = max(0.5 * f_struct, 0.5)
        hi = sr / 2.0 * 0.99 if sr is not None else 20.0 * max(f_struct, 1.0)
        frequencies = np.geomspace(lo, hi, 40)
    pred = DitherPredictor(model_or_plant, friction, rate=rate,
                           settings=replace(settings, frequencies=frequencies))
    if amplitudes is None:
        if design.feasible:
            amps = design.amplitude * np.geomspace(0.05, 20.0, 60)
        else:
            d_break = pred.breakaway_amplitudes()
            amps = np.geomspace(0.2 * d_break.min(), 20.0 * d_break.max(), 60)
    else:
        amps = np.unique(check.finite_array("amplitudes", amplitudes, positive_=True).ravel())
    grid = pred.evaluate(amps)
    xel = np.where(grid.predicted, grid.cross_elevation_error, np.nan)
    el = None
    if getattr(design, "error_output", "") == "elevation_error" and \
            grid.elevation_error is not None:
        el = np.where(grid.predicted, grid.elevation_error, np.nan)
    return DesignChart(amplitudes=amps, frequencies=pred.frequencies,
                       cross_elevation_error=xel, predicted=np.asarray(grid.predicted),
                       feasible=np.asarray(grid.feasible),
                       masks={k: np.asarray(v) for k, v in grid.masks.items()},
                       design=design, elevation_error=el)
