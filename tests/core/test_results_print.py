"""Results print as short summaries with units, render as HTML tables, and plot as titled
figures with units; on plants other than the built-in GBT model."""

from __future__ import annotations

import math
import tempfile
import warnings
from pathlib import Path

import numpy as np
import pytest

from tests.design.test_design_plants import two_mass_plant
from tests.lazy import ct, deferred
from tests.plot_checks import assert_result_figure
from toolkit.analysis.limitcycle import critical_rate, predict_limit_cycle
from toolkit.calibration.fitting import FitResult
from toolkit.calibration.paper import AMPLITUDES_DEG_S, Evaluation
from toolkit.core import summary as _summary
from toolkit.core.units import DEG, MDEG
from toolkit.design.law_validation import LawCheck
from toolkit.design.selection import design_chart, select_dither
from toolkit.design.validation import Validation
from toolkit.friction.karnopp import Karnopp
from toolkit.identification.fit import Identification
from toolkit.models.examples import pid_mass, relay_plant, two_mass
from toolkit.simulation.simulator import simulate, simulate_batch
from toolkit.studies.sweeps import Robustness, Table

#: one pytest-xdist worker runs this module (tests/conftest.py): every result instance is
#  one module fixture
ONE_WORKER = True

# subclasses of python-control's nonlinearity: imported on a test's first call
CoulombFriction = deferred("toolkit.friction", "CoulombFriction")

LAW = Karnopp(0.5, 0.8, 1e-7)
RATE = 0.3 * MDEG
UNITS = ("s", "Hz", "mdeg", "deg/s", "mdeg/s", "ms", "%", "rad/s", "plant units", "N m s/rad",
         "N m", "deg")


@pytest.fixture(scope="module")
def bare_design():
    Tc = 1e8
    law = Karnopp(Tc, 1.25 * Tc, 0.67 * MDEG / 50)
    return two_mass_plant(), law


def _budget():
    """An error budget as ``dither simulate`` gives one (built directly: a simulated
    budget takes runs of several seconds)."""
    from toolkit.models.budget import SOURCES, BudgetPart, ErrorBudget

    parts = {src: BudgetPart(source=src, included=src != "quantisation",
                             rms_simulated=None if src == "quantisation" else 1e-7 * (i + 1),
                             max_simulated=None if src == "quantisation" else 3e-7 * (i + 1),
                             rms_predicted=1.1e-7 * (i + 1) if src in ("dither", "wind")
                             else None, note=f"{src} as a difference of runs")
             for i, src in enumerate(SOURCES)}
    return ErrorBudget(output="cross_elevation_error", window=(35.0, 40.0), parts=parts,
                       total_rms=5e-7, total_max=1.4e-6)


def _geared():
    """The results of an axis driven through gears with backlash: the exact run of a
    dithered counter-torque pair with bearing friction, the periodic orbit of a PI
    position loop through one mesh, and the dither design of a 25-m class pair (the axes
    of tests/analysis/test_backlash_*.py and tests/design/test_backlash_pair.py)."""
    from tests.design.test_backlash_pair import CORNERS, TC, TS
    from tests.design.test_backlash_pair import RATE as PAIR_RATE
    from tests.design.test_backlash_pair import _axis as pair_axis
    from toolkit.analysis.backlash import Drive, GearedAxis, Servo, simulate_backlash
    from toolkit.analysis.backlash_orbit import backlash_orbit
    from toolkit.analysis.backlash_reference import reference_contacts
    from toolkit.design.backlash import select_geared_dither

    drives = (Drive(inertia=0.1, stiffness=400.0, play=2e-3, damping=0.5, bias=0.6),
              Drive(inertia=0.15, stiffness=300.0, play=3e-3, damping=0.2, bias=-0.25))
    dithered = GearedAxis(drives=drives, inertia=1.0, coulomb=0.3, stiction=0.45,
                          servo=Servo(kp=8.0, ki=20.0, feedback="rate", rate=0.01, kpp=2.0,
                                      kip=1.0, dither=(0.1, 3.0)))
    loop = GearedAxis(drives=[Drive(inertia=1.0, stiffness=100.0, play=0.01, damping=1.0)],
                      inertia=1.0, servo=Servo(kp=24.0, ki=16.0, kv=12.0))
    geared = select_geared_dither(pair_axis(), Karnopp(TC, TS, 1e-9), rate=PAIR_RATE,
                                  corners=CORNERS[:2])
    return {
        "BacklashRun": simulate_backlash(dithered, t_end=2.0),
        "BacklashOrbit": backlash_orbit(loop, x0=loop.initial_state(theta=0.05,
                                                                    deltas=[-0.05]),
                                        settle=10.0),
        "GearedDesign": geared,
        "DriveMargins": geared.margins[0][1],
        "DriveReport": _drive_report()[0],
        "DrivesDesign": _drives_design(),
        "ContactRun": reference_contacts(pair_axis(dither=(0.01, 30.0)), t_end=0.2,
                                         dt=5e-5),
        "MeshContact": _mesh_contact(),
        **_gap_run(),
    }


