"""``dither simulate``: one run of the reference simulator (the raw friction law, paper
eq. 1-7) tracking at a constant rate, with or without dither; its window statistics,
the run as CSV or NPZ and a PNG plot of it.

The simulator and matplotlib are imported when the command runs (matplotlib only with
``--plot``), so that ``dither --help`` stays fast.
"""

from __future__ import annotations

import dataclasses
import math
import warnings

from toolkit.cli import loading
from toolkit.cli.output import (
    angle_unit,
    atomic_save_csv,
    atomic_save_npz,
    axis_terms,
    emit_json,
    error,
    fmt,
    output_bytes,
    save_figure,
    size_text,
    writing,
)
from toolkit.core.units import MDEG, UNITS, counted
from toolkit.errors import StepWarning, UsageError

__all__ = ["cmd_simulate", "plot_run", "LARGE_OUTPUT", "SMALL_OUTPUT"]

#: a ``--out`` file larger than this (bytes) is announced on stderr before it is written,
#: with the ``--decimate`` that would bring it to :data:`SMALL_OUTPUT` (a 40 s run at the
#: 0.1 ms step of a 25 Hz dither is 400 000 rows, about 280 MB of CSV)
LARGE_OUTPUT = 50e6
#: the size the suggested ``--decimate`` aims at, bytes
SMALL_OUTPUT = 20e6


def cmd_simulate(args) -> int:
    """Run ``dither simulate``: one reference simulation, its statistics and files.

    Parameters
    ----------
    args : argparse.Namespace
        The parsed command line (the options of ``dither simulate --help``).

    Returns
    -------
    int
        The exit status, 0.

    See Also
    --------
    toolkit.models.telescope.TelescopeModel.track : the run.
    plot_run : the figure of ``--plot``.
    """
    import numpy as np  # lazy: not for the help of the command line

    # lazy: the sweep module's statistics only when the command runs
    from toolkit.studies.sweeps import window_statistics

    if getattr(args, "decimate", 1) > 1 and args.out is None:
        raise UsageError("dither simulate: error: --decimate: thins the file of --out; "
                         "give --out FILE.csv (or .npz) too")
    # its steps before the model is built: --dt, else the 1 ms of a run without dither
    loading.check_model_time(args, "simulate", "the simulation",
                             steps=args.duration / (args.dt or 1e-3))
    model = loading.load_model(args)
    dither = _dither(args)
    dt, how, need, note = _step(model, dither, args)
    with warnings.catch_warnings():  # said once, as the note below
        warnings.simplefilter("ignore", StepWarning)
        res, budget, gaps, auto_note = _run(model, dither, args, dt)
    names = list(res.outputs)
    columns = {"t": np.asarray(res.t)}
    for name in names:
        columns[name] = np.asarray(res[name])
    for extra in ("velocity", "friction", "applied", "stuck"):
        if extra not in columns:
            columns[extra] = np.asarray(getattr(res, extra))
    columns["dt"] = np.full(len(columns["t"]), float(res.dt))  # the step, in every row
    samples_run = int(len(columns["t"]))
    every = getattr(args, "decimate", 1) or 1
    if every > 1:  # the file only: the statistics below use every step
        columns = {k: v[::every] for k, v in columns.items()}
    out_bytes = _write(res, model, args, dither, columns)
    t0, t1 = args.window
    summary = {
        "rate": args.rate, "amplitude": args.amplitude, "frequency": args.frequency,
        "waveform": args.waveform, "duration": args.duration, "dt": float(res.dt),
        "dt_rule": how, "dt_needed": need, "dt_note": note,
        "window": [t0, t1],
        **window_statistics(res, t0=t0, t1=t1),
        "start": args.start,
        "samples": int(len(columns["t"])), "samples_run": samples_run, "decimate": every,
        "out": None if args.out is None else str(args.out), "out_bytes": out_bytes,
        "plot": None if args.plot is None else str(args.plot),
    }
    contacts = None if gaps is not None else _contacts(model, res)
    if args.json:
        emit_json({**summary, **_json_extra(budget, contacts, gaps)},
                  {"rms_simulated": "rad", "max_simulated": "rad", "rms_predicted": "rad",
                   **({} if contacts is None else {"static": "N m", "margin": "1",
                                                    "first_open": "s", "last_open": "s"}),
                   **({} if gaps is None else GAP_UNITS)})
        return 0
    _print_run(summary, res, args, dither, how, note, kind=getattr(model, "kind", "azimuth"))
    _print_drives(contacts, gaps, args, dither)
    if auto_note:
        print(auto_note)
    if budget is not None and any(p.included for k, p in budget.parts.items()
                                  if k != "friction"):
        # a run of the friction alone is its own budget: the statistics above say it all
        print(budget.table(unit=angle_unit(args)))
    return 0


