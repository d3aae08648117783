"""The generated cases of the trust audit, kept as hypothesis strategies.

Numbers over the whole float range (zero, subnormals, the largest doubles, inf, NaN) and
texts with units go into the friction elements and formulas, the dither design
(:func:`toolkit.design.selection.select_dither`), the axis-file schema
(:func:`toolkit.models.telescope.from_toml`) and the options of the command line. Every
call either refuses its input with a :class:`~toolkit.errors.ParameterError` naming the
parameter, or returns a finite, physically consistent result; no other exception, no
NaN, and, with every warning an error, no warning (the axis file's own plausibility
warning aside, which is the file's report to its author). The command line answers with
exit 0 and finite JSON, or exit 2 and one line naming an option or a key; never a
traceback.

The friction and the schema are quick (a few hundred examples in seconds); the design
and the command line run models, so they are marked slow.
"""

from __future__ import annotations

import json
import math
import warnings

import numpy as np
import pytest
from cli_helpers import run_main
from hypothesis import HealthCheck, event, given, settings
from hypothesis import strategies as st

from toolkit.errors import DivergenceError, ParameterError, PlausibilityWarning

EXAMPLES = 300
FUZZ = settings(max_examples=EXAMPLES, deadline=None, derandomize=True, database=None,
                suppress_health_check=[HealthCheck.function_scoped_fixture,
                                       HealthCheck.too_slow, HealthCheck.filter_too_much])

#: the edges of float64 drawn often: zeros, the smallest subnormal and normal, the
#: magnitudes limits of the numerics (1e+-30) on both sides, the largest double
EDGES = [0.0, -0.0, 5e-324, 1e-310, 2.2250738585072014e-308, 1e-300, 1e-31, 1e-30,
         9.99e-31, 1e-18, 1e-15, 1e15, 1e18, 1e30, 1.01e30, 1e300,
         1.7976931348623157e308, -1e300, -5e-324, math.inf, -math.inf, math.nan]
#: every float, NaN and the infinities included, subnormals included
ANY_FLOAT = st.one_of(st.floats(allow_nan=True, allow_infinity=True, allow_subnormal=True),
                      st.sampled_from(EDGES),
                      st.sampled_from(EDGES).map(lambda x: x * 0.7))
#: values where the physics happens, so that some calls get through
SENSIBLE = st.floats(1e-6, 1e6)
NUMBER = st.one_of(ANY_FLOAT, SENSIBLE)


def outcome(call, *, allow=()):
    """Run ``call`` with every warning an error: its result, or None for a
    ParameterError that names its parameter in its message. Anything else fails."""
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        warnings.simplefilter("ignore", DeprecationWarning)  # third-party import noise
        for category in allow:
            warnings.simplefilter("ignore", category)
        try:
            return call()
        except ParameterError as exc:
            name = exc.parameter
            assert isinstance(name, str) and name, exc
            base = name.split("[")[0].split(".")[-1]
            # the parameter, or its singular ("frequency" of frequencies)
            forms = (name, base, base.removesuffix("s"), base.removesuffix("ies") + "y")
            assert any(f and f in str(exc) for f in forms), (name, str(exc))
            assert "\n" not in str(exc).strip() or len(str(exc)) < 2000
            return None


def finite(*values) -> bool:
    return all(np.all(np.isfinite(np.asarray(v, dtype=complex))) for v in values)


# ------------------------------------------------------------------ friction elements

WAVE = st.sampled_from(["sine", "triangle", "square", "gaussian"])
ARRAY = st.lists(NUMBER, min_size=1, max_size=6)


@FUZZ
@given(tc=NUMBER, a=ARRAY)
def test_fuzz_coulomb_element(tc, a):
    from toolkit.friction.elements import CoulombFriction

    f = outcome(lambda: CoulombFriction(tc))
    event("refused" if f is None else "built")
    if f is None:
        return
    assert 1e-30 <= f.Tc <= 1e30
    n = outcome(lambda: f.describing_function(a))
    event("DF refused" if n is None else "DF")
    if n is not None:
        arr = np.atleast_1d(np.asarray(n, dtype=complex))
        amps = np.asarray(a, dtype=float)
        # NaN only for a NaN amplitude (python-control's convention: its refinement
        # may probe one)
        assert np.array_equal(np.isnan(arr), np.isnan(amps)), (tc, a, n)
        ok = ~np.isnan(amps)
        # 4 Tc / (pi A): real and positive; infinite only where it overflows (A = 0)
        assert np.all(arr.imag[ok] == 0) and np.all(arr.real[ok] > 0), (tc, a, n)
        with np.errstate(divide="ignore", over="ignore"):
            huge = 4 * f.Tc / (np.pi * np.abs(amps[ok])) > 1.7976931348623157e308
        assert np.all(np.isfinite(arr[ok]) | huge), (tc, a, n)


