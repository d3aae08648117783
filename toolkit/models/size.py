"""The size of an axis file's model, known before the model is built.

A model's number of states grows with its structural modes, and with it the memory of
its analyses (:func:`toolkit.core.resources.analysis_memory`). Counting the states from
the file's parameters lets a command refuse an analysis that would not fit before it
spends any time building the model.
"""

from __future__ import annotations

from toolkit.core.checks import ParameterError
from toolkit.core.resources import analysis_memory, check_memory
from toolkit.core.signature import keywords
from toolkit.models import axisfile
from toolkit.models.schema import state_names

__all__ = ["model_states", "check_model_memory"]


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
