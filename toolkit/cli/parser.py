"""The argument parser of the ``dither`` command line: one function per subcommand adds
its parser and options (:data:`COMMANDS`), and :func:`build_parser` puts them together.

Building the parser imports neither the subcommands' runners nor the analyses they run
(each is imported when its command runs), and a command line's parser holds the options
of the subcommand it runs only (:func:`build_parser`'s ``only``), so that ``dither
--help`` imports no numpy and takes little more than the interpreter's start
(``benchmarks/bench_cli.py``).
"""

from __future__ import annotations

import argparse
from collections.abc import Callable, Mapping

from toolkit import __version__
from toolkit.cli.argtypes import (
    HelpFormatter,
    Parser,
    config_path,
    number,
    output_dir,
    output_path,
    quantity,
    size,
    values,
    waveforms,
    worker_count,
)
from toolkit.cli.output import units_option
from toolkit.core.signature import keywords
from toolkit.core.units import MDEG
from toolkit.errors import UsageError
from toolkit.friction.waveforms import PERIODIC_WAVEFORMS, WAVEFORMS

__all__ = ["COMMANDS", "build_parser", "command_of", "check_ranges", "subcommand", "rate_option",
           "max_time_option",
           "run_options", "max_memory_option", "add_select", "add_limit_cycle",
           "add_simulate", "add_sweep", "add_calibrate", "add_identify", "add_config"]


# ---------------------------------------------------------------------------------------
# the runners, imported when their subcommand runs (a help imports none of them)
# ---------------------------------------------------------------------------------------

def _cmd_select(args) -> int:  # toolkit.cli.design.cmd_select
    from toolkit.cli.design import cmd_select as run

    return run(args)


def _cmd_limit_cycle(args) -> int:  # toolkit.cli.design.cmd_limit_cycle
    from toolkit.cli.design import cmd_limit_cycle as run

    return run(args)


def _cmd_simulate(args) -> int:  # toolkit.cli.simulate.cmd_simulate
    from toolkit.cli.simulate import cmd_simulate as run

    return run(args)


def _cmd_sweep(args) -> int:  # toolkit.cli.sweep.cmd_sweep
    from toolkit.cli.sweep import cmd_sweep as run

    return run(args)


def _cmd_calibrate(args) -> int:  # toolkit.cli.axisfile.cmd_calibrate
    from toolkit.cli.axisfile import cmd_calibrate as run

    return run(args)


def _cmd_identify(args) -> int:  # toolkit.cli.identify.cmd_identify
    from toolkit.cli.identify import cmd_identify as run

    return run(args)


def _cmd_config_check(args) -> int:  # toolkit.cli.axisfile.cmd_config_check
    from toolkit.cli.axisfile import cmd_config_check as run

    return run(args)


def _cmd_config_template(args) -> int:  # toolkit.cli.axisfile's
    from toolkit.cli.axisfile import cmd_config_template as run

    return run(args)


# ---------------------------------------------------------------------------------------
# options several subcommands take
# ---------------------------------------------------------------------------------------

def max_memory_option(p) -> None:
    """Add ``--max-memory``, the memory the runs may take, to a parser.

    Parameters
    ----------
    p : argparse.ArgumentParser
        The subcommand's parser.
    """
    p.add_argument("--max-memory", type=size, metavar="SIZE",
                   help="memory the runs may take, e.g. 4GiB (default: half of what is "
                   "available); a larger run is refused before it starts")


def max_time_option(p) -> None:
    """Add ``--max-time``, the wall time a single command on a large model may take, to a
    parser (:func:`toolkit.models.size.check_model_time`).

    Parameters
    ----------
    p : argparse.ArgumentParser
        The subcommand's parser.
    """
    p.add_argument("--max-time", type=quantity("time"), metavar="T",
                   help="wall time the command may take, e.g. 20min (default 10 min); an "
                   "axis file of many structural modes is timed before its model is built "
                   "and refused when its estimate is longer (a model of 64 states or more "
                   "is timed, the estimate shown when over 10 s)")


def _common(p, *, json_: bool = True) -> None:
    p.add_argument("--config", type=config_path, metavar="MODEL.toml",
                   help="telescope model file (default: the built-in GBT-like model)")
    if json_:
        p.add_argument("--json", action="store_true", help="print machine-readable JSON")


