"""The directed attacks of the trust audit, kept as one parametrised table.

Every case is a command line run through the installed ``dither`` entry in this process
(:func:`tests.cli_helpers.run_main`) with input that must be refused: bad units, huge
and tiny magnitudes, deep nesting, long base chains, too many modes, huge grids and
worker counts, unwritable and package paths, a full disk, unstable loops, calibration
bounds outside a parameter's range, bad values of the options, long names. Each must end
with exit status 2, exactly one line on stderr naming what the user gave (the option,
the key of the file, or the path), no traceback, nothing on stdout, and nothing written:
the case's folder and the package's model files byte for byte as before.

The families are generated (each kind of input against each place it can be given), so
that the table holds several hundred cases; all but the faults of a full disk (which
show only when the file is written, after a short run) are refused before any model is
run, so that the table takes under half a minute of one core. The attacks whose right
outcome is not a refusal (forged cache records, names that slug alike) are at the end,
with the property that matters asserted for each.
"""

from __future__ import annotations

import errno
import hashlib
import json
import os
import tempfile
import time
from dataclasses import dataclass, field
from pathlib import Path

import pytest
from cli_helpers import run_main

import reports
import toolkit
from tests.example_axes import AXIS_34M, AXIS_70M
from toolkit.core import files
from toolkit.core.resources import max_workers
from toolkit.models.schema import BUILT_IN_FILES

PKG = Path(toolkit.__file__).resolve().parent
REPORTS = Path(reports.__file__).resolve().parent
HEAD = 'name = "audit axis"\nbase = "gbt"\n[parameters]\n'
SHORT = ("--duration", "1s", "--dt", "1ms", "--window", "0.5s", "1s")
SWEEP1 = ("sweep", "--amplitude", "0deg/s", *SHORT, "--workers", "1", "--no-progress")
TARGETS = ('[parameters.mu]\nbounds = [0.001, 0.002]\n[[target]]\n'
           'quantity = "breakaway_torque"\nvalue = "180 N m"\ntolerance = "1 %"\n')
#: a file name no case may leave anywhere
NEW = "audit-written-by-no-command"


@dataclass(frozen=True)
class Case:
    """One attack: the command line (``{w}`` is the case's folder), the words the one
    line of stderr must hold, the files to lay out first (name -> text or bytes), and
    an optional setup (folder, monkeypatch) -> None."""

    argv: tuple
    names: tuple
    files: dict = field(default_factory=dict)
    setup: object = None
    #: one of these must be in the line too (the option or the path it names)
    any_of: tuple = ()
    #: whether stdout must be empty: a fault of the disk shows after the work's report
    quiet: bool = True


CASES: dict[str, tuple[str, Case]] = {}  # id -> (family, case)


def add(family: str, ident: str, case: Case) -> None:
    key = f"{family}: {ident}"
    assert key not in CASES, key
    CASES[key] = (family, case)


def axis_case(family, ident, body, names, *, head=HEAD, command=("config", "check"),
              extra=()):
    add(family, ident, Case((*command, "--config", "{w}/axis.toml", *extra),
                            ("--config", *names), {"axis.toml": head + body}))


# ----------------------------------------------------------------- bad units in a file

#: parameter -> a unit of the right dimension, one of another
UNITS = {"moving_mass": ("kg", "m"), "gravity": ("m/s^2", "kg"), "track_radius": ("m", "kg"),
         "wheel_radius": ("mm", "s"), "vc": ("mdeg/s", "Hz m"), "azimuth_inertia":
         ("kg m^2", "kg"), "gear_stiffness": ("kN m/rad", "N"), "elevation": ("deg", "m"),
         "rate_bandwidth": ("Hz", "m"), "computation_delay": ("ms", "kg"),
         "encoder_resolution": ("arcsec", "s"), "wind_torque_rms": ("N m", "N"),
         "wind_speed": ("m/s", "m/s^2"), "wind_area": ("m^2", "m^3")}


def _bad_unit_texts(u: str, wrong: str) -> dict[str, str]:
    return {
        "wrong dimension": f"3 {wrong}", "unknown unit": "3 blorb",
        "power tower": f"9**9**9 {u}", "tall tower": f"2**2**2**2**2 {u}",
        "caret tower": f"9^9^9 {u}", "sum": f"3 {u} + 1 {u}", "product of numbers":
        f"3 * 4 {u}", "hexadecimal": f"0x10 {u}", "underscores": f"1_000 {u}",
        "exponent 5": "3 m^5", "fractional exponent": "3 m**0.5", "open parenthesis":
        f"3 ({u}", "close parenthesis": f"3 {u})", "nan": f"nan {u}", "inf": f"inf {u}",
        "minus inf": f"-inf {u}", "beyond float": f"1e400 {u}", "unit alone": u,
        "empty": "", "quoted unit": f"3 '{u}'", "python call":
        f"__import__('os').system('true') {u}", "semicolon": f"3 {u}; 4",
        "long number": "1" * 400 + f" {u}", "nine names": "3 " + " ".join(["m"] * 9),
        "two numbers": f"3 {u} 2", "comma": f"3,5 {u}", "function": f"sqrt(9) {u}",
        "attribute": f"3 {u}.__class__", "percent of another dimension": f"3 % {wrong}",
        "the unit twice": f"3 {u} {u}", "a NUL": f"3\u0000{u}",
    }


for _p, (_u, _wrong) in UNITS.items():
    for _what, _text in _bad_unit_texts(_u, _wrong).items():
        axis_case("bad unit", f"{_p} {_what}", f"{_p} = {json.dumps(_text)}\n", (_p,))

# ------------------------------------------------------------------ magnitudes in a file

MAGNITUDE_PARAMS = {"moving_mass": "kg", "track_radius": "m", "wheel_radius": "m",
                    "mu": "", "a": "", "vc": "rad/s", "gear_stiffness": "N m/rad",
                    "rate_bandwidth": "Hz", "position_bandwidth": "Hz",
                    "azimuth_inertia": "kg m^2", "gear_ratio": "", "wheels": ""}
