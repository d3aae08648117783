"""The ``dither`` command line of the toolkit (:mod:`toolkit.cli.commands`)."""

from toolkit.cli.commands import UsageError, build_parser, main

__all__ = ["main", "build_parser", "UsageError"]
