"""Rewrite the outputs shown in the documentation with what the commands print now.

``python -m tests.docs_update [PAGE ...]`` runs each page's commands as
:mod:`tests.docs_check` does and, where a shown output no longer matches, replaces each
shown line by the printed line of the same shape (the same text between the numbers),
keeping the page's abridgements (``...``); a line whose shape changed is replaced by the
printed line that starts with the same word. A shown output without abridgement whose
shape changed is replaced whole. A line whose shape is no longer printed is left alone
and reported, for the page's author to rewrite by hand; so is the prose around an
output, which this tool never reads. The test (tests/test_docs_outputs.py) stays the
judge: run it after this.
"""

from __future__ import annotations

import contextlib
import io
import os
import sys
import tempfile
from pathlib import Path

from tests import docs_check as dc


class _Capture:
    """What ``capsys`` gives :func:`docs_check.run_command`: the output since the last
    read."""

    def __init__(self) -> None:
        self.out, self.err = io.StringIO(), io.StringIO()

    def readouterr(self) -> tuple[str, str]:
        out, err = self.out.getvalue(), self.err.getvalue()
        self.out.seek(0)
        self.out.truncate()
        self.err.seek(0)
        self.err.truncate()
        return out, err


def _shape(line: str) -> str:
    return dc._NUM.sub("#", " ".join(line.split()))


def updated(shown: list[str], printed: list[str]) -> tuple[list[str], list[str]]:
    """The shown lines brought up to date from the printed ones, and the shown lines that
    found no printed line of their shape."""
    if not any(s.strip() == "..." for s in shown):
        if [_shape(s) for s in shown] != [_shape(p) for p in printed]:
            return list(printed), []
    out, lost, j = [], [], 0
    for s in shown:
        if s.strip() == "...":
            out.append(s)
            continue
        k = next((k for k in range(j, len(printed)) if _shape(printed[k]) == _shape(s)), None)
        if k is None and s.split():  # the same line grown a column or lost one
            k = next((k for k in range(j, len(printed))
                      if printed[k].split()[:1] == s.split()[:1]), None)
        if k is None:
            out.append(s)
            lost.append(s)
            continue
        indent = s[: len(s) - len(s.lstrip())]
        out.append(indent + printed[k].strip() if printed[k].strip() else printed[k])
        j = k + 1
    return out, lost


def update_page(path: Path) -> list[str]:
    """Run one page and rewrite its stale outputs; the messages for what it could not."""
    page = dc.read_page(path)
    lines = path.read_text().splitlines()
    notes: list[str] = []
    cap = _Capture()
    replacements: list[tuple[int, int, list[str]]] = []
    with tempfile.TemporaryDirectory() as tmp:
        folder = Path(tmp)
        here = Path.cwd()
        try:
            for step in page.steps:
                if step.kind == "file":
                    (folder / step.name).write_text(step.text)
                    continue
                if step.kind == "setup":
                    dc.SETUPS[step.name](folder)
                    continue
                block = step.block
                if block.skip:
                    continue
                os.chdir(dc.ROOT if block.cwd_root else folder)
                for cmd in block.commands:
                    if not cmd.runs:
                        continue
                    with contextlib.redirect_stdout(cap.out), contextlib.redirect_stderr(cap.err):
                        printed = dc.run_command(cmd, folder, cap)[0]
                    shown = [dc.normalise(s) for s in cmd.shown]
                    if not shown or dc.output_matches(shown, printed):
                        continue
                    new, lost = updated(cmd.shown, printed)
                    replacements.append((cmd.line, len(cmd.shown), new))
                    for s in lost:
                        notes.append(f"{path}:{cmd.line}: $ {cmd.text}: no printed line "
                                     f"like {s.strip()!r}")
        finally:
            os.chdir(here)
    for first, count, new in sorted(replacements, reverse=True):
        lines[first:first + count] = new  # cmd.line is 1-based: its output starts there
    path.write_text("\n".join(lines) + "\n")
    return notes


def main(argv: list[str]) -> int:
    pages = [Path(a).resolve() for a in argv] or dc.PAGES
    notes = []
    for p in pages:
        notes += update_page(p)
        print(f"checked {p.relative_to(dc.ROOT)}")
    for n in notes:
        print(n)
    return 1 if notes else 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
