"""``dither select`` and ``dither limit-cycle``: the design of the dither for a tracking
rate and the predicted friction limit cycle, from linear and stick-slip analysis (no
simulation).

The analyses are imported when a command runs, not when the parser is built, so that
``dither --help`` stays fast; neither needs python-control, scipy.optimize or matplotlib.
"""

from __future__ import annotations

from toolkit.cli import loading
from toolkit.cli.output import angle_unit, axis_terms, emit_json, fmt, for_axis, jsonable
from toolkit.core.units import display_units

__all__ = ["cmd_select", "cmd_limit_cycle"]


def cmd_select(args) -> int:
    """Run ``dither select``: the chosen dither for a tracking rate, with its reasoning.

    Parameters
    ----------
    args : argparse.Namespace
        The parsed command line (the options of ``dither select --help``).

    Returns
    -------
    int
        The exit status, 0 for a decided verdict either way (a dither or none feasible).

    See Also
    --------
    toolkit.design.selection.select_dither : the design it prints.
    """
    # lazy: the design module (scipy.special and more) only when the command runs
    from toolkit.design.selection import select_dither

    loading.check_model_memory(args, 0, "the design")  # its no-dither check samples no orbit
    loading.check_model_time(args, "select", "the design")
    model = loading.load_model(args)
    kw = {"waveform": args.waveform, "choose_waveform": args.choose_waveform,
          "min_mode_ratio": args.min_mode_ratio, "samples_per_period": args.samples_per_period}
    if args.min_delivery is not None:
        kw["min_delivery"] = args.min_delivery
    if args.margin is not None:
        kw["margin"] = args.margin
    if args.frequency is not None:
        kw["frequencies"] = [args.frequency]
    if args.budget is not None:
        kw["budget"] = args.budget
    if args.sample_rate is not None:
        kw["sample_rate"] = args.sample_rate
    if getattr(model, "drive_arrangement", None) is not None:  # within the drives' limits
        from toolkit.design.drives import select_for_drives

        design = select_for_drives(model, rate=args.rate, **kw).design
    else:
        design = select_dither(model, rate=args.rate, **kw)
    if args.json:
        data = jsonable(design)
        averaged = data.get("averaged")
        if isinstance(averaged, dict):  # its scalars; the averaged system stays in Python
            averaged.pop("matrices", None)
        if design.robust is not None:  # the worst case over the friction's range
            data["robust"] = jsonable(design.robust.to_dict())
        data["verdict"] = design.verdict  # a decided verdict either way: exit status 0
        data["margin"] = design.settings.margin
        data["error_budget"] = _budget(model, design).as_dict()
        emit_json(data, {"constraints": "each constraint's own unit field",
                         "conflicts": "each conflict's own unit field",
                         "rms_simulated": "rad", "max_simulated": "rad",
                         "rms_predicted": "rad",
                         **(_ROBUST_UNITS if design.robust is not None else {})})
        return 0
    _print_design(design, args)
    if design.feasible:  # an infeasible design has no dither to split the error of
        print(_budget(model, design).table(unit=angle_unit(args)))
    return 0


#: the units of the worst case over a friction range (``robust`` of the JSON)
_ROBUST_UNITS = {"worst_case_error": "rad", "worst_case_quench_margin": "1",
                 "Tc": "N m", "Ts": "N m", "objective": "rad", "scan_worst_error": "rad",
                 "least_quench_margin": "1", "worst_error": "rad", "scanned": "1",
                 "searches": "1", "ranges": "each parameter's SI unit (mu, a: 1; vc: rad/s)",
                 "friction_range": "each parameter's SI unit (mu, a: 1; vc: rad/s)",
                 "values": "each parameter's SI unit (mu, a: 1; vc: rad/s)"}


def _budget(model, design):
    """The design's error budget from linear theory (no simulation)."""
    # lazy: the budget module only when the command runs
    from toolkit.models.budget import predicted_budget

    return predicted_budget(model, design, output=design.error_output)


