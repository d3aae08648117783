"""``dither sweep``: the reference simulator over a grid of dither, tracking rate and
friction, or a seeded Monte Carlo robustness study of one dither; a table of window
statistics, printed and written as CSV.

The sweep module (numpy, the simulator, the process pool) and dask.distributed are
imported when the command runs, so that ``dither --help`` stays fast.
"""

from __future__ import annotations

from toolkit.cli import loading
from toolkit.cli.output import (
    VERBOSE,
    angle_unit,
    emit_json,
    one_line,
    progress,
    quiet_logs,
    step_notes,
    writing,
)
from toolkit.core.units import MDEG, UNITS, counted
from toolkit.errors import NoWorkerError, UsageError

__all__ = ["SWEEP_AXES", "SWEEP_AXIS_NAMES", "sweep_grid", "cmd_sweep", "print_table",
           "dask_client"]

#: the tracking-rate and friction axes of ``dither sweep``, each a grid list (``--mu``) and
#: a Monte Carlo range (``--mu-range``): name, dimension (None: a plain number), lower
#: bound of a plain number, what a list holds, what one value is, an example list
SWEEP_AXES = (
    ("rate", "rate", None, "tracking rates", "tracking rate", "0.1,0.3mdeg/s"),
    ("mu", None, 0.0, "friction coefficients", "friction coefficient mu", "0.0012:0.002:3"),
    ("a", None, 1.0, "stiction ratios Ts/Tc", "stiction ratio Ts/Tc", "1.2,1.3"),
    ("vc", "rate", None, "wheel-rate thresholds", "wheel-rate threshold vc", "0.67mdeg/s"),
)
#: their names
SWEEP_AXIS_NAMES = tuple(axis[0] for axis in SWEEP_AXES)


def sweep_grid(args) -> dict | None:
    """The grid of ``dither sweep``, checked before any model is loaded.

    Parameters
    ----------
    args : argparse.Namespace
        The parsed command line.

    Returns
    -------
    dict or None
        Axis name -> values (:func:`toolkit.studies.sweeps.sweep`); None for a Monte
        Carlo study (``--monte-carlo``).

    Raises
    ------
    toolkit.errors.UsageError
        Grid and Monte Carlo options mixed, or no axis given.
    """
    if args.monte_carlo is not None:
        for axis in SWEEP_AXIS_NAMES:
            if getattr(args, axis) is not None:
                raise UsageError(f"dither sweep: error: --{axis} is a grid axis; with "
                                 f"--monte-carlo use --{axis}-range LO,HI")
        if args.amplitude is None or len(args.amplitude) != 1 or args.amplitude[0] <= 0:
            raise UsageError("dither sweep: error: --monte-carlo needs one --amplitude > 0 "
                             "(the dither under test)")
        if args.frequency is not None and len(args.frequency) != 1:
            raise UsageError("dither sweep: error: --monte-carlo takes one --frequency")
        if args.waveform is not None and len(args.waveform) != 1:
            raise UsageError("dither sweep: error: --monte-carlo takes one --waveform")
        return None
    for axis in SWEEP_AXIS_NAMES:
        if getattr(args, f"{axis}_range") is not None:
            raise UsageError(f"dither sweep: error: --{axis}-range needs --monte-carlo N")
    grid = {}
    for axis in ("amplitude", "frequency", *SWEEP_AXIS_NAMES):
        value = getattr(args, axis)
        if value is not None:
            grid[axis] = value
    if not grid:
        raise UsageError("dither sweep: error: give at least one axis to sweep "
                         "(--amplitude, --frequency, --rate, --mu, --a or --vc), "
                         "or --monte-carlo N")
    if args.waveform is not None:
        grid["waveform"] = args.waveform
    return grid


def cmd_sweep(args) -> int:
    """Run ``dither sweep``: a grid study or (``--monte-carlo``) a robustness study.

    Parameters
    ----------
    args : argparse.Namespace
        The parsed command line (the options of ``dither sweep --help``).

    Returns
    -------
    int
        The exit status, 0.

    See Also
    --------
    toolkit.studies.sweeps.sweep : the grid study.
    toolkit.studies.sweeps.robustness : the Monte Carlo study.
    """
    # lazy: the sweep module (numpy, the simulator, the pool) only when the command runs
    from toolkit.studies import sweeps as sw

    grid = sweep_grid(args)
    executor = None
    if args.scheduler is not None:
        executor = dask_client(args.scheduler)
    try:
        model = loading.load_model(args)
        if grid is None:
            return _monte_carlo(args, model, executor)
        with step_notes() as notes:
            table = sw.sweep(model, grid=grid, executor=executor, cache_dir=args.cache,
                             progress=progress(args), duration=args.duration,
                             dt=args.dt, window=tuple(args.window), ramp=args.ramp,
                             workers=args.workers, max_cases=args.max_cases,
                             max_memory=args.max_memory, max_time=args.max_time)
    finally:
        if executor is not None:
            executor.close()
    if args.out is not None:
        with writing(args, "--out", args.out):
            table.to_csv(args.out)
    if args.json:
        emit_json({"cases": len(table), "columns": list(table.columns), "units": table.units,
                   "rows": table.rows, "out": None if args.out is None else str(args.out),
                   "dt_notes": notes})
        return 0
    for line in notes:
        print(line)
    print_table(table, angle=angle_unit(args))
    if args.out is not None:
        print(f"wrote {args.out} ({counted(len(table), 'case')})")
    return 0


