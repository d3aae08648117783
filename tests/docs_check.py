"""The commands shown in the documentation (README.md, docs/*.md, docs/guide/*.md), read
from its pages and run again, so that no output shown there can go stale
(tests/test_docs_outputs.py).

A page shows a command as a line ``$ dither ...`` in a fenced block (``console``,
``text``, ``shell``), followed by what it printed, up to the next ``$`` line or the end of
the block. Each such command is run again, in the order of the page, in one temporary
folder per page, and what it prints (stderr, then stdout: a warning or a note comes
before the output it concerns) must match what the page shows:

- a line ``...`` stands for any number of lines (the page abridges the output);
- runs of spaces count as one (the columns of a table move with its numbers);
- each number may differ from the one shown by one unit in its last digit shown, so a
  rounding that flips on another machine passes and any real change does not;
- the normalisations of :data:`NORMALISE` apply to both (the package's folder, the memory
  and the CPUs of the machine).

A command with no output shown is run too (it may write a file that a later one reads);
a command other than ``dither ...`` (``make report``, ``python -m ...``) is not run, and
must then show no output unless its block is marked ``skip``.

What a page's commands read is given by markers, HTML comments that the built pages do
not show:

- ``<!-- docs-check file NAME -->`` right before a fenced block: that block's text is
  written to ``NAME`` (a TOML block the reader is shown, used by the commands below it);
- ``<!-- docs-check file NAME`` followed by lines and ``-->``: those lines are written
  to ``NAME`` (a file the page only describes, as ``bad.toml`` in a ``# ...`` comment);
- ``<!-- docs-check setup NAME -->``: :data:`SETUPS` ``[NAME](folder)`` makes files
  too many or too large to write out (a chain of 1500 base files);
- ``<!-- docs-check cwd root -->`` right before a block: its commands run in the
  repository's root (a path relative to it is the point of the example);
- ``<!-- docs-check skip REASON -->`` right before a block: it is not run, for the
  reason given (listed by the fast test, so a skip stays visible).
"""

from __future__ import annotations

import math
import re
import shlex
import subprocess
import sys
from dataclasses import dataclass, field
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
DOCS = ROOT / "docs"

#: the pages whose commands are checked
PAGES = sorted([ROOT / "README.md", *DOCS.glob("*.md"), *(DOCS / "guide").glob("*.md")])

_FENCE = re.compile(r"^(`{3,}|~{3,})\s*\{?([\w-]*)\}?")
_MARK = re.compile(r"^<!--\s*docs-check\s+(file|setup|cwd|skip)\s+(.*?)\s*(-->)?\s*$")
_SHELL = ("console", "text", "shell", "sh", "bash", "")


@dataclass
class Command:
    """One ``$`` line of a page and the output shown after it."""

    line: int
    text: str
    shown: list[str]

    @property
    def runs(self) -> bool:
        return self.text.startswith("dither ")


@dataclass
class Block:
    """A fenced block of commands, with the markers before it."""

    page: Path
    line: int
    commands: list[Command]
    cwd_root: bool = False
    skip: str | None = None


@dataclass
class Step:
    """What a page does, in order: write a file, run a setup, or run a block."""

    kind: str  # "file", "setup", "block"
    name: str = ""
    text: str = ""
    block: Block | None = None


@dataclass
class Page:
    path: Path
    steps: list[Step] = field(default_factory=list)

    @property
    def blocks(self) -> list[Block]:
        return [s.block for s in self.steps if s.kind == "block"]


def _commands(lines: list[str], first: int) -> list[Command]:
    out: list[Command] = []
    for i, ln in enumerate(lines):
        if ln.startswith("$ "):
            out.append(Command(first + i, _strip_comment(ln[2:].strip()), []))
        elif out:
            out[-1].shown.append(ln)
    for c in out:
        while c.shown and not c.shown[-1].strip():
            c.shown.pop()
    return out


def _strip_comment(cmd: str) -> str:
    """The command without a trailing shell comment (``  # 1000 structural modes``)."""
    m = re.search(r"\s+#\s.*$", cmd)
    if m and cmd.count('"', 0, m.start()) % 2 == 0 and cmd.count("'", 0, m.start()) % 2 == 0:
        return cmd[:m.start()]
    return cmd