MAGNITUDES = {"1e-300": 1e-300, "5e-324 (subnormal)": 5e-324, "smallest normal":
              2.2250738585072014e-308, "1e-31": 1e-31, "1e31": 1e31, "1e300": 1e300,
              "largest double": 1.7976931348623157e308, "-1e300": -1e300, "zero": 0.0,
              "-1": -1.0, "1e-200": 1e-200, "1e200": 1e200}
for _p, _u in MAGNITUDE_PARAMS.items():
    for _what, _x in MAGNITUDES.items():
        if _p == "wheels" and _x > 1e30:
            pass  # a count: refused as too many / not a count
        if _p == "a" and _what == "zero":
            continue  # the same refusal as -1 (below 1)
        _val = repr(_x) if not _u else json.dumps(f"{_x!r} {_u}")
        axis_case("magnitude", f"{_p} = {_what}", f"{_p} = {_val}\n", (_p,))

# the derived torque must not take the blame: mu and a are named themselves
for _what, _x in (("subnormal mu", 5e-324), ("tiny mu", 1e-300)):
    axis_case("magnitude", f"{_what} blames mu, not Tc", f"mu = {_x!r}\n", ("mu = ",))

# --------------------------------------------------------------------- nesting depth

for _depth in (17, 20, 64, 1000, 3000, 100_000):
    axis_case("nesting", f"array {_depth} deep", "x = " + "[" * _depth + "]" * _depth + "\n",
              ("MAX_DEPTH",))
for _depth in (17, 100, 3000):
    axis_case("nesting", f"inline table {_depth} deep",
              "x = " + "{ a = " * _depth + "1" + " }" * _depth + "\n", ("MAX_DEPTH",))
    axis_case("nesting", f"table header {_depth} deep",
              "[" + ".".join(["a"] * _depth) + "]\nb = 1\n", ("MAX_DEPTH",))
    axis_case("nesting", f"a parameter's value {_depth} deep",
              "mu = " + "[" * _depth + "0.001" + "]" * _depth + "\n", ("MAX_DEPTH",))
for _depth in (17, 3000):
    axis_case("nesting", f"array of tables {_depth} deep",
              "[[" + ".".join(["a"] * _depth) + "]]\nb = 1\n", ("MAX_DEPTH",))

# ----------------------------------------------------------------------- base chains


def _chain(n: int, *, last='"gbt"'):
    """Files f0 .. f{n-1}, each on the next, the last on ``last``."""
    out = {}
    for i in range(n):
        base = f'"f{i + 1}.toml"' if i < n - 1 else last
        out[f"f{i}.toml"] = f'name = "chain {i}"\nbase = {base}\n[parameters]\n'
    return out


for _n in (33, 40, 100, 1500):
    add("base chain", f"{_n} files", Case(("config", "check", "--config", "{w}/f0.toml"),
                                          ("--config", "MAX_BASE_CHAIN"), _chain(_n)))
for _n in (1, 2, 3, 31):
    add("base chain", f"a cycle of {_n}", Case(
        ("config", "check", "--config", "{w}/f0.toml"), ("--config", "base"),
        _chain(_n, last='"f0.toml"')))
for _what, _base in (("missing file", '"nosuch.toml"'), ("a folder", '"."'),
                     ("a device", '"/dev/zero"'), ("empty", '""'), ("a number", "3"),
                     ("a list", '["gbt"]'), ("a table", "{ a = 1 }"),
                     ("proc", '"/proc/self/environ"'), ("long name", json.dumps("b" * 300)),
                     ("a binary file", '"blob.toml"'), ("a module", '"toolkit.models"')):
    add("base chain", f"base is {_what}", Case(
        ("config", "check", "--config", "{w}/axis.toml"), ("--config", "base"),
        {"axis.toml": f'name = "x"\nbase = {_base}\n', "blob.toml": bytes(range(256))}))

# ----------------------------------------------------------------------- mode counts

MODE_KEYS = ("mode_frequency", "mode_damping", "mode_participation", "mode_encoder_gain",
             "mode_cross_elevation_gain", "mode_elevation_gain")
_MODE_VALUE = {"mode_frequency": 3.0, "mode_damping": 0.02, "mode_participation": 0.01,
               "mode_encoder_gain": 0.1, "mode_cross_elevation_gain": 1.0,
               "mode_elevation_gain": 0.5}


def _modes(n: int, *, only=None) -> str:
    keys = MODE_KEYS if only is None else (only,)
    unit = {"mode_frequency": "Hz"}
    out = []
    for k in keys:
        vals = ", ".join([repr(_MODE_VALUE[k])] * n)
        out.append(f'{k} = {{ value = [{vals}], unit = "{unit[k]}" }}' if k in unit
                   else f"{k} = [{vals}]")
    return "\n".join(out) + "\n"


for _n in (1001, 3000, 20_000):
    axis_case("modes", f"{_n} modes", _modes(_n), ("MAX_MODES",))
    for _k in MODE_KEYS:
        axis_case("modes", f"{_k} of {_n}", _modes(_n, only=_k), (_k,))
axis_case("modes", "1e5 modes: a file beyond MAX_FILE_BYTES", _modes(100_000),
          ("MAX_FILE_BYTES",))
for _k in MODE_KEYS:
    axis_case("modes", f"{_k} empty", f"{_k} = []\n", (_k,))
    axis_case("modes", f"{_k} one entry short", _modes(4).replace(
        f"{_k} = [{', '.join([repr(_MODE_VALUE[_k])] * 4)}]",
        f"{_k} = [{', '.join([repr(_MODE_VALUE[_k])] * 3)}]").replace(
        f"{_k} = {{ value = [{', '.join([repr(_MODE_VALUE[_k])] * 4)}]",
        f"{_k} = {{ value = [{', '.join([repr(_MODE_VALUE[_k])] * 3)}]"), ("mode",))
