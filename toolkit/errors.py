"""The toolkit's exceptions and warnings, in one public place.

Every error of bad input is a :class:`ParameterError` (a ``ValueError``) whose
``.parameter`` names the parameter, so that a caller can tell bad input from a failure
of the program without reading the message::

    from toolkit.errors import ParameterError

    try:
        design = select_dither(model, rate=rate)
    except ParameterError as err:
        print(f"{err.parameter}: {err}")
"""

from __future__ import annotations

__all__ = ["ParameterError", "ParameterTypeError", "ResourceLimitError", "PlantTypeError",
           "DivergenceError", "NoWorkerError", "WriteError", "StepWarning",
           "CacheRecordWarning", "PlausibilityWarning", "IdentificationWarning",
           "UsageError"]


class ParameterError(ValueError):
    """Bad input: a parameter outside what is allowed.

    Parameters
    ----------
    parameter : str
        The API name of the parameter (``"rate"``, ``"dt"``, ``"inputs['dither']"``,
        ``"mode_frequency[0]"``); :attr:`name` is its base name (``"inputs"``,
        ``"mode_frequency"``).
    message : str
        The whole message: the parameter, the value received and what is allowed.
    """

    def __init__(self, parameter: str, message: str):
        super().__init__(message)
        self.parameter = str(parameter)

    @property
    def name(self) -> str:
        """The parameter's base name: the part before any index or field."""
        return self.parameter.split("[", 1)[0].split(".", 1)[0]

    def __reduce__(self):  # picklable across process pools
        return (type(self), (self.parameter, str(self)))


class ParameterTypeError(ParameterError, TypeError):
    """Bad input of the wrong type (also a ``TypeError``).

    Parameters
    ----------
    parameter : str
        The parameter that is wrong, as for :class:`ParameterError`.
    message : str
        The whole message.
    """


class ResourceLimitError(ParameterError):
    """A command that would exceed a resource limit, refused before it starts.

    ``.parameter`` names what sets the size (``"duration"``, ``"n"``, ``"grid"``); the
    message gives the figure, the limit and how to raise it.

    Parameters
    ----------
    parameter : str
        The parameter that is wrong, as for :class:`ParameterError`.
    message : str
        The whole message.
    """


class PlantTypeError(TypeError, ValueError):
    """A plant that is not a ``control.StateSpace``.

    A ``TypeError`` by nature; also a ``ValueError`` so that callers that catch the
    ``ValueError`` of every other plant rejection catch this one too.
    """


class DivergenceError(ArithmeticError):
    """A state became non-finite or left the bound: the plant or the loop is unstable."""


class NoWorkerError(RuntimeError):
    """A dask.distributed sweep whose cluster has had no live worker for the timeout."""


class WriteError(OSError):
    """A file the toolkit was asked to write could not be written (a full disk, a folder
    that refuses files such as ``/proc``, no permission); the message names the path and
    the system's reason. Nothing was written: the old file, if any, is as it was.

    Parameters
    ----------
    path : path-like
        The file that was to be written.
    reason : OSError
        The system's error.
    """

    def __init__(self, path, reason: OSError):
        detail = reason.strerror or str(reason)
        super().__init__(reason.errno, f"cannot write {str(path)!r}: {detail}")
        self.path = str(path)
        self.reason = reason

    def __str__(self) -> str:
        return self.strerror


class StepWarning(UserWarning):
    """A user step too long to resolve the dither; the message names the step needed."""


class CacheRecordWarning(UserWarning):
    """A cache record that was not used (unreadable, damaged or not of this case), or
    could not be written; the message names the file and the reason. The case is
    computed again, so the result is right either way."""


class PlausibilityWarning(UserWarning):
    """A value of an axis file outside the range of real telescope axes
    (:data:`toolkit.models.schema.PLAUSIBLE`): read as written, most often a unit slip;
    the message names the file, the key, the value and the range, in the file's unit,
    and how to silence it (``[plausibility] ignore = ["key"]`` in the file)."""


class IdentificationWarning(UserWarning):
    """A parameter that the logs of an identification do not excite (it is reported as
    not identified, and the axis file's value kept), or a fit that misses a log."""


class UsageError(Exception):
    """Bad input found by the ``dither`` command line itself (an unknown option, a value
    out of range, an unwritable output path): exit status 2, one line on stderr."""