def _print_design(design, args) -> None:
    """The text of ``dither select``."""
    ang = angle_unit(args)
    kind = "elevation" if design.error_output == "elevation_error" else "azimuth"
    print(f"tracking at {fmt(args.rate, 'mdeg/s')}")
    if design.undithered:
        print(f"without dither: {for_axis(display_units(design.undithered, angle=ang), kind)}")
    if not design.feasible:
        print("verdict: no feasible dither"
              + (" (none is needed at this rate)" if design.needed is False else ""))
        print(design.table())
        if design.settings.friction_range or "friction's range" in design.reason:
            print(f"why: {display_units(design.reason, angle=ang)}")
        return
    terms = axis_terms(kind)
    print(f"chosen dither: {design.waveform}, {fmt(design.amplitude, 'deg/s')} at "
          f"{design.frequency:.4g} Hz (commanded, {terms['axis']} rate)"
          + (" (not needed at this rate: the design if one is wanted)"
             if design.needed is False else ""))
    print(f"  {terms['rate'].split()[0] + ' dither amplitude':<30}"
          f"{fmt(design.wheel_amplitude, 'deg/s')}")
    for key, label in terms["errors"]:  # the error the design minimised first
        label = {"cross-elevation": "|cross-elev.|", "elevation": "|elevation|"}[label]
        print(f"  {'predicted max ' + label:<30}{fmt(getattr(design, 'predicted_' + key), ang)}")
    if design.robust is not None:  # the worst case over the friction's range
        for line in design.robust.lines():
            print(f"robust: {display_units(line, angle=ang)}")
    for note in design.notes:  # what the design misses or cannot check, with numbers
        print(f"note: {for_axis(display_units(note, angle=ang), kind)}")
    print(f"why: {for_axis(display_units(design.reason, angle=ang), kind)}")
    print(f"binding constraint: {', '.join(design.binding) or 'none'}; design margin "
          f"{design.settings.margin:g} x on the breakaway bound, "
          f"{design.settings.quench_margin:g} x on the predicted quench amplitude")
    print(design.table())
    for c in design.constraints:
        print(f"  {c.name}: {for_axis(display_units(c.explanation, angle=ang), kind)}")
    for w in design.waveforms:
        print(f"  waveform {w.waveform}: {for_axis(display_units(w.explanation, angle=ang), kind)}")


#: the fields of a limit cycle that ``dither limit-cycle --json`` prints
_CYCLE_FIELDS = ("exists", "period", "frequency", "omega", "amplitude", "peak_to_peak",
                 "stuck_fraction", "stable", "reason", "intersections", "events_per_period",
                 "sliding_velocity", "sliding_stable", "motion", "notes")


def cmd_limit_cycle(args) -> int:
    """Run ``dither limit-cycle``: the predicted limit cycle of the undithered axis.

    Parameters
    ----------
    args : argparse.Namespace
        The parsed command line (the options of ``dither limit-cycle --help``).

    Returns
    -------
    int
        The exit status, 0 whether or not a limit cycle exists.

    See Also
    --------
    toolkit.analysis.limitcycle.predict_limit_cycle : the prediction it prints.
    toolkit.analysis.limitcycle.critical_rate : the rate of ``--critical``.
    """
    # lazy: the limit-cycle analysis only when the command runs
    from toolkit.analysis.limitcycle import ORBIT_SAMPLES, critical_rate, predict_limit_cycle
    from toolkit.linear.plant import plant_of

    loading.check_model_memory(args, ORBIT_SAMPLES if args.method != "df" else 0,
                               "the limit-cycle prediction")
    loading.check_model_time(args, "limit-cycle", "the limit-cycle prediction")
    model = loading.load_model(args)
    plant = plant_of(model)  # the model's matrices: no python-control object needed
    methods = ("exact", "df") if args.method == "both" else (args.method,)
    results = {}
    sampled = model.controller == "sampled"
    for m in methods:
        if sampled:  # the sampled loop's balance; the exact orbit says it is continuous
            results[m] = predict_limit_cycle(model, inputs={"rate": args.rate}, method=m)
            continue
        results[m] = predict_limit_cycle(plant, model.friction,
                                         inputs={"rate": args.rate}, method=m)
    # a sampled axis's exact orbit is the continuous loop's: the sampled simulator checks it
    check_run = _sampled_check(model, results.get("exact"), args.rate) if sampled else None
    crit = None
    if args.critical:
        crit = critical_rate(plant, model.friction, method=methods[0])
    agreement = None
    if len(results) == 2:  # which verdict holds when they differ
        from toolkit.design.agreement import method_agreement

        agreement = method_agreement(exact=results["exact"], df=results["df"])
    if args.json:
        data = {"rate": args.rate}
        for m, lc in results.items():
            d = jsonable({k: getattr(lc, k) for k in _CYCLE_FIELDS})
            d["multipliers_abs"] = [abs(complex(z)) for z in lc.multipliers]
            if sampled and m == "exact":
                d["loop"] = "continuous"
                d["sampled_simulation"] = check_run
            elif sampled:
                d["loop"] = "sampled"
            data[m] = d
        if agreement is not None:
            data["agreement"] = agreement
        if crit is not None:
            data["critical_rate"] = jsonable({k: getattr(crit, k) for k in (
                "rate", "lower", "upper", "method", "sliding_stable", "reason")})
            if sampled:  # bisected on the continuous plant, as the exact orbit is
                data["critical_rate"]["loop"] = "continuous"
        where = axis_terms(getattr(model, "kind", "azimuth"))["rate"].split()[0]
        units = {"frequency": "Hz", "omega": "rad/s", "amplitude": f"rad/s ({where})",
                 "peak_to_peak": "each output's own unit, by its name"}
        if sampled:  # the sampled simulator's run and the exact orbit's relative errors
            units.update({"duration": "s", "dt": "s",
                          "exact_period_error": "1 (relative)",
                          "exact_peak_to_peak_error": "1 (relative)"})
        emit_json(data, units)
        return 0
    _print_cycles(results, crit, args, kind=getattr(model, "kind", "azimuth"))
    if check_run is not None:
        _print_sampled_check(check_run, kind=getattr(model, "kind", "azimuth"), args=args)
    if crit is not None and sampled:
        print("  (the critical rate is the continuous loop's: it is bisected on the "
              "continuous plant, without the sampling)")
    if agreement is not None and not agreement["agree"]:
        print(f"verdict: {display_units(agreement['text'])}")
    return 0