@FUZZ
@given(tc=NUMBER, d0=NUMBER, wf=WAVE, v=ARRAY)
def test_fuzz_dithered_element(tc, d0, wf, v):
    from toolkit.friction.elements import DitheredFriction

    f = outcome(lambda: DitheredFriction(tc, d0, waveform=wf))
    event("refused" if f is None else "built")
    if f is None:
        return
    vv = np.asarray(v, dtype=float)
    ok = ~np.isnan(vv)  # NaN in, NaN out (python-control's convention)
    img = outcome(lambda: f(vv))
    if img is not None:
        arr = np.atleast_1d(np.asarray(img, dtype=float))
        assert np.array_equal(np.isnan(arr), ~ok) and finite(arr[ok]), (tc, d0, v, img)
        arr, vv = arr[ok], vv[ok]
        assert np.all(np.abs(arr) <= f.Tc * (1 + 1e-12))  # never more than Coulomb
        assert np.all(arr * vv >= -1e-300 * f.Tc)  # -F_hat opposes the motion
    gain = outcome(f.linear_gain)
    assert gain is not None and math.isfinite(gain) and gain >= 0  # F_hat never falls
    assert math.copysign(1.0, gain) == 1.0  # and the square wave's 0 is not -0.0
    peak = outcome(f.peak)
    assert peak is not None and finite(*peak) and peak[0] >= 0 and peak[1] > 0
    n = outcome(lambda: f.describing_function(v))
    if n is not None:
        arr = np.atleast_1d(np.asarray(n, dtype=complex))[ok]
        assert finite(arr) and np.all(arr.real > 0), (tc, d0, v, n)
        assert np.all(arr.real <= peak[1] * (1 + 1e-9))


@FUZZ
@given(b=NUMBER, c=NUMBER, a=ARRAY, dead=st.booleans())
def test_fuzz_relay_elements(b, c, a, dead):
    from toolkit.friction.elements import DeadZoneRelay, RelayHysteresis

    f = outcome(lambda: (DeadZoneRelay if dead else RelayHysteresis)(b, c))
    event("refused" if f is None else "built")
    if f is None:
        return
    n = outcome(lambda: f.describing_function(a))
    if n is not None:
        arr = np.atleast_1d(np.asarray(n, dtype=complex))
        amps = np.asarray(a, dtype=float)
        assert np.array_equal(np.isnan(arr), np.isnan(amps)), (b, c, a, n)
        ok = ~np.isnan(amps)
        assert finite(arr[ok]), (b, c, a, n)
        # never more than the relay's 4 b / (pi A); an exact zero (the amplitude beyond
        # 1e30) stands as ZERO_GAIN times the element's scale
        from toolkit.friction.elements import ZERO_GAIN

        width = getattr(f, "c", getattr(f, "d", 0.0))
        with np.errstate(divide="ignore", over="ignore"):
            bound = 4 * f.b / (np.pi * np.maximum(amps[ok], width))
        bound = np.maximum(bound, ZERO_GAIN * f.b / width)
        assert np.all(np.abs(arr[ok]) <= bound * (1 + 1e-9)), (b, c, a, n)


@FUZZ
@given(tc=NUMBER, ratio=st.one_of(NUMBER, st.floats(1.0, 3.0)))
def test_fuzz_reversal_bounds(tc, ratio):
    from toolkit.friction import reversal_fundamental, reversal_torque

    ts = tc * ratio if math.isfinite(tc * ratio) else ratio
    at = outcome(lambda: reversal_torque(tc, ts))
    event("refused" if at is None else "bound")
    if at is None:
        return
    assert math.isfinite(at)
    assert at >= ts * (1 - 1e-12) and at >= math.pi * tc / 2 * (1 - 1e-12)
    a1 = outcome(lambda: reversal_fundamental(tc, ts))
    assert a1 is not None and math.isfinite(a1) and a1 > 0