def _gap_run():
    """A short run of the counter-torqued 34-m pair of tests/analysis/test_gap_run.py
    with its meshes' play, under a dither that opens them."""
    from tests.analysis.test_gap_run import PAIR
    from toolkit.analysis.gap_run import track_gaps
    from toolkit.friction.dither import Dither
    from toolkit.models.telescope import from_toml

    with tempfile.TemporaryDirectory() as tmp:
        p = Path(tmp) / "pair.toml"
        p.write_text(PAIR)
        m = from_toml(p)
    run = track_gaps(m, 0.05 * MDEG, dither=Dither(0.35 * DEG, 100.0), duration=0.1,
                     dt=3e-5)
    return {"GapRun": run, "GroupGaps": run.groups[0]}


def _mesh_contact():
    from tests.models.test_drives import PAIRED
    from toolkit.models.contacts import simulated_contacts
    from toolkit.models.telescope import from_toml

    with tempfile.TemporaryDirectory() as tmp:
        p = Path(tmp) / "paired.toml"
        p.write_text(PAIRED)
        m = from_toml(p)
    return simulated_contacts(m, t=[0.0, 1.0, 2.0], pinion_torque=[0.0, 1e5, -1e5])[0]


def _drive_report():
    """The margins of the paired-drive 70-m axis file of tests/models/test_drives.py."""
    import tempfile
    from pathlib import Path

    from tests.models.test_drives import PAIRED
    from toolkit.design.drives import drive_report
    from toolkit.models.telescope import from_toml

    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "paired.toml"
        path.write_text(PAIRED)
        model = from_toml(path)
    return drive_report(model, amplitude=0.01, frequency=90.0), model


def _drives_design():
    """The design of that axis within its drives' limits."""
    from toolkit.design.drives import select_for_drives

    return select_for_drives(_drive_report()[1], rate=RATE)