#: the units of the ``drive_gaps`` records of ``--backlash exact --json``
GAP_UNITS = {"static": "N m", "first_open": "s", "last_open": "s", "open_time": "s",
             "margin": "1", "peak_motor_torque": "N m", "torque_limit": "N m",
             "limit_time": "s"}


def _gap_run(model, dither, args, dt):
    """The run of ``--backlash exact``: every mesh's play treated exactly
    (:func:`toolkit.analysis.gap_run.track_gaps`)."""
    from toolkit.analysis.gap_run import track_gaps  # lazy: with --backlash exact only

    if getattr(model, "drive_arrangement", None) is None:
        raise UsageError("dither simulate: error: --backlash exact: the axis has one lumped "
                         "drive (no [[drives]] in its file): it has no meshes to open")
    return track_gaps(model, args.rate, dither=dither, duration=args.duration, dt=dt,
                      start=args.start, max_memory=args.max_memory)


def _run(model, dither, args, dt):
    """The run of ``--backlash``: the trace, the error budget (None for a run with the
    meshes' play), the :class:`~toolkit.analysis.gap_run.GapRun` (None for the closed
    run) and, for ``auto`` where the play cannot be simulated, a note saying so."""
    backlash = getattr(args, "backlash", "closed")
    if backlash == "exact":
        gaps = _gap_run(model, dither, args, dt)
        return gaps.result, None, gaps, None
    res = model.track(args.rate, dither=dither, duration=args.duration, dt=dt,
                      start=args.start, max_memory=args.max_memory, seed=args.seed)
    if backlash == "auto" and _opens(model, res):  # the run with the gaps instead
        from toolkit.errors import ParameterError

        try:
            gaps = _gap_run(model, dither, args, dt)
        except ParameterError as exc:  # an axis the play is not simulated on
            note = (f"--backlash auto: the meshes' play is not simulated on this axis "
                    f"({exc}); the closed run is shown")
            return res, _budget(model, dither, args, dt), None, note
        return gaps.result, None, gaps, None
    return res, _budget(model, dither, args, dt), None, None


def _opens(model, res) -> bool:
    """Whether the closed run of an axis file with drives opens a checked mesh."""
    contacts = _contacts(model, res)
    return contacts is not None and any(c.checked and not c.closed for c in contacts)


def _json_extra(budget, contacts, gaps) -> dict:
    """The error budget (None with ``--backlash exact``: its runs are the lumped model's)
    and the drives' records of ``--json``."""
    out = {"backlash": "closed" if gaps is None else "exact",
           "error_budget": None if budget is None else budget.as_dict(),
           "error_budget_output": None if budget is None else budget.output}
    if gaps is None:
        del out["backlash"]  # the closed run's JSON as it was
    if contacts is not None:
        out["drive_contacts"] = [dataclasses.asdict(c) for c in contacts]
    if gaps is not None:
        out["drive_gaps"] = [{k: (None if isinstance(v, float) and not math.isfinite(v)
                                  else v) for k, v in dataclasses.asdict(g).items()}
                             for g in gaps.groups]
        out["contact_switches"] = len(gaps.switches)
    return out


def _print_drives(contacts, gaps, args, dither) -> None:
    """The drives' lines of the text output (none for a lumped drive)."""
    if gaps is not None:
        why = ("--backlash auto: the closed run opened a mesh, so the run above is the one "
               "with" if getattr(args, "backlash", "exact") == "auto" else
               "--backlash exact:")
        print(f"drives ({why} every mesh's play simulated, its contact switches "
              f"located; {len(gaps.switches)} switches):")
        for g in gaps.groups:
            print(f"  {g.text()}")
        print("error budget: not computed for the run with the meshes' play (its runs "
              "are the lumped drive's)")
        return
    if contacts is None:
        return
    print("drives (the model's meshes are closed; the run says whether they stay so):")
    for c in contacts:
        print(f"  {c.text()}")
    opened = any(c.checked and not c.closed for c in contacts)
    if dither is not None and not args.ramp > 0 and opened:
        print("  the dither is switched on abruptly (--ramp 0 s): its start-up transient "
              "can open a mesh that the steady dither keeps closed; a ramp (e.g. "
              "--ramp 1s) avoids it")
    if opened:
        print("  --backlash exact (or auto) runs the axis with every mesh's play (the "
              "motion after an opening)")


