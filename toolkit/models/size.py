"""The size of an axis file's model, known before the model is built.

A model's number of states grows with its structural modes, and with it the memory of
its analyses (:func:`toolkit.core.resources.analysis_memory`) and their time
(:func:`command_time`). Counting the states from the file's parameters lets a command
refuse an analysis that would not fit, or would run for longer than allowed, before it
spends any time building the model.
"""

from __future__ import annotations

import time

from toolkit.core.checks import ParameterError
from toolkit.core.resources import analysis_memory, check_memory, format_seconds
from toolkit.core.signature import keywords
from toolkit.errors import ResourceLimitError
from toolkit.models import axisfile
from toolkit.models.schema import state_names

__all__ = ["model_states", "check_model_memory", "COMMAND_COST", "TIMED_STATES",
           "DEFAULT_MAX_TIME", "PROBE_STATES", "probe_seconds", "command_time",
           "check_model_time"]


@keywords
def model_states(path) -> int | None:
    """States of the model an axis file describes, counted from its parameters without
    building the model.

    Parameters
    ----------
    path : str or os.PathLike
        The axis file.

    Returns
    -------
    int or None
        The number of states; None for a file the loader refuses (it says why when the
        model is built).

    See Also
    --------
    check_model_memory : the memory check this count serves.
    toolkit.models.schema.state_names : the names of those states.
    """
    try:
        _, params, _ = axisfile.load(path)
    except (ParameterError, OSError):
        return None
    return len(state_names(len(params["mode_frequency"].value)))


@keywords
def check_model_memory(path, *, max_memory: float | None, samples: int, what: str,
                       extra: float = 0.0) -> None:
    """Refuse, before the model of the axis file ``path`` is built, an analysis whose
    memory exceeds the limit.

    Parameters
    ----------
    path : str or os.PathLike
        The axis file.
    max_memory : float or None
        The limit the user gave, bytes (None: half of the memory available now).
    samples : int
        Orbit samples of the analysis (:func:`toolkit.core.resources.analysis_memory`).
    what : str
        What the analysis is, for the message (``"the design"``).
    extra : float
        Bytes the command needs besides the analysis.

    Raises
    ------
    toolkit.errors.ResourceLimitError
        When the analysis memory plus ``extra`` exceeds the limit; ``.parameter`` is
        ``"config"`` (a model with that many structural modes). A file the loader
        refuses passes (its error comes when the model is built).

    See Also
    --------
    model_states : the count of states the estimate rests on.
    toolkit.core.resources.check_memory : the check itself.
    """
    n = model_states(path)
    if n is None:
        return
    check_memory(analysis_memory(n, samples=samples) + extra, max_memory=max_memory,
                 what=f"{what} of a model of {n} states (its mode_frequency list)",
                 parameter="config")


#: the reference size of :func:`probe_seconds`: the eigenvalues of a dense matrix of this
#: many states
PROBE_STATES = 256

#: the cost of each command on a model of ``n`` states, ``(a, b, c)``: its wall time is
#: ``probe (a x^2 + b x^3 + c)`` seconds, ``x = n / PROBE_STATES``, ``probe`` the time of
#: :func:`probe_seconds` measured when the command starts. ``c`` is a fresh process's
#: start (imports, the compiled kernels loaded), the n^2 part the frequency grids, the
#: orbit's samples and the run's steps, the n^3 part the reductions and eigenvalues of
#: the state matrix. Fitted to the command line on axis files of 50, 100, 150 and 300
#: structural modes (108 to 608 states) on the built-in base and, for ``c``, of 25,
#: measured on this project's 2-core test machine at a load of 11 to 14 (the probe then
#: took 52 to 151 ms), each coefficient raised to twice its fit (``c`` to 1.5 times), so
#: that the figure is an upper one on a machine whose load changes during the command
#: (at 1.5 and 1.2 times, a 150-mode ``config check`` announced 19 s and took 20.9 s).
#: ``simulate``'s n^3 part is raised further, to 29.3: at 1000 modes (2008 states) its
#: run had not ended after 626 s, which the first fit put at 4.7 min.
#: ``simulate``'s n^2 part is for its default 40 000 steps, scaled by the run's steps.
COMMAND_COST = {
    "config check": (22.0, 32.8, 163.0),
    "select": (744.0, 0.0, 138.0),
    "limit-cycle": (77.3, 66.3, 313.0),
    "simulate": (25.2, 29.3, 425.0),
}

