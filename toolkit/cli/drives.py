"""The drives' lines of ``dither config check``: the arrangement of an axis file's
``[[drives]]``, the biases, and the backlash and torque margins under the dither the
design chooses at the tracking rate within the drives' limits
(:func:`toolkit.design.drives.select_for_drives`).

Imported when the command runs (the design is run only for a file with drives).
"""

from __future__ import annotations

import math

from toolkit.core.units import DEG, MDEG

__all__ = ["DRIVES_RATE", "drives_data", "print_drives"]

#: the tracking rate of the design whose dither the margins are taken under (the
#: paper's, the default of ``dither select``)
DRIVES_RATE = 0.3 * MDEG


def _report(model):
    """The design within the drives' limits and its margins (None: no feasible dither)."""
    from toolkit.design.drives import select_for_drives

    dd = select_for_drives(model, rate=DRIVES_RATE)
    return dd, dd.report


def _fmt(x: float) -> str:
    return "inf" if not math.isfinite(x) else f"{x:.3g}"


def drives_data(model) -> dict | None:
    """The drives of ``model`` as ``dither config check --json`` gives them (None: one
    lumped drive).

    Parameters
    ----------
    model : toolkit.models.telescope.TelescopeModel
        The axis.

    Returns
    -------
    dict or None
        ``groups`` (name, count, gear stiffness N m/rad, backlash rad, bias N m,
        schedule, release N m, torque limit N m, pair, share, provenance of each
        quantity), ``rate`` (rad/s), the design's ``amplitude_cap`` (rad/s) and what
        lowered it (``cap_lowered_by``), ``dither`` (amplitude rad/s, frequency Hz, or
        None when no dither is feasible) and ``margins`` (per group: the smallest
        backlash and torque margins over the friction corners, the amplitude limits
        rad/s).
    """
    arr = getattr(model, "drive_arrangement", None)
    if arr is None:
        return None
    dd, rep = _report(model)
    design = dd.design
    groups = []
    for i, g in enumerate(arr.groups):
        groups.append({
            "name": g.name, "count": g.count, "gear_stiffness": g.gear_stiffness.value,
            "backlash": None if g.backlash is None else g.backlash.value,
            "bias": g.bias.value, "bias_schedule": g.schedule,
            "bias_release": None if g.release is None else g.release.value,
            "torque_limit": None if g.torque_limit is None else g.torque_limit.value,
            "pair": g.pair or None, "share": arr.share(i),
            "provenance": {k: getattr(g, a).provenance for k, a in (
                ("gear_stiffness", "gear_stiffness"), ("backlash", "backlash"),
                ("bias", "bias"), ("torque_limit", "torque_limit"))
                if getattr(g, a) is not None}})
    margins = None
    if rep is not None:
        margins = [{"name": g.name, "backlash_margin": rep.worst(i)[0],
                    "torque_margin": rep.worst(i)[1],
                    "amplitude_limit_backlash": min(c[i].amplitude_limit
                                                    for c in rep.margins),
                    "amplitude_limit_torque": min(c[i].torque_amplitude_limit
                                                  for c in rep.margins)}
                   for i, g in enumerate(arr.groups)]
    return {"arrangement": arr.describe(), "groups": groups, "rate": DRIVES_RATE,
            "amplitude_cap": dd.max_amplitude, "cap_lowered_by": dd.bound_by or None,
            "dither": None if rep is None else {"amplitude": design.amplitude,
                                                "frequency": design.frequency},
            "friction_corners": None if rep is None else len(rep.corners),
            "margins": margins}


def print_drives(model) -> None:
    """Print the drives' lines of ``dither config check`` (nothing for one lumped drive).

    Parameters
    ----------
    model : toolkit.models.telescope.TelescopeModel
        The axis.
    """
    from toolkit.models.axisfile import format_value

    arr = getattr(model, "drive_arrangement", None)
    if arr is None:
        return
    print(f"drives ({arr.origin}): {arr.describe()}")
    if hasattr(model, "gravity_bias"):  # an elevation axis: every mesh preloaded alike
        print(f"  gravity preload {model.gravity_bias:.4g} N m per drive at the pinion, "
              f"added to each bias")
    for i, g in enumerate(arr.groups):
        lash = "backlash not given" if g.backlash is None else \
            f"backlash {g.backlash.given or format_value(g.backlash.value, 'rad')}"
        bias = f"bias {g.bias.value:.4g} N m"
        if g.schedule == "linear":
            bias += f" released linearly by {g.release.value:.4g} N m of servo torque"
        limit = "no torque limit" if g.torque_limit is None else \
            f"torque limit {g.torque_limit.value:.4g} N m"
        print(f"  {g.name} x{g.count}: gear {g.gear_stiffness.value:.4g} N m/rad "
              f"({100 * arr.share(i):.3g} % of the gear torque per drive), {lash}, {bias}, "
              f"{limit} (per drive, at the pinion)")
    dd, rep = _report(model)
    design = dd.design
    if rep is None:
        why = ("within the drives' limits" if dd.bound_by else
               "under the design's own constraints, before the drives' limits "
               f"(dither select --rate {DRIVES_RATE / MDEG:g}mdeg/s says which)")
        print(f"  no feasible dither at {DRIVES_RATE / MDEG:g} mdeg/s {why}: no margins")
        return
    capped = ("" if not dd.bound_by else
              f"; capped at {dd.max_amplitude / DEG:.4g} deg/s, the {dd.bound_by} limit "
              f"over {dd.margin:g}" if dd.max_amplitude > 0 else
              "; no amplitude keeps the meshes closed: the reversing friction alone opens "
              "one, the design shown is the last one run")
    print(f"  under the design's dither at {DRIVES_RATE / MDEG:g} mdeg/s "
          f"({design.amplitude / DEG:.4g} deg/s at {design.frequency:.4g} Hz{capped}), "
          f"worst of {len(rep.corners)} friction corner(s):")
    for i, g in enumerate(arr.groups):
        lash, torque = rep.worst(i)
        lim = min(c[i].amplitude_limit for c in rep.margins)
        if float(g.bias.value) == 0.0:
            mesh = "no bias: the dither reverses its mesh (backlash margin 0)"
        else:
            state = "stays closed" if lash > 1 else "may OPEN"
            upto = (f"closed up to {lim / DEG:.4g} deg/s" if lim > 0 else
                    "the reversing friction alone opens it")
            mesh = f"backlash margin {_fmt(lash)} (mesh {state}; {upto})"
        t_state = "within" if torque > 1 else "OVER"
        print(f"    {g.name}: {mesh}, torque margin {_fmt(torque)} ({t_state} its limit)")