def subcommand(sub, name: str, help_: str, description: str, *, json_: bool = True):
    """A subcommand's parser with the options every one takes (``--config``, ``--json``).

    Parameters
    ----------
    sub : argparse._SubParsersAction
        The subcommands of the ``dither`` parser.
    name : str
        The subcommand.
    help_ : str
        Its line in ``dither --help``.
    description : str
        The description of its own ``--help``.
    json_ : bool
        Whether it takes ``--json``.

    Returns
    -------
    argparse.ArgumentParser
        The subcommand's parser.
    """
    p = sub.add_parser(name, help=help_, description=description,
                       formatter_class=HelpFormatter)
    _common(p, json_=json_)
    return p


def rate_option(p) -> None:
    """Add ``--rate``, one azimuth tracking rate (default the paper's 0.3 mdeg/s).

    Parameters
    ----------
    p : argparse.ArgumentParser
        The subcommand's parser.
    """
    p.add_argument("--rate", type=quantity("rate"), default=0.3 * MDEG, metavar="RATE",
                   help="azimuth tracking rate, e.g. 0.3mdeg/s (default)")


def run_options(p, *, window: bool = True) -> None:
    """Add ``--duration``, ``--dt`` and (``window``) ``--window`` of simulation runs.

    Parameters
    ----------
    p : argparse.ArgumentParser
        The subcommand's parser.
    window : bool
        Whether to add ``--window`` (the window of the statistics).
    """
    p.add_argument("--duration", type=quantity("time"), default=40.0, metavar="T",
                   help="simulated time, e.g. 40s (default 40s)")
    p.add_argument("--dt", type=quantity("time"), default=None, metavar="DT",
                   help="simulation step, e.g. 1ms (default: 1ms without dither, else a step "
                   "that resolves the dither, toolkit.simulation.steps)")
    if window:
        p.add_argument("--window", type=quantity("time", minimum="nonnegative"), nargs=2,
                       default=[35.0, 40.0], metavar=("T0", "T1"),
                       help="window of the statistics, e.g. 35s 40s (default, the paper's)")


# ---------------------------------------------------------------------------------------
# the subcommands
# ---------------------------------------------------------------------------------------

def add_select(sub) -> None:
    """Add ``dither select`` (:func:`toolkit.cli.design.cmd_select`).

    Parameters
    ----------
    sub : argparse._SubParsersAction
        The subcommands of the ``dither`` parser.
    """
    p = subcommand(sub, "select", "the chosen dither and its reasoning",
                   "Choose the dither amplitude and frequency for a tracking rate from "
                   "linear analysis (no simulation), and print the constraints that bound "
                   "the choice.")
    rate_option(p)
    p.add_argument("--waveform", choices=PERIODIC_WAVEFORMS, default="sine",
                   help="dither waveform (default sine)")
    p.add_argument("--choose-waveform", action="store_true",
                   help="compare sine, triangle, square and gaussian and pick the best")
    p.add_argument("--frequency", type=quantity("frequency"), metavar="F",
                   help="fix the dither frequency, e.g. 30Hz (default: searched)")
    p.add_argument("--budget", type=quantity("angle"), metavar="ERR",
                   help="pointing budget on the max errors, e.g. 0.1mdeg or 0.5arcsec")
    p.add_argument("--sample-rate", type=quantity("frequency"), metavar="FS",
                   help="controller sample rate, e.g. 200Hz (default: the model's)")
    p.add_argument("--min-mode-ratio", type=number(lo=1.0), default=3.0, metavar="R",
                   help="dither frequency over the highest structural mode (default 3)")
    p.add_argument("--samples-per-period", type=number(lo=2.0), default=10.0,
                   metavar="N", help="controller samples per dither period (default 10)")
    p.add_argument("--margin", type=number(lo=1.0), metavar="M",
                   help="design margin: factor >= 1 on the breakaway bound (default "
                   "toolkit.design.selection.MARGIN, 1; the amplitude margin on the "
                   "quench is quench_margin)")
    p.add_argument("--min-delivery", type=number(lo=0.0), default=None, metavar="R",
                   help="smallest delivery of the dither to the wheel, relative to the "
                   "lowest admissible frequencies (default 0.03)")
    max_memory_option(p)
    max_time_option(p)
    units_option(p)
    p.set_defaults(func=_cmd_select)


