"""The design document's file name is one to one with the axis's name: two axes never
replace each other's document (reports.build.document_stem)."""

from __future__ import annotations

import json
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
