"""``dither calibrate`` and ``dither config``: axis files. Fit named parameters of one to
measured numbers and write the calibrated file; check one (the resolved parameters and the
linear loop's margins); write an annotated starter one.

The calibration, the model and the axis-file modules are imported when a command runs,
so that ``dither --help`` stays fast.
"""

from __future__ import annotations

import math
import sys
from pathlib import Path

from toolkit.cli import loading
from toolkit.cli.output import angle_unit, emit_json, one_line
from toolkit.core.files import atomic_write
from toolkit.core.units import counted
from toolkit.errors import ParameterError, UsageError

__all__ = ["cmd_calibrate", "cmd_config_check", "cmd_config_template"]


def _check_out(args) -> None:
    """Refuse a ``--out`` of ``dither calibrate`` that would overwrite a model file."""
    # lazy: the model package only when the command runs
    from toolkit.models.schema import GBT_TOML

    out = args.out
    if out.resolve() == GBT_TOML.resolve():
        raise UsageError("dither calibrate: error: --out: the built-in model file is never "
                         "written; choose another file")
    loading.check_axis_out(args, command="calibrate", what="the calibration")


def cmd_calibrate(args) -> int:
    """Run ``dither calibrate``: fit an axis file's parameters to measured numbers.

    Parameters
    ----------
    args : argparse.Namespace
        The parsed command line (the options of ``dither calibrate --help``).

    Returns
    -------
    int
        The exit status, 0 (also when some targets are not met: the output says which).

    See Also
    --------
    toolkit.calibration.fitting.fit : the fit.
    cmd_config_check : the check of the file written.
    """
    # lazy: the calibration (scipy.optimize) only when the command runs
    from toolkit.calibration import fitting as cal

    _check_out(args)
    out = args.out
    try:
        free, targets, settings, name = cal.read_targets(args.targets)
    except ParameterError as exc:
        raise UsageError(f"dither calibrate: error: --targets {args.targets}: "
                         f"{one_line(exc)}") from None
    model = loading.load_model(args)
    if not args.json:
        print(f"calibrating {model.name} ({args.config or 'built-in'}): "
              f"{counted(len(free), 'parameter')}, {counted(len(targets), 'target')}")
        sys.stdout.flush()
    try:
        result = cal.fit(model, free=free, targets=targets, settings=settings,
                         verbose=args.verbose)
    except ParameterError as exc:
        raise UsageError(f"dither calibrate: error: --targets {args.targets}: "
                         f"{one_line(exc)}") from None
    source = f"dither calibrate --targets {Path(args.targets).name}"
    cal.write_calibrated(result, out=out, base=args.config, name=name, source=source)
    if args.json:
        emit_json({"name": result.model.name, "values": result.values,
                   "targets": [{"target": t.describe(), "quantity": t.quantity,
                                "unit": cal.QUANTITIES[t.quantity][0], "value": t.value,
                                "before": b, "after": a, "met": t.met(a)}
                               for t, b, a in zip(result.targets, result.before,
                                                  result.after, strict=True)],
                   "met": result.met, "evaluations": result.evaluations,
                   "out": str(out)})
        return 0
    _print_fit(result, model, args)
    return 0


def _print_fit(result, model, args) -> None:
    """The text of ``dither calibrate`` after the fit."""
    # lazy: the model and axis-file modules only when the command runs
    from toolkit.models.axisfile import format_value
    from toolkit.models.schema import SCHEMA

    print(f"fitted ({counted(result.evaluations, 'model')} evaluated):")
    for k, v in result.values.items():
        unit = SCHEMA[k][0]
        print(f"  {k:<26} {format_value(model.params[k].value, unit)} -> "
              f"{format_value(v, unit)}")
    print("targets:")
    for line in result.lines(angle_unit=angle_unit(args)):
        print(f"  {line}")
    if not result.met:
        print("  some targets are not met: widen the bounds, free another parameter, or "
              "check the measurement")
    print(f"wrote {args.out} (check it with: dither config check --config {args.out})")