def _results(bare_design):
    """One of every public result class, from non-GBT plants (or built directly where a
    run would take long: the printing does not depend on how the numbers were made)."""
    plant, law = bare_design
    lc = predict_limit_cycle(pid_mass(), LAW, inputs={"setpoint": 1.0})
    design = select_dither(plant, law, rate=RATE, sample_rate=1000.0)
    chart = design_chart(plant, law, rate=RATE, sample_rate=1000.0,
                         amplitudes=design.amplitude * np.geomspace(0.2, 5, 7),
                         frequencies=np.geomspace(10, 100, 5))
    batch = simulate_batch(pid_mass(), [{"inputs": {"setpoint": s}} for s in (0.5, 1.0)],
                           3.0, dt=1e-3, friction=LAW, summary=(1.0, 3.0))
    n = 3
    table = Table(rows=[{"rate": r, "mu": 0.0015, "max_xel": 1e-5 * r / MDEG,
                         "waveform": "sine", "cycling": True, "quenched": r > 0.2 * MDEG}
                        for r in np.array([0.1, 0.3, 0.5]) * MDEG],
                  columns=("rate", "mu", "max_xel", "waveform", "cycling", "quenched"),
                  units={"rate": "rad/s", "mu": "1", "max_xel": "rad", "waveform": "",
                         "cycling": "", "quenched": ""})
    rob = Robustness(table=table, quenched_fraction=0.5, n_cycling=2, worst_max_el=1e-6,
                     worst_max_xel=2e-5, worst_case={"rate": 0.1 * MDEG, "mu": 0.0015},
                     criteria={"max_stuck_time": 0.05, "max_pp_ratio": 0.5},
                     dither={"amplitude": 0.18 * DEG, "frequency": 30.0,
                             "waveform": "sine", "ramp": 5.0}, n=n, seed=0)
    val = Validation(
        amplitudes=np.array([0.1, 0.2, 0.3]) * DEG,
        simulated_cross_elevation_error=np.array([3.0, 1.0, 2.0]) * 1e-3 * MDEG,
        simulated_elevation_error=np.full(3, 1e-4 * MDEG),
        simulated_stuck_fraction=np.zeros(3),
        predicted_cross_elevation_error=np.array([np.nan, 1.2, 1.9]) * 1e-3 * MDEG,
        predicted_feasible=np.array([False, True, True]), chosen_amplitude=0.2 * DEG,
        frequency=30.0, chosen_simulated_cross_elevation_error=1e-3 * MDEG,
        chosen_simulated_elevation_error=1e-4 * MDEG,
        chosen_predicted_cross_elevation_error=1.2e-3 * MDEG,
        chosen_predicted_elevation_error=1e-4 * MDEG,
        undithered_cross_elevation_error=0.7 * MDEG, undithered_elevation_error=0.1 * MDEG,
        sweep_minimum=1e-3 * MDEG, sweep_best_amplitude=0.2 * DEG,
        ratio_to_sweep_minimum=1.0, prediction_ratio=1.2)
    from tests.example_axes import AXIS_70M
    from toolkit.analysis.limitcycle import compare_with_simulation
    from toolkit.design.robust import FrictionCase, RobustDesign
    from toolkit.design.selection import (
        Conflict,
        DesignSettings,
        DitherPredictor,
        Relaxation,
        WaveformVerdict,
    )
    from toolkit.friction.laws import Stribeck
    from toolkit.identification.laws_fit import LawIdentification
    from toolkit.identification.servo_fit import ServoIdentification
    from toolkit.identification.stribeck_curve import CurveStart
    from toolkit.models.telescope import from_toml
    from toolkit.simulation.simulate_laws import simulate_law
    from toolkit.studies.mechanism import MechanismStudy
    from toolkit.studies.ramp import RampStudy

    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "axis70.toml"
        path.write_text(AXIS_70M)
        axis = from_toml(path)
    path_70m = Path(tempfile.mkdtemp()) / "axis70.toml"  # the sampled servo's run
    path_70m.write_text(AXIS_70M)
    pred = DitherPredictor(plant, law, rate=RATE, settings=DesignSettings(sample_rate=1000.0))
    fit = FitResult(values={"mu": 0.0015, "vc": 0.67 * MDEG, "mode_damping": [0.01, 0.02]},
                    model=None, targets=[], before=[], after=[], cost=0.1, evaluations=12)
    k = np.array([1.0, 2.0])
    laws = LawCheck(names=("Karnopp", "Stribeck"), laws=(LAW, LAW),
                    cycling=np.array([True, True]), quenched=np.array([True, False]),
                    max_xel=k * 1e-5, max_el=k * 1e-6, max_xel_off=k * 1e-4, pp_xel=k * 1e-5,
                    pp_xel_off=k * 1e-4, stuck_on=k * 1e-3, stuck_off=k, predicted_xel=1e-5,
                    predicted_el=1e-6, wheel_amplitude=1e-2, sliding_amplitude=k * np.nan)
    corner = FrictionCase(label="mu=0.0018, a=1.6", kind="corner",
                          values=(("mu", 0.0018), ("a", 1.6)), Tc=2.4e4, Ts=3.8e4,
                          predicted_cross_elevation_error=2.1e-3 * MDEG,
                          objective=2.2e-3 * MDEG, quench_amplitude=0.15 * DEG,
                          quench_margin=1.2, satisfied=True)
    return {
        "LimitCycle exact": lc,
        "LimitCycle df": predict_limit_cycle(two_mass(), Karnopp(1.0, 1.3, 1e-7),
                                             rate=1e-4, method="df"),
        "Orbit": lc.orbit,
        "CriticalRate": critical_rate(two_mass(), Karnopp(1.0, 1.3, 1e-7),
                                      bracket=(1e-4, 2e-3), rtol=0.05, method="df"),
        "SimulationResult": simulate(pid_mass(), LAW, 3.0, dt=1e-3, inputs={"setpoint": 1.0}),
        "BatchSummary": batch,
        "DitherDesign": design,
        "AveragedSystem": design.averaged,
        "DesignChart": chart,
        "Table": table,
        "Robustness": rob,
        "Validation": val,
        "FitResult": fit,
        "LawCheck": laws,
        "Constraint": design.constraints[0],
        "Conflict": Conflict("sampling", "<=", 10.0, "Hz", "sampling allows <= 10 Hz at "
                             "100 Hz (10 samples per period)",
                             (Relaxation("sample_rate", "--sample-rate", "a controller at >= "
                                         "225 Hz (now 100 Hz)"),)),
        "WaveformVerdict": WaveformVerdict("square", True, 0.1 * DEG, 2e-3 * MDEG, 4 / math.pi,
                                           "feasible at its best amplitude", 30.0),
        "Margins": axis.margins(),
        "design Evaluation": pred.evaluate(design.amplitude, [design.frequency]),
        "WindowSummary": simulate(pid_mass(), LAW, 3.0, dt=1e-3, inputs={"setpoint": 1.0},
                                  record="window", window=(1.0, 3.0)),
        "LawSimulationResult": simulate_law(pid_mass(), Stribeck(0.5, 0.8, 1e-3), 2.0, dt=1e-3,
                                            inputs={"setpoint": 1.0}),
        "SimulatedCycle": compare_with_simulation(pid_mass(), LAW, prediction=lc,
                                                  inputs={"setpoint": 1.0}),
        "RampStudy": RampStudy(ramps=(0.0, 5.0), windows=((35.0, 40.0), (115.0, 120.0)),
                               max_xel=np.array([[5.5, 4.3], [11.0, 4.3]]) * 1e-2 * MDEG,
                               max_el=np.full((2, 2), 0.014 * MDEG), stuck_fraction=np.zeros(
                                   (2, 2)), amplitude=0.18 * DEG, frequency=30.0, dt=1.04e-4),
        "MechanismStudy": MechanismStudy(
            amplitudes=k * 0.1 * DEG, frequency=30.0, rate=RATE, window=(35.0, 40.0),
            dt=1e-4, dt_frictionless=1e-4,
            simulated={"cross_elevation_error": k * 1e-5, "elevation_error": k * 1e-6},
            stuck_fraction=k * 0.01, longest_stuck=k * 1e-4,
            frictionless={"cross_elevation_error": k * 1e-5, "elevation_error": k * 1e-6},
            leakage={"cross_elevation_error": k * 1e-5, "elevation_error": k * 1e-6},
            harmonic=k * 1e-8, design_transient=k * 1e-6, design_total=k * 1.1e-5,
            averaged_transient={"cross_elevation_error": k * 1e-6, "elevation_error": k * 0},
            undithered={"cross_elevation_error": 1e-5, "elevation_error": 3e-6}),
        "Identification": Identification(
            model=axis, logs=(), values={"mu": 0.0019, "a": None},
            intervals={"mu": (0.00189, 0.00191), "a": None},
            errors={"mu": {"jacobian": 1e-5, "bootstrap": 1e-4, "ratio": 2e-5, "step": 1e-4,
                           "resolution": 1e-3}, "a": None},
            correlation=None, identified={"mu": True, "a": False}, Ts=2.2e4, Tc=1.9e4,
            runs=900, dt=5e-4),
        "ErrorBudget": _budget(),
        "ServoResult": from_toml(path_70m, controller="sampled", sample_rate=250.0,
                                 computation_delay=1 / 250).track(RATE, duration=0.5, dt=1e-4),
        "Evaluation": Evaluation(
            pp_mdeg=1.4, xel_max_mdeg=0.7, el_max_mdeg=0.19, stuck_fraction={0.3: 0.5},
            amplitudes=np.array(AMPLITUDES_DEG_S), xel_max_dither_mdeg=k, el_max_dither_mdeg=k,
            best_amplitude=0.18, xel_ratio_018=18.0, el_ratio_018=14.0),
        "FrictionCase": corner,
        "RobustDesign": RobustDesign(
            ranges=(("mu", 0.0012, 0.0018), ("a", 1.2, 1.6)), cases=(corner,), worst=corner,
            scanned=9, scan_worst=2.1e-3 * MDEG, scan_worst_label=corner.label,
            quench_monotone=True),
        "ServoIdentification": ServoIdentification(
            model=axis, logs=(), parameters=("position_bandwidth", "rate_integral"),
            values={"position_bandwidth": 0.22, "rate_integral": None},
            intervals={"position_bandwidth": (0.219, 0.221), "rate_integral": None},
            errors={"position_bandwidth": {"jacobian": 1e-3, "bootstrap": 2e-3, "step": 0.0},
                    "rate_integral": None},
            correlation={("position_bandwidth", "Tc"): 0.01},
            identified={"position_bandwidth": True, "rate_integral": False}, Tc=1.0e4,
            Ts=1.4e4, runs=31, dt=5e-4),
        "LawIdentification": LawIdentification(
            model=axis, logs=(), kind="stribeck", law=Stribeck(2e4, 3e4, 1e-3),
            values={"Ts": 3e4, "Tc": 2e4, "vs": 1e-3, "sigma2": None},
            intervals={"Ts": (2.9e4, 3.1e4), "Tc": (1.95e4, 2.05e4), "vs": (8e-4, 1.2e-3),
                       "sigma2": None},
            errors={"Ts": {"jacobian": 0.01, "bootstrap": 0.02, "tau": 1.0},
                    "Tc": {"jacobian": 0.01, "bootstrap": 0.01, "tau": 1.0},
                    "vs": {"jacobian": 0.1, "bootstrap": 0.12, "tau": 1.0}, "sigma2": None},
            correlation={("Ts", "Tc"): 0.3},
            identified={"Ts": True, "Tc": True, "vs": True, "sigma2": False},
            runs=120, dt=5e-4),
        "CurveStart": CurveStart(
            values={"Ts": 3e4, "Tc": 2e4, "vs": 1e-3, "sigma2": 0.0},
            read={"Ts": True, "Tc": True, "vs": False, "sigma2": False},
            points=np.array([[1e-3, 2e4, 5.0], [2e-3, 2.01e4, 6.0]])),
        **_geared(),
    }


