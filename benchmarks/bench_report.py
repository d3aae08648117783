"""The design document built twice in the same run: cold (an empty cache) and warm (the
second build, nothing changed), as ``make report`` builds it.

- ``cold_s``: ``python -m reports.build --out <empty folder>``, a fresh process: every
  run, analysis, derivation and figure computed (numba's compiled kernels loaded from
  the installation's cache);
- ``warm_s``: the same command again in a fresh process: the cache serves the runs, the
  analyses, the derivations and the figures' SVG;
- ``warm_over_cold``: their ratio; ``warm_hits``, ``warm_computed``: the cache's use of
  the warm build (from its last line);
- ``same_text``: whether the warm PDF's text is the cold one's (the build date's line
  left out).

``BENCH_REPORT_QUICK=1`` builds the ``--quick`` document instead (a minute cold rather
than several). Targets: the warm build under 4 s (an absolute bound, the one ``make
report`` is held to; on a loaded machine read it with the load recorded) and under a
tenth of the cold one.
"""

from __future__ import annotations

import os
import re
import subprocess
import sys
import tempfile
import time
import unicodedata
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent

TARGETS = {"warm_s": ("<", 4.0),  # absolute: the bound make report is held to
           "warm_over_cold": ("<", 0.1)}

#: the build's date and time, the one thing of the document that changes between builds
_DATE = re.compile(r"\d{4}-\d{2}-\d{2} \d{2}:\d{2}(:\d{2})? UTC")


def _build(out: Path, quick: bool) -> tuple[float, str]:
    cmd = [sys.executable, "-m", "reports.build", "--out", str(out)]
    if quick:
        cmd.append("--quick")
    t0 = time.perf_counter()
    done = subprocess.run(cmd, cwd=ROOT, capture_output=True, text=True, check=True)
    return time.perf_counter() - t0, done.stdout


def pdf_text(path: Path) -> str:
    """The text of a PDF, the build's date left out (what two builds must share).

    Parameters
    ----------
    path : pathlib.Path
        The PDF.

    Returns
    -------
    str
        Its text, NFKC-normalised.
    """
    import pypdf

    text = "\n".join(p.extract_text() for p in pypdf.PdfReader(path).pages)
    return _DATE.sub("<date>", unicodedata.normalize("NFKC", text))


def run() -> dict:
    quick = os.environ.get("BENCH_REPORT_QUICK") == "1"
    figures: dict = {"document": "quick" if quick else "full",
                     "load_average_1min_at_start": round(os.getloadavg()[0], 2)}
    with tempfile.TemporaryDirectory(prefix="bench-report-") as tmp:
        out = Path(tmp) / "out"
        cold, _ = _build(out, quick)
        pdf = next(out.glob("*.pdf"))
        cold_text = pdf_text(pdf)
        warm, log = _build(out, quick)
        warm_text = pdf_text(next(out.glob("*.pdf")))
    use = re.search(r"cache: (\d+) hits, (\d+) computed", log)
    figures.update(cold_s=round(cold, 2), warm_s=round(warm, 2),
                   warm_over_cold=round(warm / cold, 4),
                   warm_hits=int(use.group(1)) if use else -1,
                   warm_computed=int(use.group(2)) if use else -1,
                   same_text=cold_text == warm_text,
                   load_average_1min_at_end=round(os.getloadavg()[0], 2))
    print(f"report ({figures['document']}): cold {cold:.1f} s, warm {warm:.2f} s "
          f"({figures['warm_over_cold']:.3f} of cold; cache {figures['warm_hits']} hits, "
          f"{figures['warm_computed']} computed); same text: {figures['same_text']}")
    return figures


if __name__ == "__main__":
    print(run())
