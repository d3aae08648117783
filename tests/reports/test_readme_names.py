"""The document names the README shows for its own axis are the names the build gives
that axis at those rates (the build itself takes minutes, so its commands are not rerun
by the docs check)."""

from __future__ import annotations

import re
from pathlib import Path

from reports.build import document_name
from toolkit.core.units import MDEG
from toolkit.models.telescope import from_toml

ROOT = Path(__file__).resolve().parents[2]


def test_readme_document_names_are_the_builds(tmp_path, monkeypatch):
    text = (ROOT / "README.md").read_text()
    toml = re.search(r"<!-- docs-check file my-axis.toml -->\n```toml\n(.*?)```", text, re.S)
    assert toml, "the README's own axis file"
    monkeypatch.chdir(tmp_path)
    Path("my-axis.toml").write_text(toml.group(1))
    model = from_toml("my-axis.toml")
    shown = re.findall(r"^document: reports/out/(\S+)\.pdf$", text, re.M)
    assert shown == [document_name("my-axis.toml", model),
                     document_name("my-axis.toml", model, rate=0.2 * MDEG)]
