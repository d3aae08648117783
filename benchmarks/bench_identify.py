"""Identification of the friction from a 60 s log at 1 kHz (60000 samples of a slow
track with stick-slip on a 45-m class axis, made at a 0.25 ms step with sensor noise),
the whole fit as ``dither identify`` runs it: the growing-horizon search, the repeat at
half the step, the Jacobian, the likelihood-ratio bounds and the bootstrap.

Target (an absolute bound, the one of the identification's specification, on these
shared 2-core machines): under 30 s. The accuracy figures are recorded beside it.
"""

from __future__ import annotations

import sys
import tempfile
import time
import warnings
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]

#: an absolute bound, s (not a ratio): the identification of a 60 s log at 1 kHz
TARGETS = {"identify_60s_log_s": ("<", 30.0)}


def run() -> dict:
    sys.path.insert(0, str(ROOT))
    from tests.identification.log_helpers import (
        AXIS_45M,
        TRUE_A,
        TRUE_MU,
        make_log,
        slow_track,
    )
    from toolkit.errors import IdentificationWarning
    from toolkit.identification.fit import identify
    from toolkit.identification.logs import log_from_columns
    from toolkit.models.telescope import from_toml

    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "axis-45m.toml"
        path.write_text(AXIS_45M)
        model = from_toml(path)
    log = log_from_columns(make_log(model, slow_track(), duration=60.0, seed=7),
                           name="track-60s.csv")
    short = log_from_columns(make_log(model, slow_track(), duration=3.0, seed=8),
                             name="warm-up.csv")
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", IdentificationWarning)
        identify(model, [short], step_check=False, bootstrap=20)  # compile the kernels
        t0 = time.perf_counter()
        res = identify(model, [log])
    elapsed = time.perf_counter() - t0
    out = {"identify_60s_log_s": round(elapsed, 3), "samples": int(log.t.size),
           "simulations": res.runs,
           "mu_error_percent": round(100 * (res.values["mu"] / TRUE_MU - 1), 4),
           "a_error_percent": round(100 * (res.values["a"] / TRUE_A - 1), 4),
           "mu_in_interval": bool(res.intervals["mu"][0] <= TRUE_MU <= res.intervals["mu"][1]),
           "a_in_interval": bool(res.intervals["a"][0] <= TRUE_A <= res.intervals["a"][1])}
    print(f"identify, 60 s log at 1 kHz: {elapsed:.2f} s, {res.runs} simulations; "
          f"mu off by {out['mu_error_percent']} %, a by {out['a_error_percent']} %")
    return out