def print_table(table, limit: int = 40, angle: str = "mdeg") -> None:
    """Print a sweep's table: one row a case, in the units of the command line.

    Parameters
    ----------
    table : toolkit.studies.sweeps.Table
        The sweep's table.
    limit : int
        The most rows printed; the count of the others follows.
    angle : str
        The unit of the pointing errors.
    """
    heads = ["amplitude", "frequency", "rate", "mu", "a", "vc", "dt", "max_el", "max_xel",
             "pp_xel", "stuck", "max_stuck"]
    units = ["deg/s", "Hz", "mdeg/s", "1", "1", "mdeg/s", "ms", angle, angle, angle,
             "fraction", "ms"]
    af = UNITS[angle][1]
    print("  ".join(f"{h:>10}" for h in heads))
    print("  ".join(f"{u:>10}" for u in units))
    shown = table.rows if len(table) <= limit else table.rows[:limit]
    for row in shown:
        cells = [row["amplitude"] / UNITS["deg/s"][1], row["frequency"], row["rate"] / MDEG,
                 row["mu"], row["a"], row["vc"] / MDEG, 1e3 * row["dt"], row["max_el"] / af,
                 row["max_xel"] / af, row["pp_xel"] / af, row["stuck_fraction"],
                 1e3 * row["max_stuck_time"]]
        print("  ".join("         -" if c is None else f"{c:>10.4g}" for c in cells))
    if len(shown) < len(table):
        print(f"... {counted(len(table) - len(shown), 'more case')} (all of them with --out "
              f"FILE.csv)")


def _monte_carlo(args, model, executor) -> int:
    """The Monte Carlo robustness study of ``dither sweep --monte-carlo N``."""
    # lazy: the sweep module only when the command runs
    from toolkit.friction.dither import Dither
    from toolkit.studies import sweeps as sw

    amp = args.amplitude[0]
    freq = args.frequency[0] if args.frequency else 30.0

    dither = Dither(amp, freq, waveform=(args.waveform or ["sine"])[0], ramp=args.ramp,
                    seed=args.seed)
    kw = {}
    for axis in SWEEP_AXIS_NAMES:
        rng = getattr(args, f"{axis}_range")
        if rng is not None:
            kw[f"{axis}_range"] = tuple(rng)
    with step_notes() as notes:
        result = sw.robustness(model, design_or_dither=dither, n=args.monte_carlo,
                               seed=args.seed, executor=executor, cache_dir=args.cache,
                               progress=progress(args),
                               duration=args.duration, dt=args.dt, window=tuple(args.window),
                               workers=args.workers, max_cases=args.max_cases,
                               max_memory=args.max_memory, max_time=args.max_time, **kw)
    if args.out is not None:
        with writing(args, "--out", args.out):
            result.table.to_csv(args.out)
    summary = result.summary()
    if args.json:
        summary["out"] = None if args.out is None else str(args.out)
        summary["dt_notes"] = notes
        emit_json(summary, result.table.units)  # the worst case is a row of the table
        return 0
    for line in notes:
        print(line)
    print(result.describe(angle_unit=angle_unit(args)))
    if args.out is not None:
        print(f"wrote {args.out} ({counted(len(result.table), 'case')})")
    return 0


def dask_client(address: str):
    """A dask.distributed client of the scheduler at ``address`` (``--scheduler``).

    Parameters
    ----------
    address : str
        The scheduler's address, e.g. ``tcp://127.0.0.1:8786``.

    Returns
    -------
    dask.distributed.Client
        The client (the caller closes it).

    Raises
    ------
    toolkit.errors.UsageError
        dask.distributed not installed, or no scheduler at the address.
    """
    try:
        # lazy: dask.distributed (an optional dependency) only with --scheduler
        from dask.distributed import Client

        if not VERBOSE[0]:
            quiet_logs()  # again: importing distributed set its loggers' own levels
    except ImportError:
        raise UsageError("dither sweep: error: --scheduler: dask.distributed is not installed "
                         "(pip install 'dither-toolkit[dask]')") from None
    from toolkit.studies.executors import probe_dask_scheduler

    try:
        probe_dask_scheduler(address, timeout=5.0)
        return Client(address, timeout=10)
    except NoWorkerError as exc:
        raise UsageError(f"dither sweep: error: --scheduler: {exc}") from None
    except (OSError, TimeoutError, ValueError) as exc:
        raise UsageError(f"dither sweep: error: --scheduler: cannot connect to {address!r}: "
                         f"{one_line(exc)}") from None
