"""Every sentence of the design document true for its axis: the text of built documents
checked against the context they were computed from.

Four axes of this file's own and the built-in model, one verdict each: a 64-m axis that
limit-cycles at 0.02 mdeg/s, a 20-m axis in irregular stick-slip at 0.02 mdeg/s and
sliding steadily at 0.3 mdeg/s (no dither needed), and a 20-m axis whose controller is too
slow for any dither (infeasible). For each document:

- every number printed with a unit of time, frequency, rate or angle (s, ms, Hz, deg/s,
  mdeg/s, mdeg, μdeg) is a value the context holds (a result, a parameter, a setting, a
  number inside a reason it gives), to the digits printed;
- the verdict is the context's, stated once, with no text of another verdict (no
  "Chosen dither" when none is needed, no stick-slip narrative for a sliding axis, no
  verdict table contradicting the exact analysis);
- outside the paper's case, no text of the paper's telescope or of its dither;
- no warning is raised by the build.

Each document is one quick build (10-20 s), so the module is slow; they share one cache.
"""

from __future__ import annotations

import dataclasses
import math
import re
import unicodedata
import warnings

import numpy as np
import pytest

from reports import friction_model
from reports.build import Options, build
from reports.context import PAPER, Context
from reports.snippets import negligible, window_stats
from tests.example_axes import OWN_DRIVES
from toolkit.core.units import DEG, MDEG, display_units

#: one pytest-xdist worker runs this module (tests/conftest.py): both documents are one
#  module fixture, a quick build each
ONE_WORKER = True

pytestmark = pytest.mark.slow

#: axes of this test's own (not tests/example_axes.py): a 64-m and a 20-m class axis on
#: the built-in base, with servos fast enough for a dither, and the 20-m one with a slow
#: controller; both with their own compliant drive chain and servo (OWN_DRIVES)
AXIS_64M = """name = "64-m azimuth"
base = "gbt"
[parameters]
moving_mass = "2.5e6 kg"
track_radius = "18 m"
gear_stiffness = "6e4 kN m/rad"
sample_rate = "500 Hz"
""" + OWN_DRIVES
AXIS_20M = """name = "20-m azimuth"
base = "gbt"
[parameters]
moving_mass = "1.5e5 kg"
track_radius = "6 m"
gear_stiffness = "1e4 kN m/rad"
sample_rate = "400 Hz"
""" + OWN_DRIVES
AXIS_20M_SLOW = AXIS_20M.replace('"20-m azimuth"', '"20-m azimuth, 150 Hz servo"').replace(
    '"400 Hz"', '"150 Hz"')

#: (axis file text or None for the built-in model, rate in mdeg/s, the verdict)
CASES = {
    "built-in": (None, 0.3, "cycling"),
    "64m-cycling": (AXIS_64M, 0.02, "cycling"),
    "20m-irregular": (AXIS_20M, 0.02, "cycling"),
    "20m-sliding": (AXIS_20M, 0.3, "not needed"),
    "20m-infeasible": (AXIS_20M_SLOW, 0.02, "infeasible"),
}

#: the units whose numbers are checked, and their size in SI
UNITS = {"Hz": 1.0, "deg/s": DEG, "mdeg/s": MDEG, "mdeg": MDEG, "μdeg": 1e-3 * MDEG,
         "ms": 1e-3, "s": 1.0, "steps per": 1.0}
_NUMBER = re.compile(r"(?<![\w.\-−])(−?\d+(?:\.\d+)?)(?: × 10(−?\d+))?\s?"
                     r"(Hz|deg/s|mdeg/s|mdeg|μdeg|ms|steps per|s)(?![\w/²])")

#: numbers the document's own layout sets, not the model: the last 0.2 s of Fig. 6 (the
#: figure's zoom), and the unit note "1 μdeg = 0.001 mdeg" of the paper's summary
LAYOUT = (0.2, 1e-3 * MDEG)

#: the paper's telescope and dither, which only the paper's case may name
PAPER_TEXT = ("GBT", "Green Bank", "0.18 deg/s", "30 Hz dither", "33 steps", "(paper: ",
              "paper, no dither", "paper's dither", "stiff drive", "gbt_")


def _text(pdf) -> str:
    import pypdf

    reader = pypdf.PdfReader(pdf)
    text = "\n".join(p.extract_text() for p in reader.pages)
    return " ".join(unicodedata.normalize("NFKC", text).split())


