"""The design document's file name is one to one with the axis's name: two axes never
replace each other's document (reports.build.document_stem)."""

from __future__ import annotations

import json
import math
import re

import pytest

from reports import build as rb

#: names whose slugs coincide, or that leave no slug at all
NAMES = ["Axis A", "axis-a", "axis a", "AXIS-A", "axis--a", "axis_a", "..", ".", "-",
         "望远镜方位轴", "望远镜俯仰轴", "Ωmega", "omega", "axis", " ", "dither-design",
         "dither design", "Dither Design", "x", "x.failed", "x.figures", "a" * 80, "a" * 81,
         "a" * 80 + "b", "axis-a-1a2b3c4d", "gbt-70m", "gbt 70m", "70-m azimuth"]


def _stem(tmp_path, name: str) -> str:
    cfg = tmp_path / "axis.toml"
    cfg.write_text(f"name = {json.dumps(name)}\nbase = \"gbt\"\n")  # a TOML basic string
    return rb.document_stem(cfg, type("Model", (), {"name": name})())


@pytest.mark.parametrize("a, b", [("Axis A", "axis-a"), ("..", "望远镜方位轴"),
                                  ("..", "."), ("望远镜方位轴", "望远镜俯仰轴")])
def test_names_that_slug_alike_get_different_documents(tmp_path, a, b):
    assert rb.slug(a) == rb.slug(b)  # the slug alone would give one file
    assert _stem(tmp_path, a) != _stem(tmp_path, b)


def test_every_name_has_its_own_document(tmp_path):
    stems = {name: _stem(tmp_path, name) for name in NAMES}
    assert len(set(stems.values())) == len(NAMES), stems
    for name, stem in stems.items():
        # a plain file name: never empty, no folder, not the built-in model's, short
        assert stem and re.fullmatch(r"[a-z0-9][a-z0-9.\-]*", stem), (name, stem)
        assert stem != rb.BUILT_IN_STEM and len(stem.encode()) <= 100, (name, stem)
        # nor one of another document's companion files
        assert not stem.endswith((".failed", ".figures")), (name, stem)


def test_a_name_that_is_its_own_slug_is_the_file_name(tmp_path):
    assert _stem(tmp_path, "axis-a") == "axis-a"
    assert _stem(tmp_path, "gbt-70m") == "gbt-70m"
    assert _stem(tmp_path, "Axis A").startswith("axis-a-")  # + a hash of "Axis A"
    assert _stem(tmp_path, "..").startswith("axis-")
    assert rb.document_stem(None) == rb.BUILT_IN_STEM == "dither-design"


def test_the_stem_is_stable(tmp_path):
    # the same name always gives the same document (a rebuild replaces its own)
    assert _stem(tmp_path, "Axis A") == _stem(tmp_path, "Axis A") == "axis-a-f304e2bd"
    cfg = tmp_path / "axis.toml"
    cfg.write_text('name = "Axis A"\n')
    assert rb.document_stem(cfg) == "axis-a-f304e2bd"  # read from the file, unbuilt


def test_the_rate_and_a_quick_build_are_in_the_name(tmp_path):
    from toolkit.core.units import MDEG

    cfg = tmp_path / "axis.toml"
    cfg.write_text('name = "axis-a"\nbase = "gbt"\n')
    # the default rate keeps the axis's name; another rate, or a quick build, adds a tag
    assert rb.document_name(None) == rb.document_name(None, rate=0.3 * MDEG) == "dither-design"
    assert rb.document_name(None, rate=1.0 * MDEG) == "dither-design_1mdeg-s"
    assert rb.document_name(cfg, rate=0.2 * MDEG) == "axis-a_0.2mdeg-s"
    assert rb.document_name(cfg, rate=0.2 * MDEG, quick=True) == "axis-a_0.2mdeg-s_quick"
    assert rb.document_name(cfg, quick=True) == "axis-a_quick"
    # 1.08 arcsec/s is 0.3 mdeg/s: the same document, however the rate was written
    assert rb.document_name(cfg, rate=1.08 / 3600 * math.pi / 180) == "axis-a"


def test_two_rates_never_share_a_document(tmp_path):
    from toolkit.core.units import MDEG

    cfg = tmp_path / "axis.toml"
    cfg.write_text('name = "axis-a"\nbase = "gbt"\n')
    rates = [0.1, 0.2, 0.3, 0.30001, 0.3000001, 1.0, 1e-5, 1.25, 123456.7, 2e6, 0.1 + 1e-8]
    names = [rb.document_name(cfg, rate=r * MDEG) for r in rates]
    assert len(set(names)) == len(names), names
    for name in names:  # still a plain file name, and never an axis's stem
        assert re.fullmatch(r"[a-z0-9][a-z0-9.\-]*(_[0-9.e\-]+mdeg-s)?", name), name
    # a name's stem never holds "_": an axis whose name looks like a tag keeps its own
    cfg.write_text('name = "axis-a_0.2mdeg-s"\nbase = "gbt"\n')
    assert rb.document_name(cfg) != "axis-a_0.2mdeg-s"
