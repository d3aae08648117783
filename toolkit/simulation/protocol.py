"""The paper's dithered run, defined once: rate, duration, window, dither, ramp and step.

Every figure the toolkit sets beside the paper's section IV (the GBT calibration of
:mod:`toolkit.calibration.paper`, the mechanism study of :mod:`toolkit.studies.mechanism`, the
design
document of ``reports/``, the defaults of :func:`toolkit.design.validation.validate`,
:func:`toolkit.design.law_validation.check_laws` and the general fit
:mod:`toolkit.calibration.fitting`)
comes from runs of :data:`PAPER_RUN`, a frozen :class:`RunProtocol`:

- the axis starts at rest on the commanded trajectory at t = 0 and tracks at
  0.3 mdeg/s (azimuth) for 40 s; statistics (maxima of the absolute error,
  peak-to-peak) over 35-40 s (paper [1]_, section IV and Fig. 10);
- the dither, a 30 Hz sine of 0.18 deg/s added to the azimuth rate command (eq. 8), is
  switched on at t = 0 together with the rate command, without a ramp-in;
- step: 1 ms without dither (it resolves the stick-slip: halving it moves the
  peak-to-peak error by 0.03 %); with a dither the step that resolves it
  (:func:`toolkit.simulation.steps.resolving_step`).

Why no ramp (assumed: the paper does not say, and eq. 8 is a plain sine from t = 0).
On the three axes studied (:func:`ramp_study`, docs/guide/gbt-dithered.md: the built-in
GBT-like model, its stiff-drive variant and a 70-m class axis) the dither switched on at
t = 0 leaves the window result nearest the stationary one (the same run's maximum over
a window 40 s and 80 s later). A ramp-in prolongs the start: while the dither is weak
the wheels stick, the first breakaway comes later and the slow start-up transient of
eq. 15 has less time to decay before 35 s. On the stiff-drive model at 0.18 deg/s the
maximum cross-elevation error over 35-40 s grows from 1.28 x its stationary value with
no ramp to 2.5 x with a 5 s ramp. The structural ringing an abrupt switch-on could
excite is not seen: the elevation error, which the modes carry, is within 1 % of its
stationary value at every ramp. No ramp leaves the window stationary either: the
averaged system's slowest pole has not decayed by 35 s where the dither is weak, and
that remainder is part of the paper's protocol (the design's prediction includes it,
:attr:`RunProtocol.transient_time`, which :func:`toolkit.design.validation.validate` uses).
The design's own default ``transient_time`` stays 30 s, 5 s short of this protocol's:
with 35 s one GBT variant's design misses its validation target by 0.3 %, through an
artefact of the default step during the start-up (docs/guide/gbt-dithered.md).

References
----------
.. [1] W. Gawronski and B. Parvin, "Radiotelescope low rate tracking using dither",
   JPL / AIAA 1997, eq. 8 (dither), section IV, Figs. 8-10 (35-40 s of a run from rest).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from toolkit.core import checks as check
from toolkit.core import summary as _summary
from toolkit.core.units import DEG, MDEG
from toolkit.friction.dither import Dither

__all__ = ["RunProtocol", "PAPER_RUN", "ramp_study", "RampStudy", "ramp_text"]


def ramp_text(ramp: float) -> str:
    """How a dither with a ramp-in of ``ramp`` s comes on, in words."""
    ramp = check.nonnegative("ramp", ramp)
    return "switched on at t = 0" if ramp == 0.0 else f"ramped in over {ramp:g} s"


@dataclass(frozen=True)
class RunProtocol:
    """A tracking run from rest with a dither and its statistics window.

    Attributes
    ----------
    rate : float
        Tracking rate, rad/s (azimuth), > 0.
    duration : float
        Simulated time, s.
    window : (float, float)
        Window of the statistics, s, inside ``[ramp, duration]``.
    frequency : float
        Dither frequency, Hz.
    amplitude : float
        Dither amplitude, rad/s (azimuth rate command).
    waveform : str
        Dither waveform (:class:`toolkit.friction.dither.Dither`).
    ramp : float
        Raised-cosine ramp-in of the dither, s (0: switched on at t = 0).
    dt : float
        Step of the runs without dither, s.
    dt_dither : float or None
        Step of the runs with a dither, s; None: the step that resolves it
        (:func:`toolkit.simulation.steps.resolving_step`).
    """

    rate: float
    duration: float
    window: tuple
    frequency: float
    amplitude: float
    waveform: str = "sine"
    ramp: float = 0.0
    dt: float = 1e-3
    dt_dither: float | None = None

    def __post_init__(self):
        check.positive("rate", self.rate)
        check.positive("duration", self.duration)
        check.positive("frequency", self.frequency)
        check.nonnegative("amplitude", self.amplitude)
        check.nonnegative("ramp", self.ramp)
        check.positive("dt", self.dt)
        if self.dt_dither is not None:
            check.positive("dt_dither", self.dt_dither)
        object.__setattr__(self, "window",
                           check.time_window("window", self.window, self.ramp,
                                             self.duration))
        Dither(self.amplitude, self.frequency, self.waveform)  # validates the waveform

    def dither(self, amplitude: float | None = None, frequency: float | None = None,
               waveform: str | None = None) -> Dither:
        """The protocol's dither, or another amplitude (rad/s), frequency (Hz) or
        waveform run the same way (same ramp)."""
        return Dither(self.amplitude if amplitude is None else amplitude,
                      self.frequency if frequency is None else frequency,
                      self.waveform if waveform is None else waveform, ramp=self.ramp)

    @property
    def transient_time(self) -> float:
        """Time from the dither at full amplitude to the window's start, s (the design's
        ``DesignSettings.transient_time`` for this protocol)."""
        return self.window[0] - self.ramp

    def ramp_text(self) -> str:
        """How the dither comes on, in words (:func:`ramp_text`)."""
        return ramp_text(self.ramp)

    def describe(self) -> str:
        """The protocol in one sentence (units at the edge)."""
        return (f"{self.duration:g} s from rest at {self.rate / MDEG:g} mdeg/s, "
                f"{self.frequency:g} Hz {self.waveform} dither of "
                f"{self.amplitude / DEG:g} deg/s {self.ramp_text()}, statistics over "
                f"{self.window[0]:g}-{self.window[1]:g} s; step "
                f"{self.dt * 1e3:g} ms without dither, "
                + ("the step that resolves the dither with it" if self.dt_dither is None
                   else f"{self.dt_dither * 1e3:g} ms with it"))


#: The paper's run (section IV): 40 s from rest at 0.3 mdeg/s, 30 Hz sine of 0.18 deg/s
#: switched on at t = 0, statistics over 35-40 s; see the module docstring for the ramp.
PAPER_RUN = RunProtocol(rate=0.3 * MDEG, duration=40.0, window=(35.0, 40.0),
                        frequency=30.0, amplitude=0.18 * DEG)


@dataclass(repr=False)
class RampStudy(_summary.Summary):
    """Maxima over several windows of one long run per ramp (:func:`ramp_study`).

    Attributes
    ----------
    ramps : tuple of float
        Ramp-in times, s.
    windows : tuple of (float, float)
        The protocol's window first, then the later ones, s.
    max_xel, max_el : numpy.ndarray
        Maximum absolute cross-elevation and elevation error, rad, shape
        (ramps, windows).
    stuck_fraction : numpy.ndarray
        Fraction of window steps stuck, shape (ramps, windows).
    amplitude, frequency, dt : float
        rad/s, Hz, s.
    """

    ramps: tuple
    windows: tuple
    max_xel: np.ndarray
    max_el: np.ndarray
    stuck_fraction: np.ndarray
    amplitude: float
    frequency: float
    dt: float

    def _summary(self):
        (a, b), (c, d) = self.windows[0], self.windows[-1]
        return (f"RampStudy: max errors over {a:g}-{b:g} s against {c:g}-{d:g} s, "
                f"{len(self.ramps)} ramps", [
                    ("dither amplitude", self.amplitude, "deg/s"),
                    ("dither frequency", self.frequency, "Hz"),
                    ("step", self.dt, "ms"),
                    ("ramps", np.asarray(self.ramps), "s"),
                    (f"max |cross-el| {a:g}-{b:g} s", self.max_xel[:, 0], "mdeg"),
                    (f"max |cross-el| {c:g}-{d:g} s", self.max_xel[:, -1], "mdeg"),
                    ("first / last window", self.stationary_ratio(), "1"),
                    (f"max |elevation| {a:g}-{b:g} s", self.max_el[:, 0], "mdeg")])

    def stationary_ratio(self) -> np.ndarray:
        """Each ramp's cross-elevation maximum over the first window divided by that over
        the last (1: the first window already holds the stationary result)."""
        return self.max_xel[:, 0] / self.max_xel[:, -1]

    def table(self) -> str:
        """Markdown: one row per ramp, max xel and el per window in mdeg."""
        head = ["ramp (s)"] + [f"xel {a:g}-{b:g} s" for a, b in self.windows] + [
            f"el {a:g}-{b:g} s" for a, b in self.windows] + ["first / last xel"]
        lines = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
        for i, r in enumerate(self.ramps):
            cells = [f"{r:g}"] + [f"{x / MDEG:.4g}" for x in self.max_xel[i]] + [
                f"{x / MDEG:.4g}" for x in self.max_el[i]] + [
                f"{self.stationary_ratio()[i]:.3f}"]
            lines.append("| " + " | ".join(cells) + " |")
        return "\n".join(lines) + "\n"


def ramp_study(model, ramps=(0.0, 1.0, 2.0, 5.0), amplitude: float | None = None,
               protocol: RunProtocol = PAPER_RUN, later=(40.0, 80.0),
               workers: int = 2) -> RampStudy:
    """The protocol's run with each ramp-in, extended so that the same maxima can be
    read over later windows.

    Parameters
    ----------
    model : toolkit.models.telescope.TelescopeModel
        Any axis model (plant with ``rate`` and ``dither`` inputs, and its friction).
    ramps : sequence of float
        Ramp-in times, s, each >= 0 and <= the window's start.
    amplitude : float, optional
        Dither amplitude, rad/s; default the protocol's.
    protocol : RunProtocol
    later : sequence of float
        Shifts of the window, s, > 0: the run lasts ``duration + max(later)``.
    workers : int

    Returns
    -------
    RampStudy
        At the step that resolves the dither (the protocol's rule).
    """
    from toolkit.simulation.simulator import simulate_batch

    rs = tuple(check.finite_array("ramps", ramps, nonneg=True).ravel())
    for r in rs:
        check.in_range("ramps", r, 0.0, protocol.window[0])
    shifts = tuple(check.finite_array("later", later, positive_=True).ravel())
    a = protocol.amplitude if amplitude is None else check.positive("amplitude", amplitude)
    windows = (protocol.window,) + tuple((protocol.window[0] + s, protocol.window[1] + s)
                                         for s in shifts)
    cases = [{"inputs": {"rate": protocol.rate,
                         "dither": Dither(a, protocol.frequency, protocol.waveform,
                                          ramp=r)}} for r in rs]
    runs = simulate_batch(model.plant, cases, protocol.duration + max(shifts),
                          protocol.dt_dither, friction=model.friction, workers=workers)
    shape = (len(rs), len(windows))
    xel, el, st = np.empty(shape), np.empty(shape), np.empty(shape)
    for i, res in enumerate(runs):
        for j, (t0, t1) in enumerate(windows):
            xel[i, j] = res.max_abs("cross_elevation_error", t0, t1)
            el[i, j] = res.max_abs("elevation_error", t0, t1)
            st[i, j] = res.stuck_fraction(t0, t1)
    return RampStudy(tuple(float(r) for r in rs), windows, xel, el, st, float(a),
                     protocol.frequency, float(runs[0].dt))


def main(argv=None) -> int:
    """``python -m toolkit.simulation.protocol [--model gbt|gbt-dithered | --config FILE]
    [--set NAME=VALUE ...] [--amplitude DEG_S ...] [--frequency HZ] [--dt S]``: the ramp study
    (:func:`ramp_study`) as Markdown."""
    import argparse
    import dataclasses

    from toolkit.studies.mechanism import model_arguments, model_of

    ap = argparse.ArgumentParser(prog="python -m toolkit.simulation.protocol",
                                 description="The paper's run with each ramp-in of the "
                                 "dither, against the same run's later windows.")
    model_arguments(ap, default="gbt-dithered")
    ap.add_argument("--amplitude", type=float, nargs="+", default=[PAPER_RUN.amplitude / DEG],
                    metavar="DEG_S", help="dither amplitudes, deg/s (default 0.18)")
    ap.add_argument("--frequency", type=float, default=PAPER_RUN.frequency, metavar="HZ",
                    help="dither frequency, Hz (default 30)")
    ap.add_argument("--dt", type=float, default=None, metavar="S",
                    help="simulator step, s (default the step that resolves the dither)")
    args = ap.parse_args(argv)
    model, over = model_of(args)
    proto = dataclasses.replace(
        PAPER_RUN, frequency=check.positive("--frequency", args.frequency),
        dt_dither=None if args.dt is None else check.positive("--dt", args.dt))
    print(f"Model: {model.name}" + "".join(f", {k} = {v}" for k, v in over.items())
          + f". Protocol (the dither's amplitude, frequency and step as below): "
          f"{PAPER_RUN.describe()}.")
    for a in args.amplitude:
        st = ramp_study(model, amplitude=check.positive("--amplitude", a) * DEG,
                        protocol=proto)
        print(f"\n{a:g} deg/s at {st.frequency:g} Hz (step {st.dt * 1e3:.4g} ms), "
              f"maxima in mdeg:\n")
        print(st.table(), end="")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
