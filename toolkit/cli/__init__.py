"""The ``dither`` command line."""

from toolkit.cli.commands import UsageError, build_parser, main  # noqa: F401

__all__ = ["main", "build_parser", "UsageError"]