def add_limit_cycle(sub) -> None:
    """Add ``dither limit-cycle`` (:func:`toolkit.cli.design.cmd_limit_cycle`).

    Parameters
    ----------
    sub : argparse._SubParsersAction
        The subcommands of the ``dither`` parser.
    """
    p = subcommand(sub, "limit-cycle", "the predicted limit cycle at a rate",
                   "Predict the friction limit cycle of the undithered axis at a tracking "
                   "rate: the exact stick-slip orbit and the describing-function estimate.")
    rate_option(p)
    p.add_argument("--method", choices=("exact", "df", "both"), default="both",
                   help="prediction method (default both)")
    p.add_argument("--critical", action="store_true",
                   help="also find the critical rate below which stick-slip appears")
    max_memory_option(p)
    max_time_option(p)
    units_option(p)
    p.set_defaults(func=_cmd_limit_cycle)


def add_simulate(sub) -> None:
    """Add ``dither simulate`` (:func:`toolkit.cli.simulate.cmd_simulate`).

    Parameters
    ----------
    sub : argparse._SubParsersAction
        The subcommands of the ``dither`` parser.
    """
    p = subcommand(sub, "simulate", "one reference simulation, CSV or NPZ, PNG plot",
                   "Run the reference simulator (raw friction law, paper eq. 1-7) on the "
                   "model tracking at a constant rate, with or without dither; print window "
                   "statistics and write the run.")
    rate_option(p)
    p.add_argument("--amplitude", type=quantity("rate", minimum="nonnegative"),
                   default=0.0, metavar="AMP",
                   help="commanded dither amplitude, e.g. 0.18deg/s (default 0: none)")
    p.add_argument("--frequency", type=quantity("frequency"), default=30.0, metavar="F",
                   help="dither frequency, e.g. 30Hz (default)")
    p.add_argument("--waveform", choices=WAVEFORMS,
                   default="sine", help="dither waveform (default sine)")
    p.add_argument("--ramp", type=quantity("time", minimum="nonnegative"), default=0.0,
                   metavar="T", help="ramp-in time of the dither, e.g. 2s (default 0s)")
    p.add_argument("--seed", type=number(lo=0, integer=True), default=0,
                   help="seed of a gaussian dither, the rate-sensor noise and the wind "
                        "(default 0)")
    p.add_argument("--start", choices=("rest", "steady"), default="rest",
                   help="initial state: at rest on the commanded angle (default, as in "
                   "the paper) or in steady sliding")
    p.add_argument("--backlash", choices=("closed", "exact", "auto"), default="closed",
                   help="an axis file with [[drives]]: 'closed' (default) runs the lumped "
                   "drive, its meshes closed, and says whether they stay so; 'exact' "
                   "runs one motor per drive group, each mesh's play crossed exactly; "
                   "'auto' runs closed, and exact where the closed run opens a mesh")
    run_options(p)
    p.add_argument("--out", type=output_path((".csv", ".npz")), metavar="FILE",
                   help="write the run: .csv or .npz (t, every output, velocity, "
                   "friction, applied, stuck; SI); a file over 50 MB is announced, with "
                   "its size, before it is written")
    p.add_argument("--decimate", type=number(lo=1, integer=True), default=1, metavar="N",
                   help="write every N-th step of the run to --out (default 1: every "
                   "step); the statistics use every step")
    p.add_argument("--plot", type=output_path((".png",)), metavar="FILE.png",
                   help="draw the run to a PNG file")
    max_memory_option(p)
    max_time_option(p)
    units_option(p)
    p.set_defaults(func=_cmd_simulate)