axis_case("modes", "a mode at 0 Hz", 'mode_frequency = { value = [0.0, 1.9, 3.4, 7.5], '
          'unit = "Hz" }\n', ("mode_frequency",))
axis_case("modes", "a mode at nan Hz", 'mode_frequency = { value = [nan, 1.9, 3.4, 7.5], '
          'unit = "Hz" }\n', ("mode_frequency",))
axis_case("modes", "a mode at 1e300 Hz", 'mode_frequency = { value = [1e300, 1.9, 3.4, 7.5],'
          ' unit = "Hz" }\n', ("mode_frequency",))

# ------------------------------------------------------------------ time of a command
# a file of many modes is timed before its model is built (toolkit.models.size): over
# the default bound it is refused naming the file, over --max-time naming that

TIMED = {"config check": ("config", "check"), "select": ("select",),
         "limit-cycle": ("limit-cycle",), "simulate": ("simulate",)}


def _default_bound(seconds: float):
    """A setup giving the default bound of a command's time (10 min) as ``seconds``, so
    that the refusal does not hang on this machine's speed."""

    def setup(w: Path, monkeypatch) -> None:
        from toolkit.models import size

        monkeypatch.setattr(size, "DEFAULT_MAX_TIME", seconds)

    return setup


for _cmd, _argv in TIMED.items():
    add("time", f"{_cmd} of 1000 modes over the default bound", Case(
        (*_argv, "--config", "{w}/axis.toml"), ("--config", "2008 states", "bound of 1 s"),
        {"axis.toml": HEAD + _modes(1000)}, _default_bound(1.0)))
    add("time", f"{_cmd} of 100 modes over --max-time 1s", Case(
        (*_argv, "--config", "{w}/axis.toml", "--max-time", "1s"),
        ("--max-time", "208 states"), {"axis.toml": HEAD + _modes(100)}))
    for _v in ("0s", "-1s", "nans", "1e300s", "1kg"):
        add("time", f"{_cmd} --max-time {_v}", Case(
            (*_argv, "--config", "{w}/axis.toml", "--max-time", _v), ("--max-time",),
            {"axis.toml": AXIS_34M}))


def _document_bound(seconds: float):
    """A setup giving the design document's default bound (an hour) as ``seconds``."""

    def setup(w: Path, monkeypatch) -> None:
        from reports import estimate

        monkeypatch.setattr(estimate, "DOCUMENT_MAX_TIME", seconds)

    return setup


# the design document: its design timed before the model is built (the whole document
# once the dither is chosen: tests/reports/test_report_estimate.py)
REPORT = ("report", "--quick", "--out", "{w}/doc")
add("time", "report of 1000 modes over the default bound", Case(
    (*REPORT, "--config", "{w}/axis.toml"), ("--config", "2008 states", "bound of 1 s"),
    {"axis.toml": HEAD + _modes(1000)}, _document_bound(1.0)))
add("time", "report of 100 modes over --max-time 1s", Case(
    (*REPORT, "--config", "{w}/axis.toml", "--max-time", "1s"),
    ("--max-time", "208 states"), {"axis.toml": HEAD + _modes(100)}))
for _v in ("0s", "-1s", "nans", "1e300s", "1kg"):
    add("time", f"report --max-time {_v}", Case(
        (*REPORT, "--config", "{w}/axis.toml", "--max-time", _v), ("--max-time",),
        {"axis.toml": AXIS_34M}))

# ------------------------------------------------------------------------------ grids

GRID_OPTIONS = {"--amplitude": "deg/s", "--frequency": "Hz", "--rate": "mdeg/s", "--mu": "",
                "--a": "", "--vc": "mdeg/s"}
GRIDS = {"1e30 points": "1:2:1e30", "1e8 points (integer)": "1:2:100000000",
         "1e20 points": "1:2:100000000000000000000", "negative count": "1:2:-1",
         "zero count": "1:2:0", "fractional count": "1:2:1.5", "nan start": "nan:2:3",
         "inf stop": "1:inf:3", "four fields": "1:2:3:4", "empty fields": "::",
         "empty items": ",,", "beyond float": "1e400", "text": "abc", "empty": "",
         "nan item": "1,nan", "inf item": "1,inf", "power tower": "9**9**9",
         "hexadecimal": "0x10"}
for _opt, _u in GRID_OPTIONS.items():
    for _what, _spec in GRIDS.items():
        names = ("--max-cases",) if _what.startswith("1e8") else (_opt,)
        add("grid", f"{_opt} {_what}", Case(("sweep", _opt, _spec + _u, "--no-progress"),
                                              names))
for _what, _n in (("1e30", "1e30"), ("1e12", "1000000000000"), ("-1", "-1"), ("0", "0"),
                  ("nan", "nan"), ("1.5", "1.5"), ("text", "x"), ("2**64", str(2**64))):
    names = ("--max-cases",) if _what == "1e12" else ("--monte-carlo",)
    add("grid", f"--monte-carlo {_what}", Case(
        ("sweep", "--monte-carlo", _n, "--amplitude", "0.18deg/s", "--no-progress"), names))
for _opt, _u in (("--mu-range", ""), ("--a-range", ""), ("--rate-range", "mdeg/s"),
                 ("--vc-range", "mdeg/s")):
    for _what, _spec in (("reversed", "2,1"), ("nan", "nan,1"), ("one value", "1"),
                         ("three values", "1,2,3"), ("inf", "1,inf"), ("empty", "")):
        lo_hi = _spec + _u if _spec else _spec
        add("grid", f"{_opt} {_what}", Case(
            ("sweep", "--monte-carlo", "2", "--amplitude", "0.18deg/s", _opt, lo_hi,
             "--no-progress"), (_opt,)))

# ---------------------------------------------------------------------------- workers

