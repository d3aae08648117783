"""Every command output shown in the documentation is what the command prints now: the
``$ dither ...`` lines of README.md, docs/*.md and docs/guide/*.md are run again and compared with
the lines shown after them (tests/docs_check.py says how)."""

from __future__ import annotations

import pytest

from tests import docs_check as dc

PAGES = {str(p.relative_to(dc.ROOT)): dc.read_page(p) for p in dc.PAGES}
#: pages with outputs known to be stale, which their own change is to rerun: an expected
#: failure, strict, so that the page passing (rerun) fails here until the entry goes
KNOWN_STALE = {}
#: the pages that show at least one command run here
RUN_PAGES = sorted(k for k, p in PAGES.items()
                   if any(c.runs and c.shown for b in p.blocks if not b.skip
                          for c in b.commands))


def test_the_checker_reads_abridged_outputs_and_tolerates_only_the_last_digit():
    shown = ["tracking at 0.3 mdeg/s", "...", "  p-p cross-elevation error   1.318 mdeg"]
    printed = ["tracking at 0.3 mdeg/s", "exact: limit cycle", "x",
               "  p-p cross-elevation error    1.319 mdeg"]
    assert dc.output_matches(shown, printed)
    assert not dc.output_matches(shown, printed[:-1] + ["  p-p cross-elevation error 1.321 mdeg"])
    assert not dc.output_matches(shown, printed + ["one line more"])
    # the stale output of the own-axis guide: another count and another modulus
    assert not dc.line_matches("the 8-event cycle has a multiplier of modulus 25.1 > 1",
                               "the 2-event cycle has a multiplier of modulus 2.15 > 1")
    assert dc.line_matches("modulus 25.1 > 1", "modulus 25.2 > 1")
    assert not dc.line_matches("modulus 25.1 > 1", "modulus 25.3 > 1")
    assert not dc.line_matches("period 21.54 s", "period 21.54 ms")
    assert not dc.line_matches("1e+06 kg", "2.1e+06 kg")  # one digit shown: one unit


def test_every_shown_command_is_run_or_marked():
    """Nothing shown escapes the check silently: each command with output shown is a
    ``dither`` command (run) or stands in a block marked skip with its reason; the
    commands of every page are found."""
    unmarked = [f"{k}:{c.line}: $ {c.text}" for k, p in PAGES.items() for b in p.blocks
                if not b.skip for c in b.commands if c.shown and not c.runs]
    assert unmarked == []
    counted = sum(len(b.commands) for p in PAGES.values() for b in p.blocks)
    assert counted >= 40 and {"README.md", "docs/guide/own-axis.md"} <= set(RUN_PAGES)
    for page in PAGES.values():
        for step in page.steps:
            if step.kind == "setup":
                assert step.name in dc.SETUPS, step.name


def test_a_stale_output_is_found(tmp_path, capsys, monkeypatch):
    """A page whose command prints what it shows passes; the same page with the output
    changed (a number, a word) fails, naming the page's line and what is printed now."""
    good = ("Text.\n\n<!-- docs-check file axis.toml\nbase = \"gbt\"\n[parameters]\n"
            "elevation = 45\n-->\n```console\n$ dither simulate --config missing.toml\n"
            "dither simulate: error: argument --config: no such file 'missing.toml'\n"
            "$ dither select --config axis.toml   # a bare angle\n"
            "dither select: error: --config axis.toml: elevation = 45: a bare number is not "
            "read for an angle (rad, deg, mdeg, arcsec), which needs its unit; write, e.g., "
            "elevation = \"45 deg\" (degrees) or \"45 rad\" (radians)\n```\n")
    docs = tmp_path / "docs"
    docs.mkdir()
    for text, stale in ((good, False), (good.replace("no such file", "no file"), True),
                        (good.replace("45 rad", "0.785 rad"), True)):
        page = docs / "page.md"
        page.write_text(text)
        work = tmp_path / f"run{stale}{len(text)}"
        work.mkdir()
        problems = dc.check_page(dc.read_page(page), work, capsys, monkeypatch)
        assert bool(problems) == stale, problems
        if stale:
            assert problems[0].startswith(f"{page}:") and "--- printed now" in problems[0]


def _page_param(name):
    if name in KNOWN_STALE:
        return pytest.param(name, marks=pytest.mark.xfail(strict=True,
                                                          reason=KNOWN_STALE[name]))
    return name


@pytest.mark.slow
@pytest.mark.parametrize("name", [_page_param(n) for n in RUN_PAGES])
def test_shown_outputs_are_what_the_commands_print(name, tmp_path, capsys, monkeypatch):
    """Run every command of the page in a fresh folder (its files from the page's
    markers) and compare; the report lists each stale output with what it prints now."""
    problems = dc.check_page(PAGES[name], tmp_path, capsys, monkeypatch)
    assert not problems, "\n\n".join(problems)