def add_sweep(sub) -> None:
    """Add ``dither sweep`` (:func:`toolkit.cli.sweep.cmd_sweep`).

    Parameters
    ----------
    sub : argparse._SubParsersAction
        The subcommands of the ``dither`` parser.
    """
    p = subcommand(sub, "sweep", "grid or Monte Carlo study, CSV",
                   "Run the reference simulator over a grid of dither amplitude x frequency "
                   "x tracking rate x friction (mu, a, vc), or a seeded Monte Carlo "
                   "robustness study of one dither over friction uncertainty and tracking "
                   "rate. Lists: a,b,c<unit> or start:stop:count<unit>, e.g. --amplitude "
                   "0:0.3:7deg/s.")
    p.add_argument("--amplitude", type=values("rate", minimum="nonnegative"),
                   metavar="LIST", help="dither amplitudes, e.g. 0,0.1,0.18deg/s")
    p.add_argument("--frequency", type=values("frequency"), metavar="LIST",
                   help="dither frequencies, e.g. 20,30,40Hz")
    p.add_argument("--waveform", type=waveforms, metavar="LIST",
                   help="dither waveforms, e.g. sine,square (default sine; one with "
                   "--monte-carlo)")
    from toolkit.cli.sweep import SWEEP_AXES  # lazy: the runner's module, for its axes

    for name, dimension, lo, listed, _, example in SWEEP_AXES:
        p.add_argument(f"--{name}", type=values(dimension, lo=lo), metavar="LIST",
                       help=f"{listed}, e.g. {example}")
    p.add_argument("--monte-carlo", type=number(lo=1, integer=True), metavar="N",
                   help="Monte Carlo robustness of the dither --amplitude/--frequency "
                   "over N random friction and rate cases")
    for name, dimension, lo, _, one, _ in SWEEP_AXES:
        p.add_argument(f"--{name}-range", type=values(dimension, lo=lo), metavar="LO,HI",
                       help=f"Monte Carlo range of the {one} (default {{monte_carlo}})")
    p.add_argument("--seed", type=number(lo=0, integer=True), default=0,
                   help="seed of the Monte Carlo draw and of a gaussian dither; on an axis "
                   "with rate-sensor noise or wind, case i runs with the noise and wind of "
                   "seed SEED + i (default 0)")
    p.add_argument("--ramp", type=quantity("time", minimum="nonnegative"), default=0.0,
                   metavar="T", help="ramp-in time of the dither (default 0s)")
    run_options(p)
    p.add_argument("--workers", type=worker_count, default=2,
                   help="local worker processes (default 2; at most 4 per CPU)")
    p.add_argument("--scheduler", metavar="ADDRESS",
                   help="run on a dask.distributed scheduler, e.g. tcp://127.0.0.1:8786")
    p.add_argument("--cache", type=output_dir, metavar="DIR",
                   help="cache finished cases here; a rerun resumes without recomputing")
    p.add_argument("--no-progress", dest="progress", action="store_false",
                   help="no progress bar")
    p.add_argument("--max-cases", type=number(lo=1, integer=True), metavar="N",
                   help="largest number of simulation runs (default 100000); a larger "
                   "study is refused before it starts")
    max_memory_option(p)
    p.add_argument("--max-time", type=quantity("time"), metavar="T",
                   help="wall time the runs may take, e.g. 600s: the sweep measures a "
                   "run's cost first and refuses a longer study before it starts (the "
                   "estimate is shown when over 10 s)")
    p.add_argument("--out", type=output_path((".csv",)), metavar="FILE.csv",
                   help="write the table as CSV (SI units)")
    units_option(p)
    p.set_defaults(func=_cmd_sweep)


def add_calibrate(sub) -> None:
    """Add ``dither calibrate`` (:func:`toolkit.cli.axisfile.cmd_calibrate`).

    Parameters
    ----------
    sub : argparse._SubParsersAction
        The subcommands of the ``dither`` parser.
    """
    p = subcommand(sub, "calibrate", "fit an axis file's parameters to measurements",
                   "Fit the parameters named in a targets file (with bounds) to the "
                   "measured numbers it lists (peak-to-peak cross-elevation error at a "
                   "rate, stick-slip onset rate, breakaway torque, rate-loop bandwidth, "
                   "...), and write a new axis file on the --config file whose fitted "
                   "parameters are marked calibrated.")
    p.add_argument("--targets", type=config_path, required=True, metavar="TARGETS.toml",
                   help="the parameters to fit and the measured numbers")
    p.add_argument("--out", type=output_path((".toml",)), required=True,
                   metavar="FILE.toml", help="the calibrated axis file to write")
    p.add_argument("--force", action="store_true", help="overwrite an existing --out")
    p.add_argument("--verbose", action="store_true", help="print every model evaluated")
    units_option(p)
    p.set_defaults(func=_cmd_calibrate)