def read_page(path: Path) -> Page:
    """The steps of one page (see the module docstring)."""
    lines = path.read_text().splitlines()
    page = Page(path)
    pending: dict = {}
    i = 0
    while i < len(lines):
        ln = lines[i]
        m = _MARK.match(ln.strip())
        if m:
            kind, arg, closed = m.group(1), m.group(2), m.group(3)
            if kind == "file" and not closed:  # a hidden file, up to the closing -->
                body = []
                i += 1
                while lines[i].strip() != "-->":
                    body.append(lines[i])
                    i += 1
                page.steps.append(Step("file", arg, "\n".join(body) + "\n"))
            elif kind == "setup":
                page.steps.append(Step("setup", arg))
            else:
                pending[kind] = arg
            i += 1
            continue
        f = _FENCE.match(ln)
        if f:
            fence, info = f.group(1), f.group(2)
            j = i + 1
            while j < len(lines) and not lines[j].startswith(fence):
                j += 1
            body = lines[i + 1:j]
            if "file" in pending:
                page.steps.append(Step("file", pending.pop("file"), "\n".join(body) + "\n"))
            elif info in _SHELL and any(b.startswith("$ ") for b in body):
                block = Block(path, i + 1, _commands(body, i + 2),
                              cwd_root=pending.pop("cwd", None) == "root",
                              skip=pending.pop("skip", None))
                page.steps.append(Step("block", block=block))
            pending.clear()
            i = j + 1
            continue
        i += 1
    return page


# ----------------------------------------------------------------------------- matching

#: (pattern, replacement) applied to the shown and the printed text alike: what depends
#: on the machine or the folder, never on the toolkit's numbers
NORMALISE = [
    (re.compile(r"[\d.]+ [KMGT]iB \(half of the memory available now\)"),
     "<SIZE> (half of the memory available now)"),
    (re.compile(r"must be <= \d+ \(the limit of local worker processes: 4 per CPU, "
                r"\d+ CPUs?\)"),
     "must be <= <N> (the limit of local worker processes: 4 per CPU, <CPUS>)"),
    (re.compile(r"\b(in|took) \d+(\.\d+)? (s|ms|min)\b"), r"\1 <TIME>"),
]

_NUM = re.compile(r"(?<![\w.])[-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?(?![\w.])")


def normalise(text: str, folder: Path | None = None) -> str:
    import toolkit

    text = text.replace(str(Path(toolkit.__file__).resolve().parent), "/path/to/toolkit")
    if folder is not None:
        text = text.replace(str(folder.resolve()) + "/", "").replace(str(folder), ".")
    for pat, rep in NORMALISE:
        text = pat.sub(rep, text)
    return text


def _last_digit(token: str) -> float:
    mant, _, exp = token.lower().partition("e")
    decimals = len(mant.split(".")[1]) if "." in mant else 0
    return 10.0 ** (-decimals + (int(exp) if exp else 0))


def line_matches(shown: str, printed: str) -> bool:
    """One shown line against one printed line: equal text between the numbers (runs of
    spaces as one), each number within one unit of its last shown digit."""
    a, b = " ".join(shown.split()), " ".join(printed.split())
    if _NUM.sub("#", a) != _NUM.sub("#", b):
        return False
    for x, y in zip(_NUM.findall(a), _NUM.findall(b), strict=True):
        if x == y:
            continue
        fx, fy = float(x), float(y)
        if not (math.isfinite(fx) and math.isfinite(fy)):
            return False
        if abs(fx - fy) > 1.01 * _last_digit(x):
            return False
    return True


def output_matches(shown: list[str], printed: list[str]) -> bool:
    """The shown lines (``...`` for any lines) against the printed ones."""
    memo: dict = {}

    def match(i: int, j: int) -> bool:
        key = (i, j)
        if key in memo:
            return memo[key]
        if i == len(shown):
            ok = j == len(printed)
        elif shown[i].strip() == "...":
            ok = any(match(i + 1, k) for k in range(j, len(printed) + 1))
        else:
            ok = j < len(printed) and line_matches(shown[i], printed[j]) and match(i + 1, j + 1)
        memo[key] = ok
        return ok

    return match(0, 0)


# ----------------------------------------------------------------------------- running