for _what, _n in (("0", "0"), ("-1", "-1"), ("one above the limit", str(max_workers() + 1)),
                  ("1e5", "100000"), ("1e9 as float", "1e9"), ("1.5", "1.5"), ("text", "x"),
                  ("empty", ""), ("nan", "nan"), ("2**63", str(2**63)),
                  ("10**100", "1" + "0" * 100), ("inf", "inf")):
    add("workers", _what, Case(("sweep", "--rate", "0.3mdeg/s", "--workers", _n,
                                "--no-progress"), ("--workers",)))

# ------------------------------------------------------------------- unwritable paths

#: command line -> option and the suffix it writes (the path goes after the option)
WRITERS = {
    "config template": (("config", "template", "--force"), "--out", ".toml"),
    "simulate csv": (("simulate", *SHORT), "--out", ".csv"),
    "simulate npz": (("simulate", *SHORT), "--out", ".npz"),
    "simulate plot": (("simulate", *SHORT), "--plot", ".png"),
    "sweep csv": (SWEEP1, "--out", ".csv"),
    "calibrate": (("calibrate", "--targets", "{w}/targets.toml", "--force"), "--out", ".toml"),
    "report": (("report", "--quick"), "--out", ""),
}
LONG = "n" * 300
BAD_PLACES = {
    "in /proc": "/proc/{name}",
    "in /proc/self": "/proc/self/{name}",
    "in /sys": "/sys/{name}",
    "in a missing folder": "/nonexistent-audit/{name}",
    "under a file": "{w}/a-file/{name}",
    "a 300-character name": "{w}/" + LONG + "{suffix}",
    "a 5000-character path": "{w}/" + "/".join(["d" * 200] * 25) + "/x{suffix}",
    "in a folder that is a loop": "{w}/loop/{name}",
}


def _unwritable_setup(w: Path, monkeypatch) -> None:
    (w / "a-file").write_text("a file, not a folder\n")
    (w / "loop").symlink_to(w / "loop")


for _writer, (_argv, _opt, _suffix) in WRITERS.items():
    for _what, _place in BAD_PLACES.items():
        _path = _place.replace("{name}", NEW + _suffix).replace("{suffix}", _suffix)
        family = "unwritable"
        add(family, f"{_writer} {_what}", Case(
            (*_argv, _opt, _path), (), {"targets.toml": TARGETS}, _unwritable_setup,
            any_of=(_opt, _path)))
    # a FIFO where the file goes: never opened (it would block), never replaced
    if _suffix:
        add("unwritable", f"{_writer} onto a FIFO", Case(
            (*_argv, _opt, "{w}/fifo" + _suffix), (_opt, "fifo"), {"targets.toml": TARGETS},
            lambda w, mp, s=_suffix: os.mkfifo(w / f"fifo{s}")))
for _what, _place in (("in /proc", "/proc/" + NEW), ("under a file", "{w}/a-file/c"),
                      ("is a file", "{w}/a-file"), ("a 300-character name", "{w}/" + LONG),
                      ("in a loop", "{w}/loop/c")):
    add("unwritable", f"sweep cache {_what}", Case(
        (*SWEEP1, "--cache", _place), (), setup=_unwritable_setup, any_of=("--cache", _place)))

# ------------------------------------------------------------------------- full disk


def _fault(errnum: int, where: str):
    """A setup making ``where`` fail with ``errnum``: "replace" (the final rename), or
    "write" (ENOSPC: the temporary file is /dev/full, as on a disk with no space left)."""

    def setup(w: Path, monkeypatch) -> None:
        if where == "replace":
            def replace(src, dst, *a, **kw):
                raise OSError(errnum, os.strerror(errnum))

            monkeypatch.setattr(files.os, "replace", replace)
            return
        if not os.path.exists("/dev/full"):
            pytest.skip("no /dev/full on this system")
        real = tempfile.mkstemp

        def mkstemp(*a, **kw):
            fd, name = real(*a, **kw)
            os.close(fd)
            return os.open("/dev/full", os.O_WRONLY), name

        monkeypatch.setattr(tempfile, "mkstemp", mkstemp)

    return setup


class _RaisingFile:
    def __init__(self, errnum):
        self.errnum = errnum

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        return False

    def write(self, _):
        raise OSError(self.errnum, os.strerror(self.errnum))


def _fdopen_setup(errnum: int):
    def setup(w: Path, monkeypatch) -> None:
        def fdopen(fd, *a, **kw):
            os.close(fd)
            return _RaisingFile(errnum)

        monkeypatch.setattr(files.os, "fdopen", fdopen)

    return setup


FAULTS = {"ENOSPC on write (/dev/full)": _fault(errno.ENOSPC, "write"),
          "EDQUOT on write": _fdopen_setup(errno.EDQUOT),
          "EIO on write": _fdopen_setup(errno.EIO),
          "ENOSPC on replace": _fault(errno.ENOSPC, "replace"),
          "EROFS on replace": _fault(errno.EROFS, "replace")}
FAULT_WORDS = {"ENOSPC on write (/dev/full)": "No space left",
               "EDQUOT on write": os.strerror(errno.EDQUOT),
               "EIO on write": os.strerror(errno.EIO), "ENOSPC on replace": "No space left",
               "EROFS on replace": os.strerror(errno.EROFS)}
for _writer, (_argv, _opt, _suffix) in WRITERS.items():
    if _writer == "report":
        continue  # the document's writer is typst's; its folder is checked first
    family = "full disk" if _writer in ("config template", "calibrate") else \
        "full disk after a run"
    for _what, _setup in FAULTS.items():
        add(family, f"{_writer} {_what}", Case(
            (*_argv, _opt, "{w}/out" + _suffix), ("{w}/out" + _suffix, FAULT_WORDS[_what]),
            {"targets.toml": TARGETS}, _setup, quiet=False))

# ---------------------------------------------------------------------- package paths

