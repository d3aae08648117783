"""Write the performance page from the recorded benchmark results.

At the start of every build, ``docs/performance.md`` is generated from
``benchmarks/results/*.json`` (written by ``python -m benchmarks.run``, ``make bench``):
one section per benchmark with its description (the benchmark module's docstring), the
date and machine of the recorded run, its targets with the measured values, and every
recorded figure. Nothing on the page is typed by hand, so it cannot drift from the
recorded runs; the file is not kept in git.
"""

from __future__ import annotations

import ast
import json
import math
from pathlib import Path

PAGE = "performance.md"

HEADER = """\
# Performance

This page is generated at build time from the benchmark records in
`benchmarks/results/*.json`. Rerun the benchmarks with `make bench` (or
`python -m benchmarks.run NAME` for one of them) and rebuild the documentation with
`make docs` to refresh it. Times are wall-clock unless a figure says CPU; they were
measured on the machine named in each section, and absolute times move with the load
on that machine, so the targets that matter are stated, where possible, as ratios
measured within one run.

"""


def _fmt(value) -> str:
    if isinstance(value, bool):
        return "yes" if value else "no"
    if isinstance(value, int):
        return f"{value:,}" if abs(value) >= 10_000 else str(value)
    if isinstance(value, float):
        if not math.isfinite(value):
            return str(value)
        return f"{value:.4g}"
    if value is None:
        return "none"
    return str(value).replace("|", "\\|")


def _table(header: list[str], rows: list[list[str]]) -> str:
    lines = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    lines += ["| " + " | ".join(row) + " |" for row in rows]
    return "\n".join(lines) + "\n"


def _description(bench: Path) -> str:
    if not bench.exists():
        return ""
    doc = ast.get_docstring(ast.parse(bench.read_text(encoding="utf-8"))) or ""
    if not doc:
        return ""
    return "```{eval-rst}\n" + doc + "\n```\n"


def _section(record: dict, bench_dir: Path) -> str:
    name = record.get("benchmark", "?")
    figures = record.get("figures", {})
    targets = record.get("targets", {})
    machine = record.get("machine", {})
    out = [f"## {name}\n"]
    out.append(
        f"Recorded {record.get('date', '?')} by `python -m benchmarks.run {name}` "
        f"(`benchmarks/bench_{name}.py`) with Python {machine.get('python', '?')} on "
        f"{machine.get('cpus', '?')} {machine.get('processor', '?')} cores; "
        f"all targets met: **{_fmt(bool(record.get('met')))}**.\n"
    )
    load = record.get("load")
    if load:
        out.append(
            f"Load of the machine (`os.getloadavg()`, 1/5/15-minute averages of runnable "
            f"processes): {' / '.join(_fmt(x) for x in load.get('start', []))} before the "
            f"run, {' / '.join(_fmt(x) for x in load.get('end', []))} after it.\n")
    missed = record.get("missed")
    if missed:
        out.append("Missed targets:\n\n" + "".join(f"- {_fmt(m)}\n" for m in missed))
    out.append(_description(bench_dir / f"bench_{name}.py"))
    if targets:
        rows = [[f"`{k}`", _fmt(figures.get(k, "not measured")), f"{t}"] for k, t in
                targets.items()]
        out.append("Targets:\n\n" + _table(["figure", "measured", "target"], rows))
    scalars = {k: v for k, v in figures.items() if not isinstance(v, (list, dict))}
    if scalars:
        rows = [[f"`{k}`", _fmt(v)] for k, v in scalars.items()]
        out.append("Every recorded figure:\n\n" + _table(["figure", "value"], rows))
    for key, value in figures.items():
        if isinstance(value, list) and value and all(isinstance(r, dict) for r in value):
            cols = list(dict.fromkeys(c for r in value for c in r))
            rows = [[_fmt(r.get(c, "")) for c in cols] for r in value]
            out.append(f"Recorded table `{key}`:\n\n" + _table([f"`{c}`" for c in cols], rows))
    return "\n".join(out)


def render(results_dir: Path, bench_dir: Path) -> str:
    """The performance page, as MyST Markdown, from every ``*.json`` in `results_dir`."""
    files = sorted(results_dir.glob("*.json"))
    if not files:
        return HEADER + "No benchmark results are recorded yet: run `make bench`.\n"
    parts = [HEADER]
    for path in files:
        record = json.loads(path.read_text(encoding="utf-8"))
        parts.append(_section(record, bench_dir))
    return "\n".join(parts)


def _generate(app) -> None:
    root = Path(app.srcdir).parent
    text = render(root / "benchmarks" / "results", root / "benchmarks")
    target = Path(app.srcdir) / PAGE
    if not target.exists() or target.read_text(encoding="utf-8") != text:
        target.write_text(text, encoding="utf-8")


def setup(app):
    app.connect("builder-inited", _generate)
    return {"version": "1", "parallel_read_safe": True}
