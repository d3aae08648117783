"""Speed of an axis file's run with every mesh's play (``dither simulate --backlash
exact``) against the lumped run it replaces.

On the counter-torqued 34-m pair of tests/analysis/test_gap_run.py at 0.05 mdeg/s, a 3 s
run at the resolving step of a 100 Hz dither (31.2 us, 96 184 steps), after a warm-up:

- ``lumped_s``: ``TelescopeModel.track`` under the design's dither (meshes closed), s;
- ``gaps_closed_s``: :func:`toolkit.analysis.gap_run.track_gaps` of the same run (no
  switch: a few long runs of the reference simulator), s;
- ``gaps_open_s``: the same at twice the smallest backlash limit (both meshes open every
  dither period, 898 switches), s;
- ``closed_over_lumped``, ``open_over_lumped``: their ratios to the lumped run (targets:
  the closed run within 3 x the lumped one; the clattering one within 60 x, each switch
  costing a restart of the reference simulator, its plant discretised and checked, and a
  root search on matrix exponentials, 2 to 5 ms a switch).
"""

from __future__ import annotations

import statistics
import tempfile
import time
import warnings
from pathlib import Path

# ratios of runs measured here, on the same machine and load
TARGETS = {"closed_over_lumped": ("<=", 3.0), "open_over_lumped": ("<=", 60.0)}

REPEATS = 3
DURATION = 3.0


def _timed(f) -> float:
    times = []
    for _ in range(REPEATS):
        t0 = time.perf_counter()
        f()
        times.append(time.perf_counter() - t0)
    return statistics.median(times)


def run() -> dict:
    from tests.analysis.test_gap_run import PAIR, RAMP, RATE
    from toolkit.analysis.gap_run import track_gaps
    from toolkit.design.drives import select_for_drives
    from toolkit.friction.dither import Dither
    from toolkit.models.telescope import from_toml
    from toolkit.simulation.steps import resolving_step

    with tempfile.TemporaryDirectory() as tmp:
        p = Path(tmp) / "pair.toml"
        p.write_text(PAIR)
        m = from_toml(p)
    dd = select_for_drives(m, rate=RATE)
    limit = min(x.amplitude_limit for ms in dd.report.margins for x in ms)
    calm = Dither(dd.design.amplitude, dd.design.frequency, ramp=RAMP)
    loud = Dither(2.0 * limit, dd.design.frequency, ramp=RAMP)
    dt = resolving_step(m.plant, m.friction, inputs={"rate": RATE, "dither": calm})[0]
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        track_gaps(m, RATE, dither=calm, duration=0.1, dt=dt)  # warm-up (compiling)
        lumped = _timed(lambda: m.track(RATE, dither=calm, duration=DURATION, dt=dt))
    closed = _timed(lambda: track_gaps(m, RATE, dither=calm, duration=DURATION, dt=dt))
    runs = []
    opened = _timed(lambda: runs.append(track_gaps(m, RATE, dither=loud, duration=DURATION,
                                                   dt=dt)))
    switches = len(runs[-1].switches)
    print(f"{DURATION:g} s at dt = {dt * 1e6:.4g} us: lumped {lumped:.3f} s, with the play "
          f"(closed) {closed:.3f} s, at 2 x the backlash limit {opened:.3f} s "
          f"({switches} switches)")
    return {"lumped_s": lumped, "gaps_closed_s": closed, "gaps_open_s": opened,
            "closed_over_lumped": closed / lumped, "open_over_lumped": opened / lumped,
            "switches": switches, "dt_s": dt}