@pytest.fixture(scope="module")
def results(bare_design):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return _results(bare_design)


#: the toolkit's public dataclasses that are not results but inputs and building blocks:
#: friction laws, settings, parameters, matrices (their dataclass repr is one line)
NOT_RESULTS = {"Karnopp", "Stribeck", "LuGre", "DesignSettings", "Settings", "FreeParameter",
               "Target", "Parameter", "PlantMatrices", "DiscretePlant", "InputProgram",
               "Relaxation", "RunProtocol", "Loop", "Segment", "AxisLog", "Replay",
               "BudgetPart", "Mechanics", "SampledController", "Drive", "Servo", "GearedAxis",
               "DriveGroup", "DriveArrangement"}


def _public_dataclasses() -> dict[str, type]:
    """Every dataclass defined in the toolkit that a public module exports (its
    ``__all__``, else its names without an underscore), by ``module.name``."""
    import dataclasses
    import importlib
    import inspect
    import pkgutil

    import toolkit
    from toolkit.compat import MOVED

    found = {}
    for info in pkgutil.walk_packages(toolkit.__path__, "toolkit."):
        if info.name in MOVED or any(p.startswith("_") for p in info.name.split(".")):
            continue  # an old path (the module is found at its new place) or a private one
        mod = importlib.import_module(info.name)
        names = getattr(mod, "__all__", None) or [n for n in vars(mod) if n[0] != "_"]
        for n in names:
            obj = getattr(mod, n, None)
            if (inspect.isclass(obj) and dataclasses.is_dataclass(obj)
                    and obj.__module__.startswith("toolkit.")):
                found[f"{obj.__module__}.{obj.__name__}"] = obj
    return found