@pytest.fixture(scope="module")
def documents(tmp_path_factory):
    """Each case built once (quick), with the context it was computed from (read back
    from the build's cache) and the warnings the build raised."""
    root = tmp_path_factory.mktemp("text")
    out, cache = root / "out", root / "cache"
    docs = {}
    for key, (axis, rate, verdict) in CASES.items():
        config = None
        if axis is not None:
            config = root / f"{key}.toml"
            config.write_text(axis)
        opts = Options(config=config, out=out, rate=rate * MDEG, quick=True, cache_dir=cache)
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            result = build(opts, progress=lambda s: None)
        ctx = Context(opts, progress=lambda s: None)
        docs[key] = (result, _text(result.path), ctx, verdict, list(caught))
    return docs


# ---------------------------------------------------------------------------------------
# the values a context holds
# ---------------------------------------------------------------------------------------
def _harvest(obj, out: set, depth: int = 0, seen: set | None = None) -> None:
    """Every finite number reachable from ``obj`` (SI), and those written with a unit in
    its strings (converted to SI), into ``out``."""
    seen = set() if seen is None else seen
    if depth > 8 or id(obj) in seen:
        return
    if isinstance(obj, bool) or obj is None:
        return
    if isinstance(obj, int | float | np.integer | np.floating):
        if math.isfinite(float(obj)) and abs(float(obj)) < 1e30:
            out.add(float(obj))
        return
    if isinstance(obj, str):
        for mant, exp, unit in _NUMBER.findall(display_units(obj).replace("-", "−")):
            out.add(_value(mant, exp) * UNITS[unit])
        return
    seen.add(id(obj))
    if isinstance(obj, np.ndarray):
        if isinstance(obj, np.ma.MaskedArray):
            obj = obj.filled(np.nan)
        if obj.dtype.kind in "fiu" and obj.size <= 500:
            out.update(float(x) for x in obj.ravel() if math.isfinite(x) and abs(x) < 1e30)
        return
    if type(obj).__module__.startswith(("control", "matplotlib")):
        return
    if isinstance(obj, dict):
        items = list(obj.values()) + [k for k in obj if isinstance(k, str)]
    elif isinstance(obj, list | tuple | set | frozenset):
        items = list(obj)
    elif dataclasses.is_dataclass(obj):
        items = [getattr(obj, f.name, None) for f in dataclasses.fields(obj)]
    elif hasattr(obj, "__dict__"):
        items = [v for v in vars(obj).values() if not callable(v)]
    else:
        return
    for item in items:
        _harvest(item, out, depth + 1, seen)


def _held(ctx) -> set:
    """The numbers the document's context holds: the model, the design, every run's
    window statistics, the predictions, the validation, the robustness study, the
    friction-law checks, the steps and the protocol (SI)."""
    vals: set = set()
    m = ctx.model
    _harvest([m.params, m.friction, m.margins(), getattr(m, "wheel_ratio", None),
              m.pinion_friction], vals)
    _harvest([ctx.design, ctx.predictions, ctx.settled, ctx.window, ctx.duration, ctx.dt,
              ctx.window[1] - ctx.window[0], ctx.stuck_threshold, ctx.rate], vals)
    cyc = ctx.settled[0]
    if cyc is not None:  # the interval between breakaways, "about" period / events
        vals.add(cyc.period / cyc.events_per_period)
    runs = [ctx.run_off]
    if ctx.dithered:
        d = ctx.chosen_dither
        runs += [ctx.run_on, ctx.run_on_coarse]
        dt_on = ctx.dither_dt(d)
        _harvest([d, dt_on, 1.0 / (dt_on * d.frequency), 1.0 / (ctx.dt * d.frequency),
                  ctx.validation, ctx.robustness, friction_model._checks(ctx)], vals)
    if ctx.paper_case:
        runs += [ctx.run_paper]
        _harvest([PAPER, ctx.dither_dt(ctx.run_paper_dither)], vals)
    for res in runs:
        _harvest(window_stats(res, ctx), vals)
    _harvest(ctx.error_budget, vals)  # the error-budget section's table
    vals.update(LAYOUT)
    return vals


def _value(mant: str, exp: str) -> float:
    return float(mant.replace("−", "-")) * 10.0 ** int((exp or "0").replace("−", "-"))


def _unheld(text: str, held: set) -> list[str]:
    """The numbers with a unit in ``text`` that no held value gives, to the digits
    printed."""
    held_arr = np.array(sorted(held))
    missing = []
    for match in _NUMBER.finditer(text):
        mant, exp, unit = match.groups()
        shown = _value(mant, exp)
        digits = len(mant.replace("−", "").replace(".", "").lstrip("0")) or 1
        ulp = 10.0 ** (math.floor(math.log10(abs(shown))) - digits + 1) if shown else 1e-300
        cand = held_arr / UNITS[unit]
        if not np.any(np.abs(cand - shown) <= 0.5 * ulp * (1 + 1e-9) + 1e-12 * abs(shown)):
            missing.append(match.group(0))
    return missing


