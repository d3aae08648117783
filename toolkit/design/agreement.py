"""Which limit-cycle verdict holds when the describing function and the exact stick-slip
method disagree (:func:`method_agreement`).

The describing function (DF) assumes one harmonic of the wheel rate and a sinusoidal
cycle; the exact method integrates the hybrid (stick and slip) flow from the start and
finds the periodic orbit by its return map, with no such assumption. Where the exact
method reaches a verdict (a stable cycle, steady sliding or a wheel that stays stuck)
it holds: it is what the reference simulator of the same law does from the same start
(docs/guide/limit-cycles.md). Where it does not (irregular stick-slip, or outside what
it covers) the DF's verdict is only an indication.
"""

from __future__ import annotations

from toolkit.core.signature import keywords

__all__ = ["method_agreement"]

#: exact-method motions that are a converged verdict
_DECIDED = ("cycle", "sliding", "stuck")


def _words(lc, method: str) -> str:
    if method == "exact":
        motion = str(getattr(lc.motion, "value", lc.motion))
        return {"cycle": "a stable stick-slip cycle", "sliding": "steady sliding",
                "stuck": "the wheel stays stuck", "irregular": "irregular stick-slip",
                "undecided": "no verdict"}.get(motion, "no verdict")
    if lc.exists:
        stable = {True: "stable", False: "unstable", None: "stability undecided"}[lc.stable]
        return f"a {stable} cycle"
    return "no cycle"


@keywords
def method_agreement(exact, df) -> dict:
    """Compare the exact method's and the describing function's limit-cycle verdicts.

    Parameters
    ----------
    exact : LimitCycle
        :func:`toolkit.analysis.limitcycle.predict_limit_cycle` with ``method="exact"``.
    df : LimitCycle
        The same with ``method="df"``.

    Returns
    -------
    dict
        ``agree`` (bool: both find a cycle, or neither), ``holds`` (``"exact"``: the
        methods disagree and the exact method converged, its verdict holds; ``"both"``:
        they agree; ``"neither"``: they disagree and the exact method did not
        converge) and ``text``, the comparison in words.

    Examples
    --------
    >>> from toolkit.analysis.limitcycle import predict_limit_cycle
    >>> from toolkit.core.units import MDEG
    >>> from toolkit.models.telescope import gbt
    >>> m = gbt()
    >>> ex, df = (predict_limit_cycle(m, rate=0.3 * MDEG, method=k, samples=None)
    ...           for k in ("exact", "df"))
    >>> method_agreement(exact=ex, df=df)["agree"]
    True
    """
    motion = str(getattr(exact.motion, "value", exact.motion))
    e_cycle = motion == "cycle" or (motion not in _DECIDED and bool(exact.exists))
    d_cycle = bool(df.exists) and df.stable is not False
    e_words, d_words = _words(exact, "exact"), _words(df, "df")
    if e_cycle == d_cycle and (motion in _DECIDED or not e_cycle):
        return _result(True, "both", (
            f"the methods agree: exact method {e_words}, describing function {d_words}"))
    if motion in _DECIDED:
        return _result(False, "exact", (
            f"the methods disagree: the exact method ({e_words}) holds, it converged on "
            f"the hybrid stick-slip flow from rest; the describing function ({d_words}) "
            f"assumes a one-harmonic wheel motion, which a cycle with long stuck phases "
            f"or a sliding wheel does not have"))
    return _result(False, "neither", (
        f"the methods disagree and neither is decided: the exact method found "
        f"{e_words} (no converged verdict), the describing function {d_words}; "
        f"simulate to decide (dither simulate)"))


def _result(agree: bool, holds: str, text: str) -> dict:
    return {"agree": agree, "holds": holds, "text": text}