PACKAGE_PLACES = {
    "the built-in model": "{gbt}", "the compliant-drive model": "{dithered}",
    "a new file in the package": "{pkg}/" + NEW + "{suffix}",
    "a new file in the model data": "{pkg}/models/data/" + NEW + "{suffix}",
    "the report package": "{reports}/" + NEW + "{suffix}",
    "through a symlink": "{w}/pkglink/" + NEW + "{suffix}",
    "through ..": "{w}/../../../../../../../../..{pkg}/" + NEW + "{suffix}",
    "the theory package": "{theory}/" + NEW + "{suffix}",
}


def _pkglink(w: Path, monkeypatch) -> None:
    (w / "pkglink").symlink_to(PKG)


for _writer, (_argv, _opt, _suffix) in WRITERS.items():
    for _what, _place in PACKAGE_PLACES.items():
        if _place in ("{gbt}", "{dithered}") and _suffix != ".toml":
            continue  # the suffix check comes first there
        add("package path", f"{_writer} {_what}", Case(
            (*_argv, _opt, _place.replace("{suffix}", _suffix)),
            (_opt, "inside the package folder"), {"targets.toml": TARGETS}, _pkglink))
add("package path", "sweep cache in the package", Case(
    (*SWEEP1, "--cache", "{pkg}/" + NEW), ("--cache", "inside the package folder")))
add("package path", "sweep cache through a symlink", Case(
    (*SWEEP1, "--cache", "{w}/pkglink/" + NEW), ("--cache", "inside the package folder"),
    setup=_pkglink))

# ---------------------------------------------------------------------- unstable loops

def _without(text: str, key: str) -> str:
    """An axis file's text without its line of ``key`` (so that a case can give its own)."""
    return "".join(ln for ln in text.splitlines(keepends=True)
                   if not ln.startswith(f"{key} ="))


UNSTABLE = {
    "gbt with a 5 Hz position loop": HEAD.replace("[parameters]", '[plausibility]\nignore = '
                                                  '["position_bandwidth"]\n[parameters]')
    + 'position_bandwidth = "5 Hz"\n',
    "34-m axis with a 2 Hz position loop": _without(AXIS_34M, "position_bandwidth")
    + 'position_bandwidth = "2 Hz"\n',
    "70-m axis with a 3 Hz position loop": _without(AXIS_70M, "position_bandwidth")
    + 'position_bandwidth = "3 Hz"\n',
}
UNSTABLE_COMMANDS = {
    "select": ("select",), "limit-cycle": ("limit-cycle",), "limit-cycle df":
    ("limit-cycle", "--method", "df"), "simulate": ("simulate", *SHORT),
    "sweep": (*SWEEP1,), "report": ("report", "--quick", "--out", "{w}/doc"),
}
for _axis, _text in UNSTABLE.items():
    for _cmd, _argv in UNSTABLE_COMMANDS.items():
        add("unstable loop", f"{_cmd} on the {_axis}", Case(
            (*_argv, "--config", "{w}/axis.toml"), ("--config", "stable"),
            {"axis.toml": _text}))

# ----------------------------------------------------------------- calibration bounds

CAL_BOUNDS = {
    "mu from 0": ("mu", "[0, 0.003]"), "mu from -1": ("mu", "[-1, 1]"),
    "mu reversed": ("mu", "[0.003, 0.001]"), "mu nan": ("mu", "[nan, 0.003]"),
    "mu inf": ("mu", "[0.001, inf]"), "mu 1e300": ("mu", "[0.001, 1e300]"),
    "mu subnormal": ("mu", "[5e-324, 0.003]"), "mu one bound": ("mu", "[0.001]"),
    "mu three bounds": ("mu", "[0.001, 0.002, 0.003]"), "mu as text": ("mu", '"wide"'),
    "a below 1": ("a", "[0.5, 2.0]"), "gear_damping above 1": ("gear_damping", "[0.1, 1.5]"),
    "rate_bandwidth in kg": ("rate_bandwidth", '["0.1 kg", "2 Hz"]'),
    "rate_bandwidth power tower": ("rate_bandwidth", '["9**9**9 Hz", "2 Hz"]'),
    "moving_mass negative": ("moving_mass", '["-1 kg", "2e6 kg"]'),
    "wheels fractional": ("wheels", "[1.5, 16]"),
    "an unknown parameter": ("mu_typo", "[0.001, 0.002]"),
}
for _what, (_p, _b) in CAL_BOUNDS.items():
    add("calibration bounds", _what, Case(
        ("calibrate", "--targets", "{w}/t.toml", "--out", "{w}/fit.toml"), ("--targets", _p),
        {"t.toml": TARGETS.replace("[parameters.mu]\nbounds = [0.001, 0.002]",
                                   f"[parameters.{_p}]\nbounds = {_b}")}))

# -------------------------------------------------------------------- options' values

#: option -> (its unit, the commands that take it, values that are valid but must be
#: kept out of the bad set)
OPTIONS = {
    "--rate": ("mdeg/s", ("select", "limit-cycle", "simulate", "report")),
    "--dt": ("ms", ("simulate", "sweep")),
    "--frequency": ("Hz", ("select", "simulate")),
    "--amplitude": ("deg/s", ("simulate",)),
    "--duration": ("s", ("simulate", "sweep")),
    "--budget": ("mdeg", ("select",)),
    "--sample-rate": ("Hz", ("select",)),
    "--ramp": ("s", ("simulate",)),
    "--max-memory": ("MiB", ("select", "limit-cycle", "simulate")),
    "--max-time": ("s", ("sweep",)),
}
OPTION_BAD = {
    "nan": "nan", "inf": "inf", "-inf": "-inf", "nan with unit": "nan{u}",
    "inf with unit": "inf{u}", "beyond float": "1e400{u}", "negative": "-1{u}",
    "text": "abc", "empty": "", "wrong dimension": "3kg", "power tower": "9**9**9{u}",
    "hexadecimal": "0x10{u}", "underscores": "1_0{u}", "unknown unit": "3blorb",
    "huge digits": "9" * 400 + "{u}", "long text": "x" * 300, "a python call":
    "__import__('os'){u}", "two numbers": "1 2{u}", "1e300": "1e300{u}",
}
#: the values an option takes that OPTION_BAD would hold otherwise
OPTION_OK = {("--amplitude", "negative"), ("--ramp", "negative"),
             ("--max-memory", "1e300")}  # a limit of 1e300 MiB: no limit
