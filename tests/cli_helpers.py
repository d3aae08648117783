"""Helpers for the command-line tests: run the installed ``dither`` command's main
(:func:`reports.cli.main`: the toolkit's subcommands and ``report``) in-process, check
errors."""

from __future__ import annotations

from reports import cli


def run_main(argv, capsys):
    """Call ``main(argv)`` in-process; return (status, stdout, stderr)."""
    try:
        status = cli.main(argv)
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