def add_identify(sub) -> None:
    """Add ``dither identify`` (:func:`toolkit.cli.identify.cmd_identify`).

    Parameters
    ----------
    sub : argparse._SubParsersAction
        The subcommands of the ``dither`` parser.
    """
    p = subcommand(sub, "identify", "identify the friction from the axis's own logs",
                   "Replay logs of the axis (CSV with a unit in every header, or Parquet: "
                   "t, rate_command and any of encoder_error, encoder_angle, "
                   "pinion_torque, motor_current) through the --config file's closed "
                   "loop, fit the friction's mu and a, and write an axis file on the "
                   "--config file with the identified values marked measured, the logs' "
                   "names and SHA-256 hashes and the 95 % intervals.")
    p.add_argument("--log", type=config_path, action="append", required=True,
                   metavar="LOG.csv", help="a log (repeat for more); .parquet for Parquet")
    p.add_argument("--out", type=output_path((".toml",)), required=True,
                   metavar="FILE.toml", help="the identified axis file to write")
    p.add_argument("--plot", type=output_path((".png",)), metavar="FILE.png",
                   help="measured against simulated traces as PNG")
    p.add_argument("--start", choices=("rest", "steady"), default="rest",
                   help="the axis at each log's first sample: at rest on the command "
                   "(default) or sliding steadily at the first commanded rate")
    p.add_argument("--torque-constant", type=number(lo=0.0), metavar="NM_PER_A",
                   help="N m of pinion torque per ampere, for a motor_current column")
    p.add_argument("--no-step-check", action="store_true",
                   help="skip the repeat of the fit at half the simulation step")
    p.add_argument("--law", choices=("karnopp", "stribeck", "lugre"), default="karnopp",
                   help="also fit the Stribeck or LuGre law's parameters from the Karnopp "
                   "fit (reported, and recorded in the written file's comments)")
    p.add_argument("--fit", metavar="NAMES",
                   help="also fit these servo parameters of the --config file, comma-"
                   "separated (rate_bandwidth, rate_integral, position_bandwidth, "
                   "position_integral), by replaying the logs, then the friction on the "
                   "fitted servo; written measured with their intervals")
    p.add_argument("--force", action="store_true", help="overwrite an existing --out")
    p.set_defaults(func=_cmd_identify)


def add_config(sub) -> None:
    """Add ``dither config check`` and ``dither config template``
    (:mod:`toolkit.cli.axisfile`).

    Parameters
    ----------
    sub : argparse._SubParsersAction
        The subcommands of the ``dither`` parser.
    """
    p = sub.add_parser("config", help="check an axis file or write a starter one",
                       description="Axis files: check one (the resolved parameters with "
                       "units, provenance and origin, and the linear loop's stability "
                       "and margins) or write an annotated starter file.")
    csub = p.add_subparsers(dest="action", metavar="ACTION", required=True)
    c = csub.add_parser("check", help="print the resolved parameters and the margins",
                        description="Read an axis file (and its base), print every "
                        "parameter with its unit, provenance and where it came from, "
                        "and the friction-free loop's stability and margins.")
    c.add_argument("--config", type=config_path, metavar="MODEL.toml",
                   help="the axis file to check")
    c.add_argument("file", type=config_path, metavar="FILE.toml", nargs="?",
                   help="the axis file, as before --config (deprecated: write --config "
                   "FILE.toml)")
    c.add_argument("--verbose", action="store_true",
                   help="also print what each parameter is and its source or reason")
    c.add_argument("--json", action="store_true", help="print machine-readable JSON")
    max_time_option(c)
    c.set_defaults(func=_cmd_config_check)
    t = csub.add_parser("template", help="write an annotated starter axis file",
                        description="Write a starter axis file on the built-in base: "
                        "every parameter listed, commented out, with its unit.")
    t.add_argument("--out", type=output_path((".toml",)), metavar="FILE.toml",
                   help="write here (default: print to the terminal)")
    t.add_argument("--force", action="store_true", help="overwrite an existing --out")
    t.add_argument("--kind", choices=("azimuth", "elevation"), default="azimuth",
                   help="the axis kind: azimuth (on the built-in GBT-like base, the default) "
                        "or elevation (on the built-in 100-m class elevation axis)")
    t.set_defaults(func=_cmd_config_template)