def _sampled_check(model, exact, rate: float) -> dict | None:
    """The sampled simulator's settled cycle against a sampled axis's exact orbit (of the
    continuous loop): period, peak-to-peak and stuck fraction of the last whole orbit of
    a run from rest, and the exact orbit's errors against them; or why there is none."""
    if exact is None:
        return None
    if not exact.exists:
        return {"measured": False, "reason": "no exact cycle to check"}
    from toolkit.analysis.limitcycle import compare_with_simulation

    try:
        cyc = compare_with_simulation(model, prediction=exact, rate=rate)
    except ValueError as exc:
        return {"measured": False, "reason": str(exc)}
    return jsonable({"measured": True, "simulator": cyc.simulator, "period": cyc.period,
                     "peak_to_peak": cyc.peak_to_peak, "stuck_fraction": cyc.stuck_fraction,
                     "duration": cyc.duration, "dt": cyc.dt, "settling": cyc.settling,
                     "exact_period_error": cyc.period_error,
                     "exact_peak_to_peak_error": cyc.peak_to_peak_error})


def _print_sampled_check(check_run: dict, *, kind: str, args) -> None:
    """The sampled simulator's cycle beside the continuous loop's exact orbit."""
    if not check_run["measured"]:
        print(f"sampled simulator: no settled cycle ({display_units(check_run['reason'])})")
        return
    terms = axis_terms(kind)
    print(f"sampled simulator (the loop as sampled, {fmt(check_run['duration'], 's')} run "
          f"from rest at {fmt(check_run['dt'], 'ms')}): period "
          f"{check_run['period']:.4g} s "
          f"(exact orbit {100 * check_run['exact_period_error']:+.3g} %)")
    pp, err = check_run["peak_to_peak"], check_run["exact_peak_to_peak_error"]
    for key, label in terms["errors"]:
        if key in pp:
            e = err.get(key)
            tail = f" (exact orbit {100 * e:+.3g} %)" if e is not None else ""
            print(f"  {'p-p ' + label + ' error':<28}{fmt(pp[key], angle_unit(args))}{tail}")
    print(f"  {'stuck fraction':<28}{check_run['stuck_fraction']:.3f} (of the period)")


def _print_cycles(results: dict, crit, args, *, kind: str = "azimuth") -> None:
    """The text of ``dither limit-cycle``: each method's cycle, then the critical rate."""
    terms = axis_terms(kind)
    print(f"tracking at {fmt(args.rate, 'mdeg/s')}")
    for m, lc in results.items():
        name = {"exact": "exact stick-slip orbit", "df": "describing function"}[m]
        if not lc.exists:  # most reasons state the verdict ("no limit cycle: ...")
            why = display_units(lc.reason.removeprefix("describing function "))
            if not why.startswith("no limit cycle"):
                why = f"no limit cycle found ({why})"
            print(f"{name}: {why}")
            continue
        pp = lc.peak_to_peak
        stable = {True: "stable", False: "unstable", None: "stability undecided"}[lc.stable]
        print(f"{name}: limit cycle, period {lc.period:.4g} s, {stable}")
        for key, label in terms["errors"]:  # the axis's error output first
            if key in pp:
                print(f"  {'p-p ' + label + ' error':<28}{fmt(pp[key], angle_unit(args))}")
        if m == "exact":
            print(f"  {'stuck fraction':<28}{lc.stuck_fraction:.3f} (of the period)")
        else:
            print(f"  {terms['rate'].replace(' ', '-') + ' amplitude':<28}"
                  f"{fmt(lc.amplitude, 'mdeg/s')}")
        for note in lc.notes:
            print(f"  note: {for_axis(note, kind)}")
    if crit is not None:
        print(f"critical rate ({crit.method}): {fmt(crit.rate, 'mdeg/s')}, "
              f"stick-slip below it: {display_units(crit.reason)}")
