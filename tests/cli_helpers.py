"""Helpers for the command-line tests: run the installed ``dither`` command's main
(:func:`reports.cli.main`: the toolkit's subcommands and ``report``) in-process, check
errors."""

from __future__ import annotations

from reports import cli
from toolkit.cli.entry import main as toolkit_main

#: the parser of the installed command, as the module defines it (a test may replace it)
_BUILD = cli.build_parser
#: its parsers, by the subcommand whose options they hold: a parse leaves a parser as it
#: was, and each of the several hundred in-process runs would otherwise build its own
_PARSERS: dict = {}


def _build(*, only=None):
    build = cli.build_parser
    if build is not _BUILD:  # a test's own parser: built anew each time, never kept
        return build(only=only)
    if only not in _PARSERS:
        _PARSERS[only] = build(only=only)
    return _PARSERS[only]


def run_main(argv, capsys):
    """Call ``main(argv)`` in-process (:func:`reports.cli.main`, its parsers built once
    per subcommand); return (status, stdout, stderr)."""
    try:
        status = toolkit_main(argv, build=_build)
    except SystemExit as exc:  # only --help / --version exit this way
        status = exc.code
    out, err = capsys.readouterr()
    return status, out, err


def assert_usage_error(status, out, err, *names):
    """Exit status 2, one line on stderr naming each of ``names``, no traceback, no output."""
    assert status == 2, (status, err)
    lines = err.strip().splitlines()
    assert len(lines) == 1, err
    assert "Traceback" not in err
    for name in names:
        assert name in lines[0], (name, lines[0])
    assert out == ""
