"""The paper's figures drawn from the GBT model: each a Figure with labelled axes in units."""

from __future__ import annotations

import re
from typing import TYPE_CHECKING

import numpy as np
import pytest

from tests.lazy import LazyModule
from toolkit.core.units import DEG, MDEG
from toolkit.friction.dither import Dither
from toolkit.models.telescope import gbt
from toolkit.simulation.steps import StepWarning

if TYPE_CHECKING:
    from matplotlib.figure import Figure

#: the figures' module (with matplotlib), imported when a test first draws
F = LazyModule("toolkit.plotting.figures")

UNIT = re.compile(r"\((mdeg|mdeg/s|deg/s|deg|μdeg|N m|s|Hz|1)\)")


@pytest.fixture(scope="module")
def runs():
    """Short runs (4 s at 1 ms) of the GBT model at 0.3 mdeg/s, without and with dither."""
    m = gbt()
    off = m.track(0.3 * MDEG, duration=4.0, dt=1e-3)
    # 1 ms on purpose (the figures, not the run's accuracy): the toolkit says it is coarse
    with pytest.warns(StepWarning, match="cannot resolve the dither"):
        on = m.track(0.3 * MDEG, dither=Dither(0.18 * DEG, 30.0, ramp=0.5), duration=4.0,
                     dt=1e-3)
    return m, off, on


def _labelled(fig: Figure, xunits: set[str], yunits: set[str]) -> None:
    """Every axes of ``fig`` with data has x and y labels carrying one of the units."""
    from matplotlib.figure import Figure

    assert isinstance(fig, Figure)
    axes = [ax for ax in fig.axes if ax.get_label() != "<colorbar>"]
    assert axes
    for ax in axes:
        if not (ax.lines or ax.collections):
            continue
        y = ax.get_ylabel()
        assert UNIT.search(y) and UNIT.search(y).group(1) in yunits, y
        shares_x = ax.get_shared_x_axes().get_siblings(ax)
        x_labels = [a.get_xlabel() for a in shares_x if a.get_xlabel()]
        assert x_labels, "no x label on the axes or its shared siblings"
        assert any(UNIT.search(x) and UNIT.search(x).group(1) in xunits for x in x_labels), \
            x_labels


def test_fig2_friction_law(runs):
    m, _, _ = runs
    fig = F.fig2_friction(m.friction)
    _labelled(fig, {"mdeg/s"}, {"N m"})
    ax = fig.axes[0]
    # the sliding branch sits at -Tc (friction opposes motion), the stuck range reaches Ts
    ys = np.concatenate([ln.get_ydata() for ln in ax.lines if len(ln.get_ydata()) > 2])
    assert np.isclose(ys.min(), -m.friction.Tc) and np.isclose(ys.max(), m.friction.Tc)
    assert ax.get_ylim()[1] > m.friction.Ts


def test_fig4_and_fig5_without_dither(runs):
    _, off, _ = runs
    fig4 = F.fig4_no_dither(off)
    _labelled(fig4, {"s"}, {"mdeg", "N m"})
    assert "cross-elevation" in fig4.axes[0].get_ylabel()
    assert "torque" in fig4.axes[1].get_ylabel()
    # the plotted curve is the simulated error in mdeg, not in rad
    line = fig4.axes[0].lines[0]
    assert np.allclose(line.get_ydata(), off["cross_elevation_error"] / MDEG)
    fig5 = F.fig5_pinion_motion(off)
    _labelled(fig5, {"s"}, {"mdeg", "deg", "mdeg/s", "deg/s"})
    assert "angle" in fig5.axes[0].get_ylabel() and "rate" in fig5.axes[1].get_ylabel()


def test_fig6_fig9_fig10_with_dither(runs):
    _, off, on = runs
    _labelled(F.fig6_dither_torque(on, zoom=0.2), {"s"}, {"N m"})
    _labelled(F.fig9_with_dither(on), {"s"}, {"mdeg", "deg"})
    fig10 = F.fig10_window(off, on, t0=3.0, t1=4.0)
    _labelled(fig10, {"s"}, {"mdeg", "μdeg"})
    assert sum(len(ax.lines) for ax in fig10.axes) == 4  # without and with, two panels
    for ax in fig10.axes:
        for ln in ax.lines:
            assert ln.get_xdata().min() >= 3.0 and ln.get_xdata().max() <= 4.0
        # a trace far smaller than its neighbour is not drawn flat on the neighbour's
        # scale: every trace spans at least a tenth of its own axis
        lo, hi = ax.get_ylim()
        for ln in ax.lines:
            assert np.max(np.abs(ln.get_ydata())) > 0.05 * max(abs(lo), abs(hi)), \
                ax.get_ylabel()
    with pytest.raises(ValueError, match="t1 > t0"):
        F.fig10_window(off, on, t0=4.0, t1=3.0)


def test_fig7_smooth_image():
    fig = F.fig7_smooth_image(("sine", "triangle", "square", "gaussian"), band=0.7)
    _labelled(fig, {"1"}, {"1"})
    ax = fig.axes[0]
    sine = [ln for ln in ax.lines if "sine dither" in ln.get_label()][0]
    x, y = sine.get_xdata(), sine.get_ydata()
    i = np.argmin(np.abs(x - 0.5))
    # eq. 12 with Tc = 1 at v = d0/2: -(2/pi) asin(1/2) = -1/3
    assert np.isclose(y[i], -(2 / np.pi) * np.arcsin(x[i]), rtol=1e-12)