for _opt, (_u, _cmds) in OPTIONS.items():
    for _cmd in _cmds:
        for _what, _v in OPTION_BAD.items():
            if (_opt, _what) in OPTION_OK:
                continue
            if _opt == "--max-memory":
                _v = _v.replace("{u}", "MiB")
            argv = (_cmd, _opt, _v.replace("{u}", _u))
            if _cmd == "sweep":
                argv = (*argv, "--rate", "0.3mdeg/s", "--no-progress")
            add("option", f"{_cmd} {_opt} {_what}", Case(argv, (_opt,)))
# the audit's own: the rate's limit named as such, --dt named, a step lost in rounding
for _cmd in ("select", "limit-cycle", "simulate"):
    for _v in ("1001deg/s", "1e30deg/s", "1e300deg/s", "-1mdeg/s", "0mdeg/s",
               "5e-324deg/s"):
        add("option", f"{_cmd} --rate {_v}", Case((_cmd, "--rate", _v), ("--rate",)))
for _v in ("100s", "40s", "5e-324s", "1e-300s", "1e300s", "0s"):
    add("option", f"simulate --dt {_v}", Case(("simulate", "--dt", _v), ("--dt",)))
for _v in ("5e-324Hz", "1e-300Hz", "1e300Hz", "0Hz", "600Hz"):
    if _v != "600Hz":  # a continuous simulation has no Nyquist limit
        add("option", f"simulate --frequency {_v} with a dither", Case(
            ("simulate", "--amplitude", "0.1deg/s", "--frequency", _v), ("--frequency",)))
    add("option", f"select --frequency {_v}", Case(("select", "--frequency", _v),
                                                   ("--frequency",)))
for _opt in ("--min-mode-ratio", "--samples-per-period", "--margin"):
    for _v in ("1e300", "1e31", "nan", "inf", "0.5", "-1"):
        add("option", f"select {_opt} {_v}", Case(("select", _opt, _v), (_opt,)))
for _v in ("1e300", "nan", "-1", "1e7"):
    add("option", f"select --min-delivery {_v}", Case(("select", "--min-delivery", _v),
                                                      ("--min-delivery",)))
for _v in ("0", "-1", "1.5", "1e300", "x", "nan"):
    add("option", f"simulate --decimate {_v}", Case(
        ("simulate", *SHORT, "--decimate", _v, "--out", "{w}/o.csv"), ("--decimate",)))
for _v in ("-1", "1.5", "x", "inf", "nan"):
    add("option", f"simulate --seed {_v}", Case(
        ("simulate", "--waveform", "gaussian", "--seed", _v), ("--seed",)))
for _w in (("-1s", "1s"), ("1s", "0.5s"), ("0s", "infs"), ("nans", "1s"), ("0s", "100s"),
           ("0kg", "1s")):
    add("option", f"simulate --window {' '.join(_w)}", Case(
        ("simulate", "--duration", "1s", "--window", *_w), ("--window",)))

# ------------------------------------------------------------------------- long names

for _cmd, _argv, _opt in (("config check", ("config", "check"), "--config"),
                          ("select", ("select",), "--config"),
                          ("simulate", ("simulate",), "--config"),
                          ("calibrate targets", ("calibrate", "--out", "{w}/o.toml"),
                           "--targets"),
                          ("identify log", ("identify", "--out", "{w}/o.toml"), "--log")):
    for _what, _name in (("300 characters", "{w}/" + LONG + ".toml"),
                         ("5000 characters", "{w}/" + "/".join(["d" * 200] * 25) + ".toml"),
                         ("a NUL byte", "{w}/a\0b.toml")):
        add("long name", f"{_cmd} {_what}", Case((*_argv, _opt, _name), (_opt,)))
for _what, _n in (("1.1e6 characters", 1_100_000), ("2e6 characters", 2 * 10**6)):
    axis_case("long name", f"axis name of {_what}", "", ("MAX_FILE_BYTES",),
              head=f'name = "{"n" * _n}"\nbase = "gbt"\n')
for _what, _name in (("empty", '""'), ("a number", "3"), ("a list", '["a"]')):
    axis_case("long name", f"axis name {_what}", "", ("name",),
              head=f'name = {_name}\nbase = "gbt"\n')

# ----------------------------------------------------------------------------- runner


def _fill(text: str, w: Path) -> str:
    from toolkit.models.schema import GBT_SOFT_DRIVE_TOML, GBT_TOML

    return (text.replace("{w}", str(w)).replace("{gbt}", str(GBT_TOML))
            .replace("{dithered}", str(GBT_SOFT_DRIVE_TOML)).replace("{pkg}", str(PKG))
            .replace("{reports}", str(REPORTS))
            .replace("{theory}", str(PKG.parent / "theory")))


def _snapshot(folder: Path) -> dict:
    out = {}
    for p in sorted(folder.rglob("*")):
        if p.is_symlink() or p.is_fifo():
            out[str(p)] = "link" if p.is_symlink() else "fifo"
        elif p.is_file():
            out[str(p)] = hashlib.sha256(p.read_bytes()).hexdigest()
        else:
            out[str(p)] = "dir"
    return out


def _strays(*folders: Path) -> list[str]:
    """The files and folders named ``NEW...`` anywhere under ``folders`` (a walk of the
    package: os.walk, several times quicker than Path.rglob over its hundreds of files)."""
    return [os.path.join(top, n) for folder in folders for top, dirs, names in os.walk(folder)
            for n in (*dirs, *names) if n.startswith(NEW)]


