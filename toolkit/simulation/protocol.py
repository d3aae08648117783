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

Why no ramp (assumed: the paper does not say, and eq. 8 is a plain sine from t = 0). On
the three axes studied (:func:`toolkit.studies.ramp.ramp_study`,
docs/guide/dither-error.md: the built-in GBT-like model, its compliant-drive variant and
a 70-m class axis) the dither switched on at t = 0 leaves the window result nearest the
stationary one (the same run's maximum over a window 40 s and 80 s later). A ramp-in
prolongs the start: while the dither is weak the wheels stick, the first breakaway comes
later and the slow start-up transient of eq. 15 has less time to decay before 35 s. On
the built-in model (stiff drives) at 0.18 deg/s the maximum cross-elevation error over
35-40 s grows from 1.28 x its stationary value with no ramp to 2.5 x with a 5 s ramp. The structural
ringing an abrupt switch-on could excite is not seen: the elevation error, which the
modes carry, is within 1 % of its stationary value at every ramp. No ramp leaves the
window stationary either: the averaged system's slowest pole has not decayed by 35 s
where the dither is weak, and that remainder is part of the paper's protocol (the
design's prediction includes it, :attr:`RunProtocol.transient_time`, which
:func:`toolkit.design.validation.validate` uses). The design's own default
``transient_time`` stays 30 s, 5 s short of this protocol's: with 35 s one GBT variant's
design misses its validation target by 0.3 %, through an artefact of the default step
during the start-up (docs/guide/dither-error.md).

References
----------
.. [1] W. Gawronski and B. Parvin, "Radiotelescope low rate tracking using dither",
   JPL / AIAA 1997, eq. 8 (dither), section IV, Figs. 8-10 (35-40 s of a run from rest).
"""

from __future__ import annotations

from dataclasses import dataclass

from toolkit.core import checks as check
from toolkit.core.signature import keywords
from toolkit.core.units import DEG, MDEG
from toolkit.friction.dither import Dither

__all__ = ["RunProtocol", "PAPER_RUN", "ramp_text"]


@keywords
def ramp_text(ramp: float) -> str:
    """How a dither with a ramp-in of ``ramp`` s comes on, in words.

    Parameters
    ----------
    ramp : float
        Ramp-in time, s, >= 0.

    Returns
    -------
    str

    See Also
    --------
    RunProtocol.ramp_text
    """
    ramp = check.nonnegative("ramp", ramp)
    return "switched on at t = 0" if ramp == 0.0 else f"ramped in over {ramp:g} s"


@keywords
@dataclass(frozen=True)
class RunProtocol:
    """A tracking run from rest with a dither and its statistics window.

    Parameters
    ----------
    rate, duration, window, frequency, amplitude, waveform, ramp, dt, dt_dither
        The attributes of the same names.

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

    See Also
    --------
    toolkit.studies.ramp.ramp_study : the protocol's run with each ramp-in.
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

    def dither(self, *, amplitude: float | None = None, frequency: float | None = None,
               waveform: str | None = None) -> Dither:
        """The protocol's dither, or another amplitude, frequency or waveform run the
        same way (same ramp).

        Parameters
        ----------
        amplitude : float, optional
            Dither amplitude, rad/s (default the protocol's).
        frequency : float, optional
            Dither frequency, Hz (default the protocol's).
        waveform : str, optional
            Default the protocol's.

        Returns
        -------
        Dither
        """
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