@pytest.mark.slow
@FUZZ
@given(tc=NUMBER, d0=NUMBER, wf=WAVE, a=ARRAY, b=ARRAY)
def test_fuzz_friction_formulas(tc, d0, wf, a, b):
    from toolkit import friction

    n = outcome(lambda: friction.dithered_describing_function(a, tc, d0, waveform=wf))
    if n is not None:
        assert finite(n) and np.all(np.asarray(n) >= 0), (tc, d0, a, n)
    img = outcome(lambda: friction.smooth_image(a, tc, d0, waveform=wf))
    if img is not None:
        assert finite(img)
        assert np.all(np.abs(img) <= abs(tc) * (1 + 1e-12))
    k = min(len(a), len(b))
    nb = outcome(lambda: friction.bias_describing_function(a[:k], b[:k], tc))
    if nb is not None:
        assert not any(np.any(np.isnan(np.asarray(x, dtype=float))) for x in nb)
    event("formula results" if n is not None else "refused")


@FUZZ
@given(tc=NUMBER, ratio=st.one_of(NUMBER, st.floats(1.0, 3.0)), vc=NUMBER)
def test_fuzz_karnopp_law(tc, ratio, vc):
    from toolkit.friction.karnopp import Karnopp

    ts = tc * ratio if math.isfinite(tc * ratio) else ratio
    law = outcome(lambda: Karnopp(tc, ts, vc))
    event("refused" if law is None else "built")
    if law is not None:
        assert 1e-30 <= law.Tc <= law.Ts <= 1e30 and 1e-30 <= law.vc <= 1e30


# ------------------------------------------------------------------- axis-file schema

#: the value texts a person (or an attacker) writes: numbers with every kind of unit
UNITS = ["", "kg", "t", "lb", "m", "mm", "ft", "m/s^2", "Hz", "rad/s", "deg/s", "mdeg/s",
         "kN m/rad", "N m/rad", "N m", "kg m^2", "kg*m**2", "s", "ms", "deg", "arcsec",
         "%", "1", "m/s", "m^2", "blorb", "m^5", "m**0.5", "kg + 1 kg", "**9**9 kg",
         "^9^9 kg", "(kg", "kg)", "rad/s/Hz^0.5", "mdeg/s/Hz^0.5", " ", "furlong/s"]


def _number_text(x: float) -> str:
    return repr(x) if math.isfinite(x) else ("nan" if x != x else ("inf" if x > 0 else "-inf"))


NUMBER_TEXT = st.one_of(NUMBER.map(_number_text),
                        st.sampled_from(["1e400", "0x10", "1_000", "", "abc", "9**9**9",
                                         "1" * 400, "+.5", "-0", "1e-400"]))
QUANTITY_TEXT = st.builds(lambda n, u: f"{n} {u}".strip(), NUMBER_TEXT, st.sampled_from(UNITS))


def _toml_scalar(x):
    if isinstance(x, str):
        return json.dumps(x)
    return _number_text(x)


SCALAR = st.one_of(NUMBER, QUANTITY_TEXT)


def _toml(x) -> str:
    """A scalar or a list of them as TOML."""
    if isinstance(x, list):
        return "[" + ", ".join(_toml_scalar(v) for v in x) + "]"
    return _toml_scalar(x)


TOML_VALUE = st.one_of(
    SCALAR.map(_toml),
    st.lists(SCALAR, min_size=0, max_size=6).map(_toml),
    st.builds(lambda v, u: f"{{ value = {_toml(v)}, unit = {json.dumps(u)} }}",
              st.one_of(NUMBER, st.lists(NUMBER, min_size=1, max_size=5)),
              st.sampled_from(UNITS)),
    st.sampled_from(["true", '"x"', "{}", "[[1.0]]", '{ unit = "m" }',
                     '{ value = "1 m", provenance = "guessed" }',
                     '{ value = "1 m", coordinate = "motor" }']))


_KEYS = None