#: the subcommands of the toolkit's ``dither``, in the order of its help: name -> the
#: function that adds its parser (``add(sub)``)
COMMANDS: dict[str, Callable] = {
    "select": add_select, "limit-cycle": add_limit_cycle, "simulate": add_simulate,
    "sweep": add_sweep, "calibrate": add_calibrate, "identify": add_identify,
    "config": add_config,
}


class _Listed:
    """The subcommands action as a subcommand that is not run sees it: its parser is
    made with its name, help line and description (all the top-level help and a parse
    of another subcommand read), and its options are not added (argparse formats each
    option's metavar as it is added, which is most of the time a parser takes to build)."""

    def __init__(self, sub):
        self._sub = sub

    def add_parser(self, name, **kwargs):
        self._sub.add_parser(name, **kwargs)
        return _Unused()


class _Unused:
    """A parser whose options are not needed: every call is accepted and ignored."""

    def __getattr__(self, name):
        return lambda *args, **kwargs: _Unused()


def command_of(argv) -> str:
    """The subcommand a command line runs (its first word that is not an option), or
    ``""`` for none (``dither --help``).

    Parameters
    ----------
    argv : list of str
        The command line, without the program.

    Returns
    -------
    str
        The subcommand's name as written.
    """
    return next((a for a in argv if not a.startswith("-")), "")


@keywords
def build_parser(*, commands: Mapping[str, Callable] | None = None,
                 only: str | None = None) -> argparse.ArgumentParser:
    """The argument parser of ``dither``.

    Parameters
    ----------
    commands : mapping, optional
        The subcommands, name -> the function that adds its parser to the subcommands
        action (``add(sub)``), in the order of the help; default :data:`COMMANDS`.
    only : str, optional
        The subcommand whose options are added (``""``: none, for the top-level help);
        the others get their name, help line and description only. Default: every
        subcommand's options (:func:`command_of` gives the one a command line runs).

    Returns
    -------
    argparse.ArgumentParser
        The parser; a parsed command line's ``func`` runs its subcommand.

    See Also
    --------
    toolkit.cli.entry.main : the command line that uses it.
    """
    parser = Parser(prog="dither", description="Dither against dry-friction limit cycles "
                    "of wheel-and-track telescopes (Gawronski & Parvin 1997).")
    parser.add_argument("--version", action="version", version=f"dither-toolkit {__version__}")
    parser.add_argument("--traceback", action="store_true",
                        help="show the Python traceback of an internal failure")
    parser.add_argument("--verbose", action="store_true",
                        help="show warnings and the logs of dask.distributed on stderr")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", required=True)
    for name, add in (COMMANDS if commands is None else commands).items():
        add(sub if only is None or name == only else _Listed(sub))
    return parser


def check_ranges(args) -> None:
    """The checks of a parsed command line that tie options together.

    A Monte Carlo range is LO <= HI, the step is shorter than the run, the window lies
    in the run.

    Parameters
    ----------
    args : argparse.Namespace
        The parsed command line.

    Raises
    ------
    toolkit.errors.UsageError
        The first check that fails, naming its option.
    """
    from toolkit.cli.sweep import SWEEP_AXIS_NAMES  # lazy: the runner's module

    for name in (f"{axis}_range" for axis in SWEEP_AXIS_NAMES):
        rng = getattr(args, name, None)
        if rng is not None and (len(rng) != 2 or not rng[0] <= rng[1]):
            raise UsageError(f"dither {args.command}: error: --{name.replace('_', '-')}: "
                             f"give LO,HI with LO <= HI, got {rng}")
    dt, duration = getattr(args, "dt", None), getattr(args, "duration", None)
    if dt is not None and duration is not None and not dt < duration:
        raise UsageError(f"dither {args.command}: error: --dt: must be < --duration "
                         f"({duration:g} s), got {dt:g} s")
    window = getattr(args, "window", None)
    if window is not None:
        t0, t1 = window
        if not (t0 < t1 <= args.duration):
            raise UsageError(f"dither {args.command}: error: --window: need T0 < T1 <= "
                             f"--duration ({args.duration:g} s), got {t0:g} s {t1:g} s")