#: below this many states (the built-in model has 16, a file of 24 modes 64) no command
#: is timed: each finishes in seconds, and the probe's 20 ms are not spent
TIMED_STATES = 64

#: the wall time a single command may take unless ``--max-time`` says otherwise, s: a
#: longer one (an axis file of hundreds of structural modes) is refused before it starts,
#: naming its estimate
DEFAULT_MAX_TIME = 600.0


@keywords
def probe_seconds() -> float:
    """The wall time, s, of the eigenvalues of a dense :data:`PROBE_STATES`-square
    matrix here and now (the best of three): the unit of :data:`COMMAND_COST`, which
    carries the speed of this machine and its present load into the estimate.

    See Also
    --------
    command_time : the estimate built on it.
    """
    import numpy as np

    a = np.random.default_rng(0).standard_normal((PROBE_STATES, PROBE_STATES))
    best = float("inf")
    for _ in range(3):
        t0 = time.perf_counter()
        np.linalg.eigvals(a)
        best = min(best, time.perf_counter() - t0)
    return best


@keywords
def command_time(n: int, *, command: str, steps: float = 40_000.0,
                 probe: float | None = None) -> float:
    """The wall time, s, that ``command`` is estimated to take on a model of ``n``
    states here (:data:`COMMAND_COST`).

    Parameters
    ----------
    n : int
        States of the model.
    command : str
        A key of :data:`COMMAND_COST` (``"config check"``, ``"simulate"``, ...).
    steps : float
        Steps of the run (``simulate`` only; its cost is per step).
    probe : float, optional
        :func:`probe_seconds` measured already (default: measured now).

    Returns
    -------
    float
        The estimate, s.
    """
    if command not in COMMAND_COST:
        raise ParameterError("command", f"command must be one of {', '.join(COMMAND_COST)}, "
                                        f"got {command!r}")
    a, b, c = COMMAND_COST[command]
    if command == "simulate":
        a *= steps / 40_000.0
    p = probe_seconds() if probe is None else probe
    x = n / PROBE_STATES
    return p * (a * x * x + b * x ** 3 + c)


@keywords
def check_model_time(path, *, command: str, max_time: float | None, what: str,
                     steps: float = 40_000.0,
                     default: float | None = None) -> float | None:
    """Refuse, before the model of the axis file ``path`` is built, a command whose
    estimated wall time (:func:`command_time`) exceeds ``max_time`` (default
    :data:`DEFAULT_MAX_TIME`).

    Parameters
    ----------
    path : str or os.PathLike
        The axis file.
    command : str
        The command (a key of :data:`COMMAND_COST`).
    max_time : float or None
        The bound the user gave, s (None: :data:`DEFAULT_MAX_TIME`).
    what : str
        What the command computes, for the message (``"the margins"``).
    steps : float
        Steps of the run (``simulate``).
    default : float, optional
        The bound when ``max_time`` is None, s (default :data:`DEFAULT_MAX_TIME`; the
        design document's is longer, :data:`reports.estimate.DOCUMENT_MAX_TIME`).

    Returns
    -------
    float or None
        The estimate, s; None for a model below :data:`TIMED_STATES` states (not
        timed) or a file the loader refuses (its error comes when it is built).

    Raises
    ------
    toolkit.errors.ResourceLimitError
        When the estimate exceeds the bound; ``.parameter`` is ``"config"`` when no
        bound was given (a model with that many structural modes), else ``"max_time"``.

    See Also
    --------
    check_model_memory : the check of its memory, made beside this one.
    """
    n = model_states(path)
    if n is None or n < TIMED_STATES or COMMAND_COST.get(command, (0.0,) * 3) == (0.0,) * 3:
        return None
    estimate = command_time(n, command=command, steps=steps)
    given = max_time is not None
    bound = max_time if given else DEFAULT_MAX_TIME if default is None else default
    if estimate > bound:
        limit = (f"--max-time {format_seconds(bound)}" if given else
                 f"the default bound of {format_seconds(bound)} (--max-time)")
        raise ResourceLimitError(
            "max_time" if given else "config",
            f"{what} of a model of {n} states (its mode_frequency list) would take about "
            f"{format_seconds(estimate)} here (estimated now), more than {limit}; give "
            f"fewer structural modes, or a larger --max-time to run it anyway")
    return estimate