def _contacts(model, res):
    """The meshes of an axis file's drives over the run (None: one lumped drive)."""
    if getattr(model, "drive_arrangement", None) is None:
        return None
    from toolkit.models.contacts import simulated_contacts  # lazy: files with drives only

    return simulated_contacts(model, t=res.t, pinion_torque=res["pinion_torque"])


def _budget(model, dither, args, dt):
    """The error budget of the run (:func:`toolkit.models.budget.error_budget`)."""
    # lazy: the budget's runs only when the command runs
    from toolkit.models.budget import error_budget

    return error_budget(model, rate=args.rate, dither=dither, duration=args.duration, dt=dt,
                        window=tuple(args.window), seed=args.seed, start=args.start,
                        output=getattr(model, "error_output", "cross_elevation_error"))


def _dither(args):
    """The dither of ``--amplitude``/``--frequency``/``--waveform`` (None: no dither)."""
    if not args.amplitude > 0.0:
        return None
    # lazy: the dither class only when a dither is asked for
    from toolkit.friction.dither import Dither

    return Dither(args.amplitude, args.frequency, waveform=args.waveform, ramp=args.ramp,
                  seed=args.seed)


def _step(model, dither, args):
    """The step of the run, how it was chosen, the step the dither needs, and a note
    when ``--dt`` is too long to resolve the dither."""
    # lazy: the step rules (the simulator) only when the command runs
    from toolkit.simulation.steps import resolving_step

    inputs = {"rate": args.rate} if dither is None else {"rate": args.rate, "dither": dither}
    need, rule = resolving_step(model.plant, model.friction, inputs=inputs)
    note = None
    if args.dt is None:
        dt, how = need, f"chosen to resolve the dither: {rule}" if dither else rule
        if model.controller == "sampled":  # a whole fraction of the sample period
            # lazy: the servo module only for a sampled controller
            from toolkit.models.servo_track import servo_step

            dt = servo_step(model, inputs=inputs, dt=None)[0]
            how += f"; {1.0 / model.sample_rate / dt:.0f} steps per controller sample"
    else:
        dt, how = args.dt, "given by --dt"
        if dither is not None and args.dt > need * (1.0 + 1e-9):
            note = (f"note: --dt {fmt(args.dt, 'ms')} cannot resolve the dither; it needs "
                    f"--dt {need * 1e3:.4g}ms or less ({rule}); leave --dt out to use it")
    return dt, how, need, note


def _write(res, model, args, dither, columns: dict) -> int | None:
    """The files of ``--out`` and ``--plot``; returns the size of ``--out`` (bytes,
    estimated before writing, None without ``--out``), announced first when large."""
    size = None
    if args.out is not None:
        size = output_bytes(args.out, columns)
        if size > LARGE_OUTPUT:
            _announce(args, columns, size)
        with writing(args, "--out", args.out):
            if args.out.suffix.lower() == ".npz":
                atomic_save_npz(args.out, columns)
            else:
                atomic_save_csv(args.out, columns)
    if args.plot is not None:
        # lazy: matplotlib only with --plot
        import matplotlib

        matplotlib.use("Agg")
        fig = plot_run(res, model, args, dither)
        with writing(args, "--plot", args.plot):
            save_figure(fig, args.plot)
    return size