def cmd_config_check(args) -> int:
    """Run ``dither config check --config FILE``: the resolved parameters and the margins.

    The file may also be given as the one positional argument, as before ``--config``
    (deprecated: a note on stderr says so).

    Parameters
    ----------
    args : argparse.Namespace
        The parsed command line (``--config``, ``file``, ``--verbose``, ``--json``).

    Returns
    -------
    int
        The exit status, 0 (a malformed file is bad input: status 2).

    See Also
    --------
    toolkit.models.telescope.from_toml : the reading of the file.
    cmd_config_template : a starter file.
    """
    if args.file is not None and args.config is not None:
        raise UsageError(f"dither config check: error: the axis file given twice "
                         f"(--config {args.config} and {args.file}); give --config FILE only")
    if args.file is None and args.config is None:
        raise UsageError("dither config check: error: the following arguments are "
                         "required: --config MODEL.toml")
    positional = args.file is not None
    if positional:
        args.config, args.positional = args.file, True
    args.file = args.config
    loading.check_model_time(args, "config check", "the margins")
    model = loading.load_model(args)
    if positional:  # after the model: a malformed file's error stays one line
        print(f"dither config check: note: the file as a positional argument is "
              f"deprecated; write: dither config check --config {args.file}",
              file=sys.stderr)
    from toolkit.models.ranges import friction_ranges  # lazy, as the model

    rows = model.parameter_rows(servo=True)
    m = model.margins()
    tc, ts = model.pinion_friction
    if args.json:
        emit_json({
            "name": model.name, "file": str(args.file), "parameters": [
                {**{k: r[k] for k in ("name", "value", "unit", "coordinate", "provenance",
                                      "note")},
                 "origin": model.all_params[r["name"]].origin,
                 "given": model.all_params[r["name"]].given,
                 **({"min": model.all_params[r["name"]].low,
                     "max": model.all_params[r["name"]].high}
                    if model.all_params[r["name"]].ranged else {})} for r in rows],
            "friction_ranges": {k: list(v) for k, v in friction_ranges(model).items()},
            "kind": getattr(model, "kind", "azimuth"),
            "wheel_ratio": model.wheel_ratio, "coulomb_torque_total": model.friction.Tc,
            "stiction_torque_total": model.friction.Ts, "coulomb_torque_per_drive": tc,
            "stiction_torque_per_drive": ts, "controller": model.controller,
            "delay_samples": model.delay_samples, "margins": m,
            **_drives_json(model),
            **({"pinion_ratio": model.pinion_ratio, "gravity_bias_per_drive":
                model.gravity_bias, "gravity_stiffness": model.gravity_stiffness}
               if getattr(model, "kind", "azimuth") == "elevation" else {})},
            {"value": "the unit of each row", "pinion_ratio": "1",
             "gravity_bias_per_drive": "N m", "gravity_stiffness": "N m/rad",
             "margins.*_gain_margin": "1",  # as before
             "margins.*_phase_margin": "deg", "margins.*_crossover": "Hz",
             "margins.poles": "rad/s", "margins.unstable_poles": "rad/s",
             "margins.min_damping": "1", "delay_samples": "1 (controller samples)",
             **({"drives.groups.gear_stiffness": "N m/rad", "drives.groups.backlash": "rad",
                 "drives.groups.bias": "N m", "drives.groups.torque_limit": "N m",
                 "drives.rate": "rad/s", "drives.amplitude_cap": "rad/s",
                 "drives.dither.amplitude": "rad/s",
                 "drives.dither.frequency": "Hz", "drives.margins.*_margin": "1",
                 "drives.margins.amplitude_limit_*": "rad/s"}
                if model.drive_arrangement is not None else {})})
        return 0
    _print_parameters(model, rows, args)
    print()
    if getattr(model, "kind", "azimuth") == "elevation":
        _print_elevation(model, tc, ts)
        _print_margins(m)
        _print_drives(model)
        return 0
    print(f"derived: wheel ratio {model.wheel_ratio:.4g} (wheel rate per azimuth rate); "
          f"friction, all wheels, Tc = {model.friction.Tc:.4g} N m, Ts = "
          f"{model.friction.Ts:.4g} N m; per drive at the pinion Tc = {tc:.4g} N m, "
          f"Ts = {ts:.4g} N m")
    _print_ranges(model)
    _print_margins(m)
    if model.controller == "sampled":
        print(f"  (the sampled loops: {model.sample_rate:g} Hz, zero-order hold on the drive, "
              f"computation delay {counted(model.delay_samples, 'sample')})")
    _print_drives(model)
    return 0


def _print_drives(model) -> None:
    """The drives' lines of ``dither config check`` (none for one lumped drive)."""
    if model.drive_arrangement is not None:
        from toolkit.cli.drives import print_drives  # lazy: runs the design

        print_drives(model)


def _drives_json(model) -> dict:
    """The ``drives`` key of ``dither config check --json`` (none for one lumped drive)."""
    if getattr(model, "drive_arrangement", None) is None:
        return {}
    from toolkit.cli.drives import drives_data  # lazy: runs the design

    return {"drives": drives_data(model)}