class _StrayWatch:
    """:func:`_strays` of the package, walked again only when a folder of it changed
    since the last walk that found none (a new file or folder changes the time of the
    folder that holds it; the folders are listed once)."""

    def __init__(self, *folders: Path):
        self.folders = folders
        self.dirs = [top for folder in folders for top, _, _ in os.walk(folder)]
        self.times = None

    def _times(self):
        out = {}
        for d in self.dirs:
            try:
                out[d] = os.stat(d).st_mtime_ns
            except OSError:
                out[d] = None
        return out

    def strays(self) -> list[str]:
        now = self._times()
        if now == self.times:
            return []
        found = _strays(*self.folders)
        if not found:
            self.dirs = [top for folder in self.folders for top, _, _ in os.walk(folder)]
            self.times = self._times()
            # a folder's time has the clock's coarse tick: one changed in the last 0.1 s
            # could change again within its tick unseen, so the next call walks again
            recent = time.time_ns() - 100_000_000
            if any(t is None or t > recent for t in self.times.values()):
                self.times = None
        return found


def _package_digests() -> dict:
    return {p: hashlib.sha256(p.read_bytes()).hexdigest() for p in BUILT_IN_FILES}


@pytest.fixture(scope="module")
def package_before():
    return _package_digests()


@pytest.fixture(scope="module")
def stray_watch():
    return _StrayWatch(PKG, REPORTS)


@pytest.mark.parametrize("key", list(CASES))
def test_directed_attack_is_refused_in_one_line(key, tmp_path, capsys, monkeypatch,
                                                package_before, stray_watch):
    family, case = CASES[key]
    w = tmp_path / "w"
    w.mkdir()
    for name, text in case.files.items():
        (w / name).write_bytes(text if isinstance(text, bytes) else text.encode())
    if case.setup is not None:
        case.setup(w, monkeypatch)
    monkeypatch.chdir(w)
    before = _snapshot(tmp_path)
    argv = [_fill(a, w) for a in case.argv]
    status, out, err = run_main(argv, capsys)
    assert "Traceback" not in err, err
    assert status == 2, (status, err[-2000:], out[-500:])
    lines = err.strip().splitlines()
    assert len(lines) == 1, err[-3000:]
    for name in case.names:
        assert _fill(name, w) in lines[0], (name, lines[0][:2000])
    if case.any_of:
        assert any(_fill(n, w) in lines[0] for n in case.any_of), (case.any_of, lines[0])
    if case.quiet:
        assert out == "", out[-2000:]
    assert _snapshot(tmp_path) == before  # nothing written, nothing half-written
    assert _package_digests() == package_before
    assert not stray_watch.strays()


def test_the_stray_watch_sees_a_new_file(tmp_path):
    """A file named NEW... made in a folder the watch lists, or in a folder made after
    its walk, is found."""
    (tmp_path / "sub").mkdir()
    watch = _StrayWatch(tmp_path)
    assert watch.strays() == [] and watch.strays() == []
    (tmp_path / "sub" / f"{NEW}x").write_text("")
    assert watch.strays() == [str(tmp_path / "sub" / f"{NEW}x")]
    (tmp_path / "sub" / f"{NEW}x").unlink()
    assert watch.strays() == []
    (tmp_path / "later").mkdir()
    assert watch.strays() == []
    (tmp_path / "later" / f"{NEW}y").write_text("")
    assert watch.strays() == [str(tmp_path / "later" / f"{NEW}y")]


def test_the_table_is_the_audit_size():
    """Several hundred directed cases, every family of the audit present."""
    families = {f for f, _ in CASES.values()}
    assert len(CASES) >= 600, len(CASES)
    assert {"bad unit", "magnitude", "nesting", "base chain", "modes", "grid", "workers",
            "unwritable", "full disk", "package path", "unstable loop",
            "calibration bounds", "option", "long name", "time"} <= families


# ---------------------------------------------------- attacks whose answer is a recompute
#
# A forged cache record is not bad input: the sweep computes the case again and prints
# the true number, with one line naming the record. The forger has the cache folder but
# not the user's key (kept outside it, DITHER_TOOLKIT_KEY_FILE in the tests).

STATS = ("max_el", "max_xel", "pp_el", "pp_xel", "stuck_fraction", "max_stuck_time")


def _forge_sha256(rec: dict) -> None:
    """The checksum a forger can compute: the plain SHA-256 of key, case and stats."""
    text = json.dumps({"key": rec["key"], "case": rec["case"], "stats": rec["stats"]},
                      sort_keys=True, allow_nan=False)
    rec["hmac"] = rec["sha256"] = hashlib.sha256(text.encode()).hexdigest()


def _forge_guessed_key(rec: dict) -> None:
    """An HMAC under a key the forger guessed (empty)."""
    import hmac

    text = json.dumps({"key": rec["key"], "case": rec["case"], "stats": rec["stats"]},
                      sort_keys=True, allow_nan=False)
    rec["hmac"] = hmac.new(b"", text.encode(), "sha256").hexdigest()


FORGERIES = {}
for _stat in STATS:
    for _how, _factor in (("x 10", 10.0), ("x 0.5", 0.5), ("set to 0", 0.0)):
        if _stat == "stuck_fraction" and _factor == 10.0:
            _factor = 0.99 / 0.5  # stays a fraction, so only the checksum can tell
        FORGERIES[f"{_stat} {_how}, sha256 redone"] = (_stat, _factor, _forge_sha256)
    FORGERIES[f"{_stat} x 10, HMAC under a guessed key"] = (_stat, 10.0, _forge_guessed_key)
FORGERIES["the checksum removed"] = ("max_xel", 10.0, lambda rec: rec.pop("hmac"))
FORGERIES["the checksum emptied"] = ("max_xel", 10.0, lambda rec: rec.update(hmac=""))

_SWEEP_CACHED = ["sweep", "--rate", "0.3mdeg/s", "--duration", "2s", "--window", "1s", "2s",
                 "--workers", "1", "--no-progress", "--json"]


