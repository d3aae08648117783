"""The installed ``dither`` command: the toolkit's command line
(:mod:`toolkit.cli`) with one more subcommand, ``dither report``, the design PDF.

The report stands on the toolkit, so the toolkit's command line cannot offer it; this
module builds the toolkit's parser and adds ``report`` in its place in the help (after
``sweep``). ``dither report`` runs the entry point of ``python -m reports.build`` (``make
report``) in this process, with the options checked first as every other subcommand
checks its own. The report builder (sympy, matplotlib, typst) is imported only when
``dither report`` runs, so that ``dither --help`` and the other subcommands start as fast
as ``python -m toolkit``.
"""

from __future__ import annotations

import sys
from collections.abc import Callable

from toolkit.cli.argtypes import output_dir, quantity
from toolkit.cli.entry import main as toolkit_main
from toolkit.cli.parser import COMMANDS as TOOLKIT_COMMANDS
from toolkit.cli.parser import build_parser as toolkit_parser
from toolkit.cli.parser import max_memory_option, rate_option, subcommand
from toolkit.errors import UsageError

__all__ = ["COMMANDS", "build_parser", "main", "add_report", "cmd_report"]


def cmd_report(args) -> int:
    """Run ``dither report``: build the design PDF (:func:`reports.build.main`).

    Parameters
    ----------
    args : argparse.Namespace
        The parsed command line (the options of ``dither report --help``).

    Returns
    -------
    int
        The exit status: 0 (the PDF written), 2 (bad input, said on stderr), 1 (the
        build failed, said on stderr).

    See Also
    --------
    reports.build.build : the build.
    """
    from reports.estimate import DOCUMENT_MAX_TIME  # no more than the toolkit's sizes
    from toolkit.cli import loading
    from toolkit.core.resources import format_seconds
    from toolkit.models.size import check_model_time

    if args.config is not None:  # the design alone, before anything heavy is imported
        estimate = check_model_time(args.config, command="select", max_time=args.max_time,
                                    what="the design document's dither design",
                                    default=DOCUMENT_MAX_TIME)
        if estimate is not None and estimate >= 10.0:
            print(f"dither report: note: estimated here now, at most about "
                  f"{format_seconds(estimate)} for the design document's dither design of "
                  f"this model (the whole document's estimate follows the design)",
                  file=sys.stderr)
    # lazy: the report builder (sympy, matplotlib, typst) only when the command runs
    from reports.build import main as build_report
    from reports.context import LC_SAMPLES

    loading.check_model_memory(args, LC_SAMPLES, "the design document")
    if args.config is not None:
        model = loading.load_model(args)  # a bad configuration: one line, status 2
        _refuse_unstable(model, args)
    argv = ["--rate", f"{args.rate!r}rad/s"]
    if args.out is not None:
        argv += ["--out", str(args.out.resolve())]
    if args.config is not None:
        argv += ["--config", str(args.config.resolve())]
    if args.quick:
        argv.append("--quick")
    if args.no_cache:
        argv.append("--no-cache")
    if args.max_memory is not None:
        argv += ["--max-memory", f"{args.max_memory!r}"]
    if args.max_time is not None:
        argv += ["--max-time", f"{args.max_time!r}s"]
    try:  # the entry point of `make report`, in this process
        status = build_report(argv)
    except SystemExit as exc:  # its bad input (status 2), said on stderr already
        status = exc.code
    return status if status in (0, 2) else 1


def _refuse_unstable(model, args) -> None:
    """An axis whose friction-free loop does not close stably has no design and no
    margins: bad input of ``--config``, one line naming the loop and its unstable poles,
    before anything is built."""
    mg = model.margins()
    if mg.instability is not None:
        raise UsageError(f"dither report: error: --config: {str(args.config)!r}: the linear "
                         f"loop (friction removed) does not close stably: {mg.instability}; "
                         f"no margins and no design document until it is stabilised (dither "
                         f"config check {args.config} shows the loop)")


def add_report(sub) -> None:
    """Add ``dither report`` (:func:`cmd_report`) to the subcommands.

    Parameters
    ----------
    sub : argparse._SubParsersAction
        The subcommands of the ``dither`` parser.
    """
    p = subcommand(sub, "report", "the design PDF",
                   "Build the dither design document (PDF) for the model: verdict, chosen "
                   "dither, predictions against simulation.", json_=False)
    p.add_argument("--out", type=output_dir, metavar="DIR",
                   help="output folder (default reports/out of the checkout)")
    rate_option(p)
    p.add_argument("--quick", action="store_true",
                   help="shortened runs and sweeps (a draft; marked in the document)")
    p.add_argument("--no-cache", action="store_true", help="recompute every simulation")
    max_memory_option(p)
    p.add_argument("--max-time", type=quantity("time"), metavar="T",
                   help="wall time the build may take, e.g. 20min (default 1 h): its "
                   "estimate (the model's size, the document's runs and analyses, timed "
                   "here and now) is printed before the first run, and a longer build is "
                   "refused")
    p.set_defaults(func=cmd_report)


def _with_report(commands: dict[str, Callable]) -> dict[str, Callable]:
    """The toolkit's subcommands with ``report`` after ``sweep``."""
    out: dict[str, Callable] = {}
    for name, add in commands.items():
        out[name] = add
        if name == "sweep":
            out["report"] = add_report
    out.setdefault("report", add_report)
    return out


#: the subcommands of the installed ``dither``, in the order of its help
COMMANDS = _with_report(TOOLKIT_COMMANDS)


def build_parser(*, only: str | None = None):
    """The argument parser of the installed ``dither``: the toolkit's subcommands and
    ``report``.

    Parameters
    ----------
    only : str, optional
        The subcommand whose options are added (``""``: none); default every
        subcommand's (:func:`toolkit.cli.parser.build_parser`).

    Returns
    -------
    argparse.ArgumentParser
        The parser.

    See Also
    --------
    toolkit.cli.parser.build_parser : the toolkit's parser it extends.
    """
    return toolkit_parser(commands=COMMANDS, only=only)


def main(argv: list[str] | None = None) -> int:
    """Entry point of the ``dither`` console script; returns the exit status.

    The statuses and messages are those of :func:`toolkit.cli.entry.main`.

    Parameters
    ----------
    argv : list of str, optional
        The command line without the program (default ``sys.argv[1:]``).

    Returns
    -------
    int
        The exit status.
    """
    return toolkit_main(argv, build=build_parser)


if __name__ == "__main__":
    raise SystemExit(main())