def _without_parameter_table(text: str) -> str:
    """The text without the table of the model's parameters, whose notes are the axis
    file's own words (the built-in base names the GBT there, as where a value came from)."""
    start = text.find("parameter value coordinate provenance")
    end = text.find("Parameters of the model, with units")
    return text[:start] + text[end:] if 0 <= start < end else text


# ---------------------------------------------------------------------------------------
# the tests
# ---------------------------------------------------------------------------------------
@pytest.mark.parametrize("case", list(CASES))
def test_every_number_is_one_the_context_holds(documents, case):
    result, text, ctx, _, _ = documents[case]
    unheld = _unheld(_without_parameter_table(text), _held(ctx))
    assert not unheld, unheld


def test_the_number_check_finds_a_number_not_held(documents):
    # the check itself: numbers the context does not hold are reported, in each unit
    _, _, ctx, _, _ = documents["64m-cycling"]
    typed = ["1.2345 mdeg", "7.771 Hz", "33.37 steps per", "0.4321 deg/s", "12.34 ms",
             "9.876 μdeg", "0.1357 mdeg/s", "123.4 s"]
    assert _unheld(", ".join(typed), _held(ctx)) == typed


@pytest.mark.parametrize("case", list(CASES))
def test_the_verdict_is_the_contexts_and_only_it(documents, case):
    result, text, ctx, verdict, _ = documents[case]
    off = window_stats(ctx.run_off, ctx)
    # section 1 (the text after the table of contents, up to section 2's heading)
    summary = text.split("1 Summary", 2)[2].split("2 The model", 1)[0]
    expected = {"cycling": ctx.dithered and off["cycling"],
                "not needed": not ctx.needed and not off["cycling"],
                "infeasible": ctx.needed and not ctx.feasible}
    assert expected[verdict], (case, verdict, ctx.design.undithered)
    if verdict == "not needed":
        assert "no dither needed: do not dither at this rate" in summary.lower()
        assert "Chosen dither" not in text and "larger" not in text
        assert "Do not dither at this rate" in text  # section 6 says it too
    elif verdict == "infeasible":
        assert "no feasible dither" in summary and "Chosen dither" not in text
        assert "do not dither" not in text.lower()
    else:
        assert "limit-cycles" in summary and "Chosen dither" in summary
        assert "do not dither" not in text.lower()
    # the stick-slip narrative only where the wheels stick in the window
    assert ("stick again" in text) == bool(off["cycling"])
    # a pointing error that is numerically zero is said to be, never divided by
    if negligible(off["max_xel"]):
        assert "numerically zero" in text
    # the verdict table agrees with the exact analysis's own verdict
    motion = str(ctx.predictions["exact"].motion)
    if motion in ("cycle", "irregular", "stuck"):
        assert re.search(r"stick-slip \(exact\) yes \([^)]*\) (yes agrees|no \*?disagrees)",
                         text), motion
    elif motion == "sliding":
        assert re.search(r"stick-slip \(exact\) no \(steady sliding\) (no agrees|yes "
                         r"\*?disagrees)", text), motion
    if motion == "irregular":
        assert "irregular stick-slip" in text


@pytest.mark.parametrize("case", [c for c in CASES if c != "built-in"])
def test_no_text_of_the_papers_telescope_outside_its_case(documents, case):
    _, text, ctx, _, _ = documents[case]
    assert not ctx.paper_case
    body = _without_parameter_table(text)
    found = [p for p in PAPER_TEXT if p in body]
    assert not found, found


def test_the_papers_case_sets_its_numbers_beside_the_models(documents):
    _, text, ctx, _, _ = documents["built-in"]
    assert ctx.paper_case
    assert "paper: 1.4 mdeg" in text and "0.18 deg/s" in text and "(paper: 0.08 mdeg)" in text


@pytest.mark.parametrize("case", list(CASES))
def test_no_warning_reaches_the_terminal(documents, case):
    caught = documents[case][4]
    assert not caught, [f"{w.category.__name__}: {w.message}" for w in caught]


def test_each_document_has_its_own_name(documents):
    names = [r.path.name for r, *_ in documents.values()]
    assert len(set(names)) == len(names), names
    # the same axis at two rates: two documents, both kept
    assert all(r.path.exists() for r, *_ in documents.values())
    assert documents["built-in"][0].path.name == "dither-design_quick.pdf"
    assert documents["20m-sliding"][0].path.name.endswith("_quick.pdf")
    assert "_0.02mdeg-s_quick" in documents["20m-irregular"][0].path.name
