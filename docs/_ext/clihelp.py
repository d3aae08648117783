"""The ``{cli-help}`` directive: the ``dither`` command's own ``--help``, at build time.

``{cli-help}`` alone prints ``dither --help`` and then, under a heading each, the help
of every subcommand the parser has; with an argument (``{cli-help} select``) it prints
that subcommand's help only. The text comes from the parser of the installed command,
:func:`reports.cli.build_parser` (the toolkit's subcommands and ``report``), while the
documentation is built, so the command-line reference cannot drift from the options the
command really has.
"""

from __future__ import annotations

import argparse
import os

from docutils import nodes
from sphinx.util.docutils import SphinxDirective


def _subparsers(parser) -> dict:
    for action in parser._actions:  # argparse keeps its subcommands here
        if isinstance(action, argparse._SubParsersAction):
            return dict(action.choices)
    return {}


def help_texts(width: int = 88) -> tuple[str, dict[str, str]]:
    """``dither --help`` and each subcommand's ``--help``, at `width` columns."""
    from reports.cli import build_parser

    old = os.environ.get("COLUMNS")
    os.environ["COLUMNS"] = str(width)
    try:
        parser = build_parser()
        subs = {name: p.format_help() for name, p in _subparsers(parser).items()}
        return parser.format_help(), subs
    finally:
        if old is None:
            os.environ.pop("COLUMNS", None)
        else:
            os.environ["COLUMNS"] = old


def _block(text: str):
    block = nodes.literal_block(text, text)
    block["language"] = "console"
    return block


class CliHelp(SphinxDirective):
    optional_arguments = 1
    has_content = False

    def run(self):
        top, subs = help_texts()
        if self.arguments:
            sub = self.arguments[0]
            if sub not in subs:
                raise self.error(f"cli-help: no subcommand {sub!r}; allowed: {sorted(subs)}")
            return [_block(f"$ dither {sub} --help\n{subs[sub]}")]
        out = [_block(f"$ dither --help\n{top}")]
        for name, text in subs.items():
            out.append(nodes.rubric(text=f"dither {name}"))
            out.append(_block(f"$ dither {name} --help\n{text}"))
        return out


def setup(app):
    app.add_directive("cli-help", CliHelp)
    return {"version": "1", "parallel_read_safe": True}