def _chain_of_bases(folder: Path) -> None:
    """c0.toml on the built-in base, each c<k>.toml based on c<k-1>.toml, to c1499."""
    (folder / "c0.toml").write_text('name = "c0"\nbase = "gbt"\n')
    for k in range(1, 1500):
        (folder / f"c{k}.toml").write_text(f'name = "c{k}"\nbase = "c{k - 1}.toml"\n')


def _modes(n: int):
    """An axis file of ``n`` structural modes: ``big<n>.toml`` with every ``mode_*`` list,
    or for more than :data:`~toolkit.models.axisfile.MAX_MODES` ``big.toml`` with the
    frequencies alone (refused on its length before the rest matters)."""
    def make(folder: Path) -> None:
        if n > 1000:
            freqs = ", ".join(["1.2"] * n)
            (folder / "big.toml").write_text(f'name = "{n} modes"\nbase = "gbt"\n'
                                             f"[parameters]\nmode_frequency = [{freqs}]\n")
            return
        freqs = ", ".join(f"{1.2 + 0.001 * k:.4f}" for k in range(n))
        ones = ", ".join(["0.02"] * n)
        gains = ", ".join(["0.01"] * n)
        (folder / f"big{n}.toml").write_text(
            f'name = "{n} modes"\nbase = "gbt"\n[parameters]\n'
            f"mode_frequency = [{freqs}]\nmode_damping = [{ones}]\n"
            f"mode_participation = [{gains}]\nmode_encoder_gain = [{gains}]\n"
            f"mode_cross_elevation_gain = [{gains}]\nmode_elevation_gain = [{gains}]\n")
    return make


def _example_logs(folder: Path) -> None:
    """The worked example's axis file and logs (docs/examples/logs), as a reader who
    changed into that folder has them."""
    import shutil

    for f in (ROOT / "docs" / "examples" / "logs").iterdir():
        if f.suffix in (".toml", ".csv"):
            shutil.copy(f, folder / f.name)


#: the setups a page may name (``<!-- docs-check setup NAME -->``)
SETUPS = {"chain-of-bases": _chain_of_bases, "modes-1000": _modes(1000),
          "modes-30000": _modes(30000), "example-logs": _example_logs}


def run_command(cmd: Command, folder: Path, capsys) -> list[str]:
    """Run one ``dither`` command (a pipe into ``python`` too) in ``folder``; its lines,
    normalised, stderr first (warnings and notes, said before the output they concern;
    an error, said alone), as the only candidate (a list, for other orders)."""
    from reports import cli

    tokens = shlex.split(cmd.text)
    right = None
    if "|" in tokens:
        k = tokens.index("|")
        tokens, right = tokens[:k], tokens[k + 1:]
    capsys.readouterr()
    try:
        cli.main(tokens[1:])
    except SystemExit:  # --help, --version
        pass
    out, err = capsys.readouterr()
    if right is not None:
        if right[0] == "python":
            right[0] = sys.executable
        proc = subprocess.run(right, input=out, capture_output=True, text=True, cwd=folder,
                              timeout=60)
        out, err = proc.stdout, err + proc.stderr
    return [normalise(err + out, folder).splitlines()]


def check_page(page: Page, folder: Path, capsys, monkeypatch) -> list[str]:
    """Run the steps of a page in ``folder``; the mismatches, one message each."""
    problems = []
    for step in page.steps:
        if step.kind == "file":
            (folder / step.name).write_text(step.text)
            continue
        if step.kind == "setup":
            SETUPS[step.name](folder)
            continue
        block = step.block
        if block.skip:
            continue
        monkeypatch.chdir(ROOT if block.cwd_root else folder)
        for cmd in block.commands:
            if not cmd.runs:
                continue
            candidates = run_command(cmd, folder, capsys)
            shown = [normalise(s) for s in cmd.shown]
            if not shown:
                continue
            if not any(output_matches(shown, c) for c in candidates):
                where = (page.path.relative_to(ROOT) if page.path.is_relative_to(ROOT)
                         else page.path)
                problems.append(f"{where}:{cmd.line}: $ {cmd.text}\n"
                                f"--- shown\n" + "\n".join(cmd.shown)
                                + "\n--- printed now\n" + "\n".join(candidates[0]))
    return problems