def test_every_public_result_class_has_a_summary_and_an_instance_here(results):
    classes = _public_dataclasses()
    assert len(classes) >= 30  # the enumeration finds the toolkit's classes
    built = {type(r) for r in results.values()}
    for qualname, cls in classes.items():
        if cls.__name__ in NOT_RESULTS:
            continue
        assert issubclass(cls, _summary.Summary), f"{qualname} prints as a plain dataclass"
        assert cls in built, f"no instance of {qualname} is checked by these tests"


def test_inputs_print_on_one_line():
    from toolkit.design.selection import DesignSettings, Relaxation

    for obj in (LAW, DesignSettings(), Relaxation("sample_rate", "--sample-rate", "more")):
        assert len(repr(obj).splitlines()) == 1, repr(obj)


def test_every_result_prints_short_with_units(results):
    for name, r in results.items():
        text = repr(r)
        lines = text.splitlines()
        assert 2 <= len(lines) < 15, (name, text)
        assert lines[0].startswith(type(r).__name__), (name, lines[0])
        assert "array(" not in text and "sys[" not in text, (name, text)
        assert max(len(line) for line in lines) <= 110, (name, text)
        assert any(line.endswith(f" {u}") for line in lines[1:] for u in UNITS), (name, text)
        assert str(r) == text  # print() shows the same summary