def _announce(args, columns: dict, size: int) -> None:
    """One line on stderr before a large ``--out`` is written: its size and the
    ``--decimate`` (a power of ten) that would make it small."""
    rows = len(columns["t"])
    every = getattr(args, "decimate", 1) or 1
    k = 10 ** math.ceil(math.log10(size / SMALL_OUTPUT))
    hint = (f"; --decimate {every * k} writes every {_ordinal(every * k)} step of the run "
            f"(about {size_text(size / k)}), the statistics still use every step")
    error(f"dither simulate: note: writing {args.out}: {rows} rows x {len(columns)} "
          f"columns, about {size_text(size)}" + (hint if rows // k >= 2 else ""))


def _ordinal(n: int) -> str:
    """``2nd``, ``3rd``, ``10th``, ``21st``, ``112th``."""
    suffix = "th" if n % 100 in (11, 12, 13) else {1: "st", 2: "nd", 3: "rd"}.get(n % 10, "th")
    return f"{n}{suffix}"


def _dither_text(args, dither) -> str:
    return ("no dither" if dither is None else
            f"{args.waveform} dither {fmt(args.amplitude, 'deg/s')} at {args.frequency:g} Hz")


def _print_run(summary: dict, res, args, dither, how: str, note: str | None, *,
               kind: str = "azimuth") -> None:
    """The text of ``dither simulate``."""
    t0, t1 = args.window
    print(f"tracking at {fmt(args.rate, 'mdeg/s')}, {_dither_text(args, dither)}, "
          f"{args.duration:g} s at dt = {res.dt * 1e3:.4g} ms ({how})")
    if note:
        print(note)
    print(f"window {t0:g}-{t1:g} s:")
    ang = angle_unit(args)
    if kind == "elevation":  # the axis's error output first, its p-p
        print(f"  max |elevation error|        {fmt(summary['max_el'], ang)}")
        print(f"  p-p elevation error          {fmt(summary['pp_el'], ang)}")
        print(f"  max |cross-elevation error|  {fmt(summary['max_xel'], ang)}")
    else:
        print(f"  max |elevation error|        {fmt(summary['max_el'], ang)}")
        print(f"  max |cross-elevation error|  {fmt(summary['max_xel'], ang)}")
        print(f"  p-p cross-elevation error    {fmt(summary['pp_xel'], ang)}")
    print(f"  stuck fraction               {summary['stuck_fraction']:.3f} (of the steps)")
    print(f"  longest stuck stretch        {1e3 * summary['max_stuck_time']:.4g} ms")
    if args.out is not None:
        every = summary["decimate"]
        kept = (f"every {_ordinal(every)} step of {summary['samples_run']}, " if every > 1
                else "")
        print(f"wrote {args.out} ({counted(summary['samples'], 'sample')}, {kept}"
              f"{size_text(summary['out_bytes'])})")
    if args.plot is not None:
        print(f"wrote {args.plot}")


def plot_run(res, model, args, dither):
    """The figure of ``dither simulate --plot``.

    Pointing errors (in ``--units``), wheel rate and friction torque against time, titled
    with the axis and the run.

    Parameters
    ----------
    res : toolkit.simulation.simulator.SimResult
        The run.
    model : toolkit.models.telescope.TelescopeModel
        The model it ran on (its name titles the figure).
    args : argparse.Namespace
        The parsed command line (rate, dither and ``--units``).
    dither : toolkit.friction.dither.Dither or None
        The dither of the run.

    Returns
    -------
    matplotlib.figure.Figure
        The figure.
    """
    import numpy as np  # lazy: not for the help of the command line

    # lazy: matplotlib only with --plot
    from matplotlib.figure import Figure

    ang = angle_unit(args)
    af = UNITS[ang][1]
    fig = Figure(figsize=(8, 7.5), layout="constrained")
    axes = fig.subplots(3, 1, sharex=True)
    t = np.asarray(res.t)
    ax = axes[0]
    ax.plot(t, np.asarray(res["cross_elevation_error"]) / af, label="cross-elevation")
    ax.plot(t, np.asarray(res["elevation_error"]) / af, label="elevation")
    ax.set_ylabel(f"pointing error [{ang}]")
    ax.legend(loc="upper right")
    axes[1].plot(t, np.asarray(res.velocity) / MDEG, color="C2")
    terms = axis_terms(getattr(model, "kind", "azimuth"))
    axes[1].set_ylabel(f"{terms['rate']} [mdeg/s]")
    axes[2].plot(t, np.asarray(res.friction) / 1e3, color="C3")
    axes[2].set_ylabel(f"friction torque,\n{terms['friction']} [kN m]")
    axes[2].set_xlabel("time [s]")
    for a in axes:
        a.grid(True, alpha=0.3)
    # two lines, the axis then the run, each shrunk to the figure's width if need be
    # (a long axis name or dither text no longer runs off both edges)
    title = fig.suptitle(f"{model.name}\ntracking at {fmt(args.rate, 'mdeg/s')}, "
                         f"{_dither_text(args, dither)}, step {res.dt * 1e3:.4g} ms")
    _fit_width(fig, title)
    return fig


def _fit_width(fig, text, *, margin: float = 0.96) -> None:
    """Shrink the font of ``text`` until it spans at most ``margin`` of the figure's
    width (drawn at the PNG's resolution)."""
    # lazy: matplotlib only with --plot
    from matplotlib.backends.backend_agg import FigureCanvasAgg

    renderer = FigureCanvasAgg(fig).get_renderer()
    width = fig.bbox.width * margin
    for _ in range(20):
        if text.get_window_extent(renderer).width <= width or text.get_fontsize() <= 6:
            return
        text.set_fontsize(text.get_fontsize() * 0.92)
