"""Friction parameters known only within a range (an axis file's ``mu = { min = 0.0012,
max = 0.002 }``, :data:`toolkit.models.schema.RANGED`): the ranges of a model and its
friction law at a point of them. The model itself is built at the nominal values; the
robust design (:mod:`toolkit.design.robust`) takes the worst case over the ranges.
"""

from __future__ import annotations

from toolkit.core import checks as check
from toolkit.core.signature import keywords
from toolkit.friction.karnopp import Karnopp
from toolkit.models.schema import RANGED, check_value

__all__ = ["friction_ranges", "friction_at"]

@keywords
def friction_ranges(model) -> dict:
    """The friction parameters of ``model`` given as ranges.

    Parameters
    ----------
    model : TelescopeModel or control.StateSpace
        The axis (a bare plant has none).

    Returns
    -------
    dict of str to (float, float)
        ``{name: (low, high)}`` in SI; empty when every one is known exactly.
    """
    params = getattr(model, "params", None) or {}
    return {k: (p.low, p.high) for k, p in params.items()
            if getattr(p, "low", None) is not None and getattr(p, "high", None) is not None}


@keywords
def friction_at(model, **values) -> Karnopp:
    """The Karnopp law of ``model`` (wheel coordinate, all wheels) with friction
    parameters of :data:`toolkit.models.schema.RANGED` set to ``values``, the others at
    their nominal values.

    Parameters
    ----------
    model : TelescopeModel
        The axis.
    **values : float
        ``mu``, ``a`` or ``vc`` (SI); checked as an axis file's value is.

    Returns
    -------
    Karnopp
    """
    v = {k: model.params[k].value for k in RANGED}
    for k, x in values.items():
        if k not in RANGED:
            raise check.ParameterError(
                k, f"{k}: not a friction parameter; allowed: {', '.join(RANGED)}")
        v[k] = check_value(k, x)
    return Karnopp.from_rolling(v["mu"], model.params["wheel_radius"].value,
                                model.normal_force, a=v["a"], vc=v["vc"])