def test_the_design_prints_its_numbers_in_readable_units(results):
    d = results["DitherDesign"]
    text = repr(d)
    assert len(text) < 900  # was ~3000 characters of dataclass fields
    assert f"amplitude                  {d.amplitude / DEG:.4g} deg/s" in text
    assert f"{d.frequency:.4g} Hz" in text
    assert f"{d.predicted_cross_elevation_error / MDEG:.4g} mdeg" in text


def test_every_result_renders_an_html_table(results):
    for name, r in results.items():
        page = r._repr_html_()
        assert page.startswith("<table") and page.endswith("</table>"), name
        title, rows = r._summary()
        assert page.count("<tr>") == 1 + min(len(rows), _summary.MAX_ROWS), name
        assert _summary.table_html(title, rows) == page
        assert "<script" not in page


def test_summary_rows_are_cut_and_text_escaped():
    rows = [(f"row {i}", float(i), "s") for i in range(30)]
    text = _summary.text("many", rows)
    assert len(text.splitlines()) == 1 + _summary.MAX_ROWS
    assert text.splitlines()[-1].strip() == f"... {30 - _summary.MAX_ROWS + 1} more"
    page = _summary.table_html("<b>&", [("a<b", "x & y", "")])
    assert "&lt;b&gt;&amp;" in page and "a&lt;b" in page and "x &amp; y" in page
    assert _summary.show(0.5, unit="%") == "50" and _summary.show(2e-3, unit="ms") == "2"
    assert _summary.show(float("nan"), unit="s") == "nan"
    assert _summary.show("x" * 200).endswith("\u2026")