def test_fig8_sweep_and_design_chart():
    a = np.linspace(0.05, 0.3, 6) * DEG
    sim = np.array([0.5, 0.2, 0.08, 0.07, 0.09, 0.12]) * MDEG
    fig = F.fig8_amplitude_sweep(a, sim, predicted=sim * 1.2, chosen=0.18 * DEG)
    _labelled(fig, {"deg/s"}, {"mdeg"})
    with pytest.raises(ValueError, match="one length"):
        F.fig8_amplitude_sweep(a, sim[:-1])
    f = np.array([10.0, 20.0, 30.0, 40.0])
    err = np.outer(f / 30.0, sim)
    chart = F.fig_design_chart(a, f, err, chosen=(0.18 * DEG, 30.0),
                               feasible=err < 0.3 * MDEG)
    _labelled(chart, {"deg/s"}, {"Hz"})
    with pytest.raises(ValueError, match="shape"):
        F.fig_design_chart(a, f, err.T)


def test_limit_cycle_and_parity_figures(runs):
    _, off, _ = runs
    from toolkit.analysis.limitcycle import compare_with_simulation, predict_limit_cycle
    from toolkit.models.telescope import gbt

    m = gbt()
    lc = predict_limit_cycle(m.plant, m.friction, inputs={"rate": 0.3 * MDEG})
    cyc = compare_with_simulation(m, prediction=lc, inputs={"rate": 0.3 * MDEG},
                                  outputs=["velocity", "cross_elevation_error"])
    fig = F.fig_limit_cycle(cyc, run=off, window=(2.0, 4.0))
    assert len(fig.axes) == 3
    _labelled(fig, {"s"}, {"mdeg", "mdeg/s"})
    # the orbit panels span one settled period, not the short run
    assert fig.axes[0].get_xlim()[1] == pytest.approx(cyc.period, rel=1e-3)
    with pytest.raises(ValueError, match="must hold the outputs"):
        F.fig_limit_cycle(cyc, output="pinion_torque")
    fig = F.fig_prediction_vs_simulation(["a", "b"], [1e-5, 2e-5], [1.1e-5, 1.5e-5])
    _labelled(fig, {"mdeg"}, {"mdeg"})
    with pytest.raises(ValueError, match="> 0"):
        F.fig_prediction_vs_simulation(["a"], [0.0], [1.0])


def test_robustness_figure():
    rate = np.array([0.1, 0.2, 0.3, 0.35]) * MDEG
    mu = np.array([0.0012, 0.0015, 0.0018, 0.002])
    cyc = np.array([True, True, False, True])
    q = np.array([True, False, False, True])
    fig = F.fig_robustness(rate, mu, cyc, q)
    _labelled(fig, {"mdeg/s"}, {"1"})
    counts = sorted(len(c.get_offsets()) for c in fig.axes[0].collections)
    assert counts == [1, 1, 2]  # quenched 2, not quenched 1, no cycle 1
    with pytest.raises(ValueError, match="one length"):
        F.fig_robustness(rate, mu[:3], cyc, q)


def test_decimation_keeps_the_envelope():
    # a 30 Hz sine over 40 s at 1 ms: 40,001 samples thinned to MAX_POINTS (+ the tail)
    t = np.arange(40001) * 1e-3
    y = np.sin(2 * np.pi * 30.0 * t) * (1 + t / 40)
    tt, yy = F.decimate(t, y)
    assert tt.size <= F.MAX_POINTS + 40001 // (F.MAX_POINTS // 2)
    assert np.all(np.diff(tt) >= 0)  # still a function of time
    assert yy.max() == y.max() and yy.min() == y.min()
    # every kept point is a sample of the trace, and each bin's extremes survive
    assert np.allclose(np.interp(tt, t, y), yy)
    bins = F.MAX_POINTS // 2
    k = 40001 // bins
    blocks = y[: bins * k].reshape(bins, k)
    kept = yy[: 2 * bins].reshape(bins, 2)
    assert np.array_equal(kept.max(axis=1), blocks.max(axis=1))
    assert np.array_equal(kept.min(axis=1), blocks.min(axis=1))


def test_missing_signal_is_named(runs):
    class Bare:
        t = np.arange(3.0)

        def __getitem__(self, name):
            raise KeyError(name)

    with pytest.raises(ValueError, match="cross_elevation_error"):
        F.fig4_no_dither(Bare())


def test_a_wrapped_title_never_parts_a_number_from_its_unit():
    from matplotlib.figure import Figure

    from toolkit.plotting.axes import titled

    fig = Figure(figsize=(8, 7.5))
    title = ("64-m azimuth, imperial: tracking at 0.3 mdeg/s, sine dither 0.88 deg/s at "
             "38.3 Hz, step 0.08144 ms")
    lines = titled(fig, title, None)._suptitle.get_text().split("\n")
    assert len(lines) == 2 and max(map(len, lines)) <= 12 * 8  # wrapped to the width
    assert " ".join(lines) == title  # nothing lost, plain spaces
    assert lines[1] == "0.08144 ms"  # the step moved whole, never "0.08144" / "ms"
