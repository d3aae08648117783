"""The model of a ``dither`` command: the built-in GBT-like one or the user's
``--config`` file, and the memory check made before it is built.

The commands call :func:`load_model` through this module (``loading.load_model``), so
that it is one function for all of them.
"""

from __future__ import annotations

from toolkit.cli.output import one_line
from toolkit.errors import ParameterError, UsageError

__all__ = ["check_config", "load_model", "check_model_memory", "check_model_time"]


def _prog(args, *, positional: bool) -> str:
    """The head of a message about the ``--config`` file (or ``config check``'s file)."""
    path = args.config if args.config is not None else getattr(args, "file", None)
    if getattr(args, "action", None) == "check":
        return f"dither config check: error: {'' if positional else '--config '}{path}"
    return f"dither {args.command}: error: --config {path}"


def check_config(args) -> None:
    """Read and check the command's axis file before anything it runs is imported
    (:func:`toolkit.models.filecheck.check_axis_file`): bad input in the file is refused
    in the time the file takes to read, not after the imports of the analyses
    (scipy, python-control, the compiled kernels, the sweep).

    Parameters
    ----------
    args : argparse.Namespace
        The parsed command line: ``config`` (a path or None), ``command``, and for
        ``config check`` its positional ``file``.

    Raises
    ------
    toolkit.errors.UsageError
        A file that cannot be read or is malformed, in the words of :func:`load_model`.
    """
    config, file = getattr(args, "config", None), getattr(args, "file", None)
    if getattr(args, "action", None) != "check":
        file = None  # only config check takes the file as an argument
    if (config is None) == (file is None):
        return  # none (the built-in model), or given twice (the command says so)
    # lazy: the axis files' reader and schema (no numpy, none of the analyses)
    from toolkit.models.filecheck import check_axis_file

    try:
        check_axis_file(config if config is not None else file)
    except ParameterError as exc:
        raise UsageError(f"{_prog(args, positional=config is None)}: {one_line(exc)}") from None
    except OSError as exc:
        raise UsageError(f"{_prog(args, positional=config is None)}: "
                         f"{exc.strerror or exc}") from None


def load_model(args):
    """The built-in GBT model, or the user's ``--config``; errors name the file and key.

    Parameters
    ----------
    args : argparse.Namespace
        The parsed command line: ``config`` (a path or None) and ``command``.

    Returns
    -------
    toolkit.models.telescope.TelescopeModel
        The model.

    Raises
    ------
    toolkit.errors.UsageError
        A configuration that cannot be read or is malformed (bad input).

    See Also
    --------
    check_model_memory : the check made before the model is built.
    """
    # lazy: the model module (numpy, the friction law) only when a command runs
    from toolkit.models import elevation, telescope

    if getattr(args, "config", None) is None:
        return telescope.gbt()
    prog = _prog(args, positional=getattr(args, "positional", False))
    try:
        return elevation.load_axis(args.config)  # an azimuth or an elevation file
    except ParameterError as exc:  # bad input; any other exception is a program failure
        raise UsageError(f"{prog}: {one_line(exc)}") from None
    except OSError as exc:
        raise UsageError(f"{prog}: {exc.strerror or exc}") from None


def check_model_memory(args, samples: int, what: str, extra: float = 0.0) -> None:
    """Refuse, before the model is built, an analysis of it that would exceed the
    memory limit (``--max-memory``): a model's size grows with its structural modes.

    Parameters
    ----------
    args : argparse.Namespace
        The parsed command line: ``config`` and ``max_memory``.
    samples : int
        The orbit samples the analysis keeps
        (:func:`toolkit.core.resources.analysis_memory`).
    what : str
        The analysis, for the message (``"the design"``).
    extra : float
        Bytes the analysis takes beside those.

    Raises
    ------
    toolkit.errors.ResourceLimitError
        An analysis over the limit.

    See Also
    --------
    load_model
    """
    # lazy: the model package only when a command runs
    from toolkit.models.schema import GBT_TOML
    from toolkit.models.size import check_model_memory as check

    path = GBT_TOML if getattr(args, "config", None) is None else args.config
    check(path, max_memory=getattr(args, "max_memory", None), samples=samples, what=what,
          extra=extra)



def check_model_time(args, command: str, what: str, *, steps: float = 40_000.0) -> None:
    """Refuse, before the model is built, a command on a large model whose estimated
    wall time exceeds ``--max-time`` (default
    :data:`toolkit.models.size.DEFAULT_MAX_TIME`); say the estimate on stderr when it is
    10 s or more.

    Parameters
    ----------
    args : argparse.Namespace
        The parsed command line: ``config``, ``command`` and ``max_time``.
    command : str
        The command's key in :data:`toolkit.models.size.COMMAND_COST`.
    what : str
        What it computes, for the messages (``"the margins"``).
    steps : float
        Steps of its run (``simulate``).

    Raises
    ------
    toolkit.errors.ResourceLimitError
        A command over the bound.

    See Also
    --------
    check_model_memory
    """
    import sys

    from toolkit.core.resources import format_seconds
    from toolkit.models.size import check_model_time as check

    if getattr(args, "config", None) is None:  # the built-in model: 16 states, not timed
        return
    estimate = check(args.config, command=command, max_time=getattr(args, "max_time", None),
                     what=what, steps=steps)
    if estimate is not None and estimate >= 10.0:
        print(f"dither {command}: note: estimated here now, at most about "
              f"{format_seconds(estimate)} for {what} of this model", file=sys.stderr)


def check_axis_out(args, *, command: str, what: str) -> None:
    """Refuse an ``--out`` axis file that would overwrite the ``--config`` file itself or,
    without ``--force``, an existing file.

    Parameters
    ----------
    args : argparse.Namespace
        The parsed command line (``out``, ``config``, ``force``).
    command : str
        The subcommand, for the message (``"calibrate"``).
    what : str
        What the file would hold, for the message (``"the calibration"``).

    Raises
    ------
    toolkit.errors.UsageError
        Naming ``--out`` and the path.
    """
    out = args.out
    if args.config is not None and out.resolve() == args.config.resolve():
        raise UsageError(f"dither {command}: error: --out: {str(out)!r} is the --config "
                         f"file itself; write {what} to another file")
    if out.exists() and not args.force:
        raise UsageError(f"dither {command}: error: --out: {str(out)!r} exists; choose "
                         f"another name or add --force")
