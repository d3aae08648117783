"""The ramp-in study of the paper's dithered run: the run of
:data:`~toolkit.simulation.protocol.PAPER_RUN` with each ramp-in of the dither, against
the same run's later windows (why the protocol switches the dither on at t = 0 without a
ramp: :mod:`toolkit.simulation.protocol`).

From the command line, ``python -m toolkit.studies.ramp`` prints the study as Markdown.
"""

from __future__ import annotations

import argparse
import dataclasses
from dataclasses import dataclass

import numpy as np

from toolkit.core import checks as check
from toolkit.core import summary as _summary
from toolkit.core.signature import keywords
from toolkit.core.units import DEG, MDEG
from toolkit.friction.dither import Dither
from toolkit.simulation.protocol import PAPER_RUN, RunProtocol
from toolkit.simulation.simulator import simulate_batch
from toolkit.studies.mechanism import model_arguments, model_of

__all__ = ["RampStudy", "ramp_study", "main"]


@keywords
@dataclass(repr=False)
class RampStudy(_summary.Summary):
    """Maxima over several windows of one long run per ramp (:func:`ramp_study`).

    Parameters
    ----------
    ramps, windows, max_xel, max_el, stuck_fraction, amplitude, frequency, dt
        The attributes of the same names.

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


@keywords
def ramp_study(model, *, ramps=(0.0, 1.0, 2.0, 5.0), amplitude: float | None = None,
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
        The run (rate, duration, window, dither frequency and waveform, step).
    later : sequence of float
        Shifts of the window, s, > 0: the run lasts ``duration + max(later)``.
    workers : int
        Threads of the batch (:func:`toolkit.simulation.simulator.simulate_batch`).

    Returns
    -------
    RampStudy
        At the step that resolves the dither (the protocol's rule).

    See Also
    --------
    toolkit.simulation.protocol.RunProtocol : the run.
    """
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
                          dt=protocol.dt_dither, friction=model.friction, workers=workers)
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
    """``python -m toolkit.studies.ramp [--model gbt|gbt-soft-drive | --config FILE]
    [--set NAME=VALUE ...] [--amplitude DEG_S ...] [--frequency HZ] [--dt S]``: the ramp
    study (:func:`ramp_study`) as Markdown.

    Parameters
    ----------
    argv : list of str, optional
        The arguments (default ``sys.argv[1:]``).

    Returns
    -------
    int
        The exit status, 0.
    """
    ap = argparse.ArgumentParser(prog="python -m toolkit.studies.ramp",
                                 description="The paper's run with each ramp-in of the "
                                 "dither, against the same run's later windows.")
    model_arguments(ap)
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