def _keys():
    global _KEYS
    if _KEYS is None:
        from toolkit.models.schema import FULL_SCHEMA

        _KEYS = [k for k in FULL_SCHEMA if k != "wind_series"]  # a path: a file is read
    return _KEYS


KEY = st.integers(0, 10**6).map(lambda i: _keys()[i % len(_keys())])


@st.composite
def axis_files(draw):
    base = draw(st.sampled_from(['base = "gbt"\n', 'base = "gbt"\n', "",
                                 'base = "nosuch.toml"\n']))
    lines = []
    for key in draw(st.lists(KEY, min_size=1, max_size=3, unique=True)):
        if draw(st.booleans()) and key.startswith("mode_"):
            value = _toml(draw(st.lists(SCALAR, min_size=1, max_size=6)))
        else:
            value = draw(TOML_VALUE)
        lines.append(f"{key} = {value}")
    return f'name = "fuzz axis"\n{base}[parameters]\n' + "\n".join(lines) + "\n"


@FUZZ
@given(text=axis_files())
def test_fuzz_axis_file_schema(text, tmp_path):
    from toolkit.models.telescope import from_toml

    path = tmp_path / "fuzz.toml"
    path.write_text(text)
    model = outcome(lambda: from_toml(path), allow=(PlausibilityWarning,))
    event("refused" if model is None else "loaded")
    if model is None:
        return
    p = model.plant
    assert finite(p.A, p.B, p.C, p.D), text
    for k, par in model.params.items():
        v = np.asarray(par.value, dtype=float) if not isinstance(par.value, str) else None
        assert v is None or np.all(np.isfinite(v)), (k, par.value, text)
    assert 1e-30 <= model.friction.Tc <= model.friction.Ts <= 1e30


# --------------------------------------------------------------------- the design


@pytest.fixture(scope="module")
def axis34():
    import tempfile
    from pathlib import Path

    from tests.example_axes import AXIS_34M
    from toolkit.models.telescope import from_toml

    with tempfile.TemporaryDirectory() as d:
        path = Path(d) / "axis34.toml"
        path.write_text(AXIS_34M)
        return from_toml(path)


#: the design's options, each with values a servo engineer gives
DESIGN_OPTIONS = {"budget": st.floats(1e-7, 1e-4), "margin": st.floats(1.0, 3.0),
                  "frequencies": st.floats(5.0, 200.0), "samples_per_period":
                  st.floats(2.0, 20.0), "sample_rate": st.floats(50.0, 2000.0),
                  "min_mode_ratio": st.floats(1.0, 10.0), "min_delivery": st.floats(0.0, 1.0)}
#: tracking rates of a telescope (1e-7 to 1e-3 rad/s) twice as often as any number
RATE = st.one_of(st.floats(1e-7, 1e-3), st.floats(1e-7, 1e-3), NUMBER)


@st.composite
def design_options(draw):
    """At most two options, each a value an engineer gives or any number."""
    out = {}
    for name in draw(st.lists(st.sampled_from(sorted(DESIGN_OPTIONS)), max_size=2,
                              unique=True)):
        out[name] = draw(st.one_of(DESIGN_OPTIONS[name], NUMBER))
    if "frequencies" in out:
        out["frequencies"] = [out["frequencies"]]
    return out


@pytest.mark.slow
@FUZZ
@given(rate=RATE, kw=design_options(), which=st.booleans())
def test_fuzz_select_dither(rate, kw, which, model, axis34):
    from toolkit.design.selection import select_dither

    axis = model if which else axis34
    frequency = kw.get("frequencies", [None])[0]
    d = outcome(lambda: select_dither(axis, rate=rate, **kw))
    event("refused" if d is None else "feasible" if d.feasible else "infeasible")
    if d is None or not d.feasible:
        return
    numbers = [d.amplitude, d.frequency, d.predicted_cross_elevation_error]
    assert all(math.isfinite(x) for x in numbers), (rate, kw, numbers)
    assert d.amplitude > 0 and d.frequency > 0 and d.predicted_cross_elevation_error >= 0
    fs = kw.get("sample_rate", axis.sample_rate)
    assert d.frequency < fs / 2  # below the controller's Nyquist frequency
    if frequency is not None:
        assert d.frequency == pytest.approx(frequency)