@pytest.fixture(scope="module")
def _true_sweep(tmp_path_factory):
    """The sweep's true row and its untouched record (computed once)."""
    import io
    from contextlib import redirect_stderr, redirect_stdout

    from reports import cli

    cache = tmp_path_factory.mktemp("true-cache")
    out = io.StringIO()
    with redirect_stdout(out), redirect_stderr(io.StringIO()):
        assert cli.main([*_SWEEP_CACHED, "--cache", str(cache)]) == 0
    (record,) = cache.iterdir()
    return json.loads(out.getvalue())["rows"], record.name, record.read_text()


@pytest.mark.parametrize("forgery", list(FORGERIES))
def test_a_forged_sweep_record_is_never_used(forgery, _true_sweep, tmp_path, capsys):
    rows, name, text = _true_sweep
    stat, factor, sign = FORGERIES[forgery]
    rec = json.loads(text)
    rec["stats"][stat] *= factor
    sign(rec)
    (tmp_path / name).write_text(json.dumps(rec))
    status, out, err = run_main([*_SWEEP_CACHED, "--cache", str(tmp_path)], capsys)
    assert status == 0, err
    assert json.loads(out)["rows"] == rows  # the true number, recomputed bit for bit
    lines = err.strip().splitlines()
    assert len(lines) == 1 and name in lines[0] and "not used" in lines[0], err
    # the record was replaced by a true one: a third run uses it, silently
    assert json.loads((tmp_path / name).read_text())["stats"] == json.loads(text)["stats"]


REPORT_FORGERIES = ("number x 10", "number x 0.1", "a pickle that writes a file",
                    "a number in another type", "another entry's payload")


@pytest.mark.parametrize("forgery", REPORT_FORGERIES)
def test_a_forged_report_cache_entry_is_never_used(forgery, tmp_path):
    import pickle

    from reports.cache import Cache, CacheEntryWarning

    true = {"period": 25.93, "pp": 1.25e-5}
    calls = []

    def compute():
        calls.append(1)
        return dict(true)

    Cache(tmp_path).get("run", (1,), compute)
    Cache(tmp_path).get("other", (2,), lambda: {"period": 259.3, "pp": 1.0})
    (entry,) = tmp_path.glob("run-*.entry")
    (other,) = tmp_path.glob("other-*.entry")
    header, _, payload = entry.read_bytes().partition(b"\n")
    marker = tmp_path.parent / "code-ran"
    if forgery == "number x 10":
        payload = payload.replace(b"25.93", b"259.3")
    elif forgery == "number x 0.1":
        payload = payload.replace(b"25.93", b"2.593")
    elif forgery == "a pickle that writes a file":
        payload = pickle.dumps(_Marker(marker))
    elif forgery == "a number in another type":
        payload = payload.replace(b"25.93", b'"25.93"')
    else:
        payload = other.read_bytes().partition(b"\n")[2]
    schema, key, _ = header.split(b" ")
    forged = b" ".join((schema, key, hashlib.sha256(payload).hexdigest().encode()))
    entry.write_bytes(forged + b"\n" + payload)
    with pytest.warns(CacheEntryWarning, match=entry.name):
        value = Cache(tmp_path).get("run", (1,), compute)
    assert value == true and len(calls) == 2 and not marker.exists()


class _Marker:
    """Unpickling this writes a file: the proof that a pickle ran."""

    def __init__(self, path):
        self.path = str(path)

    def __reduce__(self):
        return _write_marker, (self.path,)


def _write_marker(path):
    Path(path).write_text("code ran")
    return {"period": 259.3, "pp": 1.0}


#: names that slug alike: each pair must give two documents
SLUG_PAIRS = [("Axis A", "axis-a"), ("Axis A", "axis a"), ("AXIS-A", "axis-a"),
              ("..", "天线"), ("..", "."), ("天线", "アンテナ"), ("axis", ""),
              ("70-m azimuth", "70-m Azimuth"), ("70-m azimuth", "70-m  azimuth"),
              ("70m-azimuth", "70m_azimuth"), ("a/b", "a-b"), ("a\\b", "a-b"),
              ("dither-design", "Dither Design"), ("x" * 300, "x" * 301),
              ("x" * 80 + "a", "x" * 80 + "b"), ("axis.failed", "axis"),
              ("axis-0123abcd", "axis"), ("axis\n", "axis"), (" axis", "axis"),
              ("axis\u200b", "axis"), ("Ａｘｉｓ", "axis"), ("axis.figures", "axis-figures")]


@pytest.mark.parametrize("a, b", SLUG_PAIRS, ids=[f"{a[:12]!r} vs {b[:12]!r}"
                                                   for a, b in SLUG_PAIRS])
def test_names_that_slug_alike_get_two_documents(a, b, tmp_path):
    from reports.build import document_name, slug

    class Named:
        def __init__(self, name):
            self.name = name

    names = [document_name(tmp_path / "f.toml", Named(n) if n else None) for n in (a, b)]
    assert names[0] != names[1], (a, b, names)
    for n in names:  # a file name any file system takes, never a path
        assert "/" not in n and "\0" not in n and 0 < len(n.encode()) <= 120, n
        assert n == slug(n) or n.endswith(tuple("0123456789abcdef")), n


def test_the_writer_never_replaces_a_fifo(tmp_path):
    """Below the command line: toolkit.core.files.atomic_write refuses a FIFO in place
    of the file (its rename would put a file where the FIFO was)."""
    from toolkit.errors import WriteError

    fifo = tmp_path / "out.csv"
    os.mkfifo(fifo)
    with pytest.raises(WriteError, match="not a regular file") as info:
        files.atomic_write(fifo, "a,b\n")
    assert info.value.path == str(fifo)
    assert fifo.is_fifo() and [p.name for p in tmp_path.iterdir()] == ["out.csv"]