def _print_ranges(model) -> None:
    """The friction parameters given as ranges, and what the design does with them."""
    from toolkit.models.axisfile import format_value
    from toolkit.models.ranges import friction_at, friction_ranges

    ranges = friction_ranges(model)
    if not ranges:
        return
    parts = []
    for k, (lo, hi) in ranges.items():
        unit = model.params[k].unit
        parts.append(f"{k} {format_value(lo, unit)} to {format_value(hi, unit)} (nominal "
                     f"{format_value(model.params[k].value, unit)})")
    lows = friction_at(model, **{k: lo for k, (lo, _) in ranges.items()})
    highs = friction_at(model, **{k: hi for k, (_, hi) in ranges.items()})
    print(f"friction ranges: {'; '.join(parts)}; all wheels Tc {lows.Tc:.4g} to "
          f"{highs.Tc:.4g} N m, Ts {lows.Ts:.4g} to {highs.Ts:.4g} N m. The model is "
          f"built at the nominal values; dither select chooses the dither with the least "
          f"worst-case predicted error over the range (corners of mu x a; vc does not "
          f"enter the prediction)")


def _print_elevation(model, tc: float, ts: float) -> None:
    """The derived line of ``dither config check`` for an elevation axis."""
    print(f"derived (elevation axis): pinion ratio {model.pinion_ratio:.4g} (pinion rate per "
          f"elevation rate); bearing friction, all bearings, Tc = {model.friction.Tc:.4g} "
          f"N m, Ts = {model.friction.Ts:.4g} N m; per drive at the pinion Tc = {tc:.4g} "
          f"N m, Ts = {ts:.4g} N m; gravity unbalance bias {model.gravity_bias:.4g} N m "
          f"per drive at the pinion, its linearised negative stiffness "
          f"{model.gravity_stiffness:.4g} N m/rad at the elevation axis")


def _print_margins(m) -> None:
    """The linear loop's lines of ``dither config check``: the verdict, then the margins
    of each loop that closes stably (an unstable loop gets its poles, never margins)."""
    if not m.stable:
        print(f"linear loop (friction removed): UNSTABLE, {m.instability}; no margins, "
              f"crossovers or damping are given for an unstable loop")
        return
    print(f"linear loop (friction removed): stable, "
          f"lowest closed-loop damping ratio {m.min_damping:.3g}")
    for loop, gm, pm, fc in (("rate", m.rate_gain_margin, m.rate_phase_margin,
                              m.rate_crossover),
                             ("position", m.position_gain_margin, m.position_phase_margin,
                              m.position_crossover)):
        if gm is None:
            print(f"  {loop + ' loop:':<15}no margins: "
                  + ("unstable when closed alone (position loop open)" if loop == "rate"
                     else "the rate loop inside is unstable alone"))
            continue
        gm_text = ("inf (the phase never reaches -180 deg)" if not math.isfinite(gm)
                   else f"{gm:.3g} ({20 * math.log10(gm):.1f} dB)")
        print(f"  {loop + ' loop:':<15}gain margin {gm_text}, phase margin {pm:.1f} deg, "
              f"crossover {fc:.3g} Hz")


def _print_parameters(model, rows, args) -> None:
    """The table of ``dither config check``: every parameter, its provenance and origin."""
    # lazy: the model package only when the command runs
    from toolkit.models.axisfile import format_value
    from toolkit.models.elevation import ELEVATION_SCHEMA
    from toolkit.models.schema import DESCRIPTIONS

    print(f"axis: {model.name}  ({args.file})")
    if model.description:
        print(f"  {model.description}")
    head = f"{'parameter':<26} {'value':<34} {'provenance':<11} {'from':<22} as written"
    print(head)
    print("-" * len(head))
    for r in rows:
        p = model.all_params[r["name"]]
        given = "" if p.origin.startswith("base ") else p.given
        print(f"{r['name']:<26} {format_value(r['value'], r['unit']):<34} "
              f"{r['provenance']:<11} {p.origin:<22} {given}")
    if args.verbose:
        print()
        for r in rows:
            what = DESCRIPTIONS.get(r["name"]) or ELEVATION_SCHEMA[r["name"]][3]
            print(f"{r['name']}: {what}; {r['note']}")


def cmd_config_template(args) -> int:
    """Run ``dither config template``: write (or print) an annotated starter axis file.

    Parameters
    ----------
    args : argparse.Namespace
        The parsed command line (``--out``, ``--force``).

    Returns
    -------
    int
        The exit status, 0.

    See Also
    --------
    toolkit.models.starter.template : the text.
    cmd_config_check
    """
    # lazy: the model module only when the command runs
    from toolkit.models import elevation
    from toolkit.models.starter import template

    text = elevation.template() if getattr(args, "kind", "azimuth") == "elevation" else template()
    if args.out is None:
        sys.stdout.write(text)
        return 0
    if args.out.exists() and not args.force:
        raise UsageError(f"dither config template: error: --out: {str(args.out)!r} exists; "
                         f"choose another name or add --force")
    atomic_write(args.out, text.encode())
    print(f"wrote {args.out} (check it with: dither config check --config {args.out})")
    return 0