# ------------------------------------------------------------------ the command line

#: option -> (commands, the unit a good value has)
CLI_OPTIONS = {
    "--rate": (("select", "limit-cycle", "simulate"), "mdeg/s"),
    "--dt": (("simulate",), "ms"), "--frequency": (("select", "simulate"), "Hz"),
    "--amplitude": (("simulate",), "deg/s"), "--budget": (("select",), "mdeg"),
    "--sample-rate": (("select",), "Hz"), "--margin": (("select",), ""),
    "--samples-per-period": (("select",), ""), "--min-mode-ratio": (("select",), ""),
    "--min-delivery": (("select",), ""), "--ramp": (("simulate",), "s"),
    "--max-memory": (("select", "limit-cycle", "simulate"), "MiB"),
}
CLI_UNITS = ["", "mdeg/s", "deg/s", "rad/s", "Hz", "kHz", "s", "ms", "us", "mdeg", "arcsec",
             "MiB", "GiB", "kg", "blorb", "%", " deg/s", "**9**9"]
OPTION_TEXT = st.builds(lambda n, u: n + u, NUMBER_TEXT, st.sampled_from(CLI_UNITS))


@st.composite
def command_lines(draw):
    command = draw(st.sampled_from(["select", "limit-cycle", "simulate"]))
    options = [o for o, (cmds, _) in CLI_OPTIONS.items() if command in cmds]
    argv = [command, "--json"]
    for opt in draw(st.lists(st.sampled_from(options), min_size=1, max_size=3, unique=True)):
        good = draw(st.booleans())
        unit = CLI_OPTIONS[opt][1]
        value = (f"{draw(st.floats(0.05, 5.0)):.3g}{unit}" if good else draw(OPTION_TEXT))
        argv += [opt, value]
    if command == "simulate":
        argv += ["--duration", "1s", "--window", "0.5s", "1s"]
        if "--dt" not in argv:
            argv += ["--dt", "1ms"]
    if command == "limit-cycle":
        argv += ["--method", "df"]
    return argv


def _finite_json(value, where="output"):
    if isinstance(value, dict):
        for k, v in value.items():
            _finite_json(v, f"{where}.{k}")
    elif isinstance(value, list):
        for i, v in enumerate(value):
            _finite_json(v, f"{where}[{i}]")
    elif isinstance(value, float):
        assert not math.isnan(value), where


@pytest.mark.slow
@FUZZ
@given(argv=command_lines())
def test_fuzz_command_line_options(argv, capsys):
    status, out, err = run_main(argv, capsys)
    event(f"{argv[0]} exit {status}")
    assert "Traceback" not in err, (argv, err)
    assert status in (0, 2), (argv, status, err)
    if status == 2:
        lines = err.strip().splitlines()
        assert len(lines) == 1 and out == "", (argv, err)
        assert "--" in lines[0] or "argument" in lines[0], (argv, lines[0])
        return
    _finite_json(json.loads(out))


# the API runs the CLI fuzz cannot reach cheaply: a simulation of the example plant


@FUZZ
@given(duration=st.one_of(ANY_FLOAT, st.floats(0.01, 0.3)),
       dt=st.one_of(st.none(), ANY_FLOAT, st.floats(1e-4, 1e-2)), rate=NUMBER, tc=NUMBER)
def test_fuzz_simulate_api(duration, dt, rate, tc):
    from toolkit.friction.karnopp import Karnopp
    from toolkit.models.examples import two_mass
    from toolkit.simulation.simulator import simulate

    law = outcome(lambda: Karnopp(tc, 1.2 * tc, 1e-7))
    if law is None:
        return

    def run():
        try:
            return simulate(two_mass(), law, duration, dt=dt, inputs={"rate": rate},
                            max_memory=2**26)
        except DivergenceError as exc:  # a run that left the state bound, named
            assert "t = " in str(exc)
            return None

    res = outcome(run)
    event("refused" if res is None else "ran")
    if res is not None:
        for name, y in res.outputs.items():
            assert np.all(np.isfinite(y)), (name, duration, dt, rate, tc)
        assert np.all(np.abs(res.friction) <= law.Ts * (1 + 1e-12))
