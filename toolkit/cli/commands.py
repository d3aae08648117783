"""The ``dither`` command line of the toolkit.

Subcommands (each with ``--help``)::

    dither select       the chosen dither for a tracking rate, with its reasoning
    dither limit-cycle  the predicted friction limit cycle at a rate (exact and DF)
    dither simulate     one reference simulation, written as CSV or NPZ (+ PNG plot)
    dither sweep        a grid or Monte Carlo study on the reference simulator (CSV)
    dither calibrate    fit named parameters of an axis file to measured numbers
    dither identify     identify the friction from the axis's own logs
    dither config       check an axis file (``config check --config FILE``) or write one
                        (``config template``)

The installed ``dither`` command (:func:`reports.cli.main`) is this command line with one
more subcommand, ``dither report`` (the design PDF, built by :mod:`reports`, which stands
on the toolkit); ``python -m toolkit`` runs the toolkit's subcommands alone.

Every subcommand uses the built-in GBT-like model unless ``--config model.toml`` names a
model of the user's. Quantities carry their unit (``--rate 0.3mdeg/s``,
``--amplitude 0.18deg/s``, ``--frequency 30Hz``, ``--duration 40s``); ``--json`` prints
one JSON object (SI values, with a ``units`` map) instead of text.

Exit status: 0 on success, including a decided verdict that no dither is feasible
(``dither select`` then names the conflicting constraints and the options that relax
them; ``--json`` says ``"verdict": "infeasible"``); 2 on bad input (unknown unit or
option, a value out of range, a missing or malformed configuration, an unwritable
output path, ...), with one line on stderr naming the option or key; 1 on any other
failure (a run that diverged, a resource limit, a bug), also one line (``--traceback``
for the details); 130 when interrupted. Warnings and dask logs stay off stderr unless
``--verbose``.

Imports are lazy so that ``dither select`` starts fast: matplotlib only when plotting,
sympy never.

The pieces: :mod:`toolkit.cli.argtypes` (the option types), :mod:`toolkit.cli.parser`
(the parser, one function per subcommand), :mod:`toolkit.cli.entry` (:func:`main`, the
exit statuses), :mod:`toolkit.cli.output` (text, JSON and files), and the runners of the
subcommands, :mod:`toolkit.cli.design`, :mod:`toolkit.cli.simulate`,
:mod:`toolkit.cli.sweep` and :mod:`toolkit.cli.axisfile`.
"""

from __future__ import annotations

from toolkit.cli.entry import main
from toolkit.cli.parser import build_parser
from toolkit.errors import UsageError

__all__ = ["main", "build_parser", "UsageError"]


if __name__ == "__main__":
    raise SystemExit(main())
