"""The entry point of the ``dither`` command line: parse, run the subcommand, and turn
every outcome into an exit status and at most one line on stderr.

Exit status 0 on success; 2 on bad input (a :class:`~toolkit.errors.UsageError` of the
command line, or a :class:`~toolkit.errors.ParameterError` of the toolkit's input checks,
reported with the option it belongs to); 1 on any other failure, in one line unless
``--traceback``; 130 when interrupted; 141 when the reader of the output went away.
"""

from __future__ import annotations

import functools
import os
import re
import sys
import warnings
from collections.abc import Callable

from toolkit.cli import loading
from toolkit.cli import parser as cli_parser
from toolkit.cli.output import VERBOSE, error, one_line, quiet_logs
from toolkit.errors import (
    CacheRecordWarning,
    DivergenceError,
    NoWorkerError,
    ParameterError,
    PlausibilityWarning,
    UsageError,
    WriteError,
)

__all__ = ["main", "PARAM_OPTIONS", "option_for", "join_negative_values"]


#: the toolkit's parameter names (ParameterError.parameter, base name) -> the option
#: of the command line that sets them
PARAM_OPTIONS = {
    "inputs['dither']": "--frequency", "inputs['rate']": "--rate",
    "frequency": "--frequency", "frequencies": "--frequency", "amplitude": "--amplitude",
    "budget": "--budget", "sample_rate": "--sample-rate",
    "samples_per_period": "--samples-per-period", "min_mode_ratio": "--min-mode-ratio",
    "rate": "--rate", "duration": "--duration", "dt": "--dt", "window": "--window",
    "t_start": "--window", "t_end": "--window", "ramp": "--ramp", "seed": "--seed",
    "mu": "--mu", "a": "--a", "vc": "--vc", "waveform": "--waveform",
    "n": "--monte-carlo", "workers": "--workers", "cache_dir": "--cache",
    "rate_range": "--rate-range", "mu_range": "--mu-range", "a_range": "--a-range",
    "vc_range": "--vc-range", "max_cases": "--max-cases", "max_memory": "--max-memory",
    "max_time": "--max-time",
    "grid": "--amplitude/--frequency/--waveform/--rate/--mu/--a/--vc",
    "margin": "--margin", "min_delivery": "--min-delivery", "config": "--config",
    # the loop the axis file describes (an unstable one): the file is the user's input
    "plant": "--config", "model_or_plant": "--config",
}


def option_for(exc) -> str | None:
    """The command-line option that a :class:`~toolkit.errors.ParameterError` is about.

    Looked up by the parameter's API name (``exc.parameter``), then its base name.

    Parameters
    ----------
    exc : toolkit.errors.ParameterError
        The error.

    Returns
    -------
    str or None
        The option (``"--rate"``), or None when no option sets that parameter.
    """
    parameter = getattr(exc, "parameter", None)
    if parameter is None:
        return None
    return PARAM_OPTIONS.get(parameter) or PARAM_OPTIONS.get(exc.name)


#: options that take two values
_PAIR_OPTIONS = ("--window",)


def join_negative_values(argv: list[str]) -> list[str]:
    """``--rate -0.3mdeg/s`` -> ``--rate=-0.3mdeg/s``.

    A negative quantity is then read as the option's value (and rejected with a clear
    reason) instead of as an unknown option.

    Parameters
    ----------
    argv : list of str
        The command line, without the program.

    Returns
    -------
    list of str
        The command line with the negative values joined to their options.
    """
    negative = re.compile(r"^-(\d|\.\d)")
    out: list[str] = []
    i = 0
    while i < len(argv):
        tok = argv[i]
        if tok in _PAIR_OPTIONS and i + 2 < len(argv) + 1:
            # a pair cannot take --opt=value; a leading space keeps argparse from taking
            # a negative value for an option (the value's parser strips it)
            out.append(tok)
            out.extend(f" {a}" if negative.match(a) else a for a in argv[i + 1:i + 3])
            i += 3
            continue
        if (tok.startswith("--") and "=" not in tok and i + 1 < len(argv)
                and negative.match(argv[i + 1])):
            out.append(f"{tok}={argv[i + 1]}")
            i += 2
            continue
        out.append(tok)
        i += 1
    return out