def test_every_plot_returns_a_titled_figure_with_units(results):
    r = results
    assert_result_figure(r["LimitCycle exact"].plot(("velocity", "position")),
                         "Exact limit cycle of PID-positioned mass")
    assert_result_figure(r["SimulationResult"].plot(), "Simulation of PID-positioned mass")
    assert_result_figure(r["DesignChart"].plot(), "Design chart")
    assert_result_figure(r["Table"].plot("rate", "max_xel"), "max_xel against rate")
    assert_result_figure(r["Robustness"].plot(), "Robustness")
    assert_result_figure(r["Validation"].plot(), "Validation")
    assert_result_figure(r["LimitCycle df"].plot(), "Describing function of two-mass")


def test_plot_draws_on_the_callers_axes(results):
    from matplotlib.figure import Figure

    fig = Figure()
    axes = fig.subplots(2, 1)
    out = results["SimulationResult"].plot(["velocity", "position"], ax=axes)
    assert out is fig and "Simulation" in axes[0].get_title()
    with pytest.raises(ValueError, match="ax must"):
        results["SimulationResult"].plot(["velocity", "position"], ax=axes[0])


def _inside(ax, z):
    (x0, x1), (y0, y1) = ax.get_xlim(), ax.get_ylim()
    return x0 <= z.real <= x1 and y0 <= z.imag <= y1


@pytest.mark.parametrize("case", ["two-mass", "relay", "unnamed"])
def test_df_plot_shows_both_curves_where_they_meet(case):
    if case == "two-mass":
        lc = predict_limit_cycle(two_mass(), Karnopp(1.0, 1.3, 1e-7), rate=1e-4,
                                 method="df")
    else:
        p = relay_plant()
        if case == "unnamed":  # python-control's generated name is never shown
            p = ct.ss(p.A, p.B, p.C, p.D, inputs=["friction"], outputs=["velocity"])
        lc = predict_limit_cycle(p, CoulombFriction(1.0), method="df")
    assert lc.exists
    fig = lc.plot()
    title = assert_result_figure(fig, "Nyquist curve and -1/N locus")
    assert ("the friction loop" in title) == (case == "unnamed")
    ax = fig.axes[0]
    nyquist, locus = ax.lines[2], ax.lines[4]  # after the two axis lines
    assert "Nyquist" in nyquist.get_label() and "1/N" in locus.get_label()
    stable = [x for x in lc.intersections if x["stable"]]
    marks = [ln for ln in ax.lines if ln.get_marker() == "o"]
    assert len(marks) == len(lc.intersections)
    # every intersection inside the window, and both curves pass through it visibly:
    # a fair share of each curve's drawn points lies inside the axes
    for ln in marks:
        assert _inside(ax, complex(ln.get_xdata()[0], ln.get_ydata()[0]))
    for curve in (nyquist, locus):
        z = curve.get_xdata() + 1j * curve.get_ydata()
        assert np.mean([_inside(ax, p) for p in z]) > 0.02, curve.get_label()
    # the marked stable point is the cycle the result reports
    a, f = stable[-1]["amplitude"], stable[-1]["frequency"]
    assert any(f"A = {a:.3g}, {f:.3g} Hz" in ln.get_label() for ln in marks)


def test_df_response_for_python_control(results):
    from control.ctrlplot import ControlPlot

    resp = results["LimitCycle df"].describing_function_response()
    cplt = resp.plot()
    assert isinstance(cplt, ControlPlot)
    assert cplt.figure._suptitle.get_text() == "Nyquist plot for two-mass rate loop"
    with pytest.raises(ValueError, match="method='df'"):
        results["LimitCycle exact"].describing_function_response()
