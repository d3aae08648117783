"""``dither identify``: the friction of an axis (and with ``--fit`` its servo's gains or
bandwidths) identified from its own logs (CSV or Parquet), written as an axis file
whose identified parameters are marked measured.

The identification (scipy, the simulator) is imported when the command runs.
"""

from __future__ import annotations

import sys
import warnings
from pathlib import Path

from toolkit.cli import loading
from toolkit.cli.output import emit_json, one_line, save_figure, writing
from toolkit.errors import IdentificationWarning, ParameterError, UsageError

__all__ = ["cmd_identify"]


def cmd_identify(args) -> int:
    """Run ``dither identify``: read the logs, fit the friction, write the axis file.

    Parameters
    ----------
    args : argparse.Namespace
        The parsed command line (the options of ``dither identify --help``).

    Returns
    -------
    int
        The exit status, 0.

    See Also
    --------
    toolkit.identification.fit.identify : the fit.
    toolkit.identification.writer.write_identified : the file written.
    """
    # lazy: the identification (scipy, the simulator) only when the command runs
    from toolkit.identification.fit import identify
    from toolkit.identification.laws_fit import identify_law
    from toolkit.identification.logs import read_log
    from toolkit.identification.servo_fit import identify_servo, parse_servo_names
    from toolkit.identification.writer import write_identified

    loading.check_axis_out(args, command="identify", what="the identified axis")
    names = None
    if getattr(args, "fit", None) is not None:
        try:
            names = parse_servo_names(args.fit)
        except ParameterError as exc:
            raise UsageError(f"dither identify: error: --fit: {one_line(exc)}") from None
    logs = []
    for path in args.log:
        try:
            logs.append(read_log(path, torque_constant=args.torque_constant))
        except ParameterError as exc:
            raise UsageError(f"dither identify: error: --log {path}: {one_line(exc)}") from None
    model = loading.load_model(args)
    if not args.json:
        print(f"identifying the friction of {model.name} ({args.config or 'built-in'}) "
              f"from {', '.join(lg.name for lg in logs)}")
        sys.stdout.flush()
    with warnings.catch_warnings():  # said in the notes of the output
        warnings.simplefilter("ignore", IdentificationWarning)
        servo = None
        if names:  # the servo first (from the file's friction), then the friction on it
            servo = identify_servo(model, logs, parameters=names, start=args.start,
                                   step_check=not args.no_step_check)
            model = servo.fitted_model()
        result = identify(model, logs, start=args.start, step_check=not args.no_step_check)
        law = getattr(args, "law", "karnopp")
        other = None if law == "karnopp" else identify_law(model, logs, law=law,
                                                           start=args.start, karnopp=result)
    made = " ".join(f"--log {Path(p).name}" for p in args.log)
    extra = ("" if other is None else f" --law {law}") + (
        "" if servo is None else f" --fit {','.join(servo.parameters)}")
    write_identified(result, out=args.out, base=args.config,
                     command=f"dither identify {made}{extra}", law=other, servo=servo)
    if args.plot is not None:
        import matplotlib  # lazy: matplotlib only with --plot

        matplotlib.use("Agg")
        fig = (result if other is None else other).plot()
        with writing(args, "--plot", args.plot):
            save_figure(fig, args.plot)
    if args.json:
        data = _json(result, args)
        if other is not None:
            data["law"] = {"kind": other.kind, "values": other.values,
                           "intervals": other.intervals, "identified": other.identified,
                           "notes": list(other.notes),
                           "correlation": {f"{p}-{q}": c for (p, q), c
                                           in other.correlation.items()}}
        if servo is not None:
            data["servo"] = {"values": servo.values, "intervals": servo.intervals,
                             "errors": servo.errors, "identified": servo.identified,
                             "notes": list(servo.notes), "Tc": servo.Tc,
                             "correlation": {f"{p}-{q}": c for (p, q), c
                                             in servo.correlation.items()}}
        emit_json(data, {"values": "1", "intervals": "1",
                                        "errors": "1 (relative, of the value)",
                                        "Ts": "N m", "Tc": "N m", "residuals": "SI",
                                        "law": "SI (wheel coordinate: N m, rad/s, "
                                               "N m/rad, N m s/rad)",
                                        "servo": "Hz (values, intervals); errors 1 "
                                                 "(relative); Tc N m"})
        return 0
    for line in result.lines():
        print(line)
    for line in ([] if other is None else other.lines()):
        print(line)
    for line in ([] if servo is None else servo.lines()):
        print(line)
    print(f"wrote {args.out}")
    if args.plot is not None:
        print(f"wrote {args.plot}")
    return 0


def _json(result, args) -> dict:
    return {"name": result.model.name, "values": result.values,
            "intervals": result.intervals, "errors": result.errors,
            "identified": result.identified, "correlation": result.correlation,
            "Ts": result.Ts, "Tc": result.Tc, "notes": list(result.notes),
            "logs": [{"name": lg.name, "sha256": lg.sha256, "samples": int(lg.t.size),
                      "residuals": res} for lg, res in zip(result.logs, result.residuals,
                                                           strict=True)],
            "runs": result.runs, "dt": result.dt, "out": str(args.out),
            "plot": None if args.plot is None else str(args.plot)}