def main(argv: list[str] | None = None, *, build: Callable | None = None) -> int:
    """Entry point of the ``dither`` command line; returns the exit status.

    Exit status 2 for bad input (a :class:`~toolkit.errors.UsageError` of the command
    line, or a :class:`~toolkit.errors.ParameterError` of the toolkit's input checks,
    reported with the option it belongs to) and for an output that cannot be written
    (a :class:`~toolkit.errors.WriteError`, naming the path); 1 for every other
    failure (a simulation that diverged, an exhausted resource, a bug), in one line
    unless ``--traceback``; 130 when interrupted. Warnings and the logs of
    dask.distributed stay off stderr unless ``--verbose``; the cache's reports of
    damaged records and an axis file's implausible values are always shown, one line
    each, each message once.

    Parameters
    ----------
    argv : list of str, optional
        The command line without the program (default ``sys.argv[1:]``).
    build : callable, optional
        Builds the parser (``build(only=NAME)``: the options of that subcommand only, as
        :func:`toolkit.cli.parser.build_parser`); default
        :func:`toolkit.cli.parser.build_parser`, the toolkit's subcommands.

    Returns
    -------
    int
        The exit status.

    See Also
    --------
    toolkit.cli.parser.build_parser : the subcommands and their options.
    """
    argv = join_negative_values(sys.argv[1:] if argv is None else list(argv))
    show_tb = "--traceback" in argv
    verbose = "--verbose" in argv
    VERBOSE[0] = verbose
    prog = f"dither {argv[0]}" if argv and not argv[0].startswith("-") else "dither"
    if prog == "dither config" and len(argv) > 1 and not argv[1].startswith("-"):
        prog += f" {argv[1]}"  # the action: dither config check
    with warnings.catch_warnings():
        warnings.simplefilter("always" if verbose else "ignore")
        for category in _REPORTED_WARNINGS:
            warnings.simplefilter("always", category)
        warnings.showwarning = functools.partial(_show_warning, prog, verbose, set())
        try:
            # the options of the subcommand that runs only (a help lists the others)
            only = cli_parser.command_of(argv)
            args = (cli_parser.build_parser if build is None else build)(
                only=only).parse_args(argv)
            if not verbose:  # after the parse: a help has no logs (nor imports logging)
                quiet_logs()
            cli_parser.check_ranges(args)
            loading.check_config(args)  # the axis file, before the analyses are imported
            return args.func(args)
        except UsageError as exc:
            error(str(exc))
            return 2
        except ParameterError as exc:
            # the toolkit's boundary checks: the message names the parameter and its
            # value; say which option of the command line that parameter came from
            opt = option_for(exc)
            text = one_line(exc)
            if exc.parameter in _LOOP_PARAMETERS:  # the API's name of what the file made
                for name in _LOOP_PARAMETERS:
                    text = text.removeprefix(f"{name}: ")
            error(f"{prog}: error: {opt + ': ' if opt else ''}{text}")
            return 2
        except WriteError as exc:
            # a fault of where the output goes (full disk, /proc, no permission): the
            # user's to fix, like bad input; the message names the path
            error(f"{prog}: error: {one_line(exc)}")
            return 2
        except KeyboardInterrupt:
            error(f"{prog}: interrupted")
            return 130
        except BrokenPipeError:
            # the reader went away (``dither select | head``): stop quietly, as shell
            # tools do; point stdout at devnull so the interpreter's final flush does
            # not fail too
            devnull = os.open(os.devnull, os.O_WRONLY)
            os.dup2(devnull, sys.stdout.fileno())
            return 141
        except SystemExit:
            raise
        except Exception as exc:  # a failure of the program: one line unless asked
            if show_tb:
                raise
            error(f"{prog}: {_failure(exc)} (rerun with --traceback for details)")
            return 1


#: the toolkit's names of the loop an axis file describes: a refusal of it (an unstable
#: loop) names --config, not these
_LOOP_PARAMETERS = ("plant", "model_or_plant")


def _failure(exc: BaseException) -> str:
    """One line for a failure that is not bad input."""
    if isinstance(exc, DivergenceError | NoWorkerError):
        return f"error: {one_line(exc)}"
    if isinstance(exc, MemoryError):
        return ("error: out of memory (lower --duration, raise --dt or use fewer cases; "
                "--max-memory bounds what a command may plan to use)")
    name = type(exc).__name__
    if name in ("CancelledError", "CommClosedError", "FutureCancelledError"):
        return (f"error: the dask cluster went away while the sweep ran ({name}); "
                "cases finished so far are in --cache, if given")
    return f"internal error: {name}: {one_line(exc)}"


#: warning classes always shown (one line each): the caches' reports of records that
#: were not used or not stored, and an axis file's values outside the range of real
#: telescope axes
_REPORTED_WARNINGS = (CacheRecordWarning, PlausibilityWarning)


def _show_warning(prog, verbose, shown, message, category, filename, lineno, file=None,
                  line=None) -> None:
    text = f"{prog}: warning: {message}"
    if text in shown:  # a file read twice (its size, then its model) warns once
        return
    if verbose or issubclass(category, _REPORTED_WARNINGS):
        shown.add(text)
        error(text)
