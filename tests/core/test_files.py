"""One atomic write and one code identity serve the sweep cache, the report cache and the
benchmark records (toolkit.core.files)."""

from __future__ import annotations

import pytest

from reports import cache as rc
from toolkit.core import files as _files
from toolkit.studies import sweeps as sweep


@pytest.fixture
def tree(tmp_path, monkeypatch):
    """A checkout of three small packages, with a module nested in a subpackage."""
    for rel in ("toolkit/__init__.py", "toolkit/sub/plant.py", "theory/a.py",
                "reports/b.py"):
        path = tmp_path / rel
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(f"# {rel}\n")
    monkeypatch.setattr(_files, "ROOT", tmp_path)
    _files.code_identity.cache_clear()
    yield tmp_path
    _files.code_identity.cache_clear()


def test_every_source_is_part_of_the_identity(tree):
    before = _files.code_identity()
    # a module no hand-kept list names (the sweep's list once omitted plant.py)
    (tree / "toolkit/sub/plant.py").write_text("# edited\n")
    _files.code_identity.cache_clear()
    edited = _files.code_identity()
    assert edited != before
    (tree / "toolkit/new.py").write_text("")  # an added module counts too
    _files.code_identity.cache_clear()
    assert _files.code_identity() not in (before, edited)


def test_sweep_and_report_caches_share_the_function(tree):
    own = sweep.code_digest()
    assert own == _files.code_identity(packages=("toolkit", "theory"))
    # the report's adds reports/: an edit there changes it, not the sweep's
    report = rc.code_identity()
    (tree / "reports/b.py").write_text("# edited\n")
    _files.code_identity.cache_clear()
    assert rc.code_identity() != report and sweep.code_digest() == own


def test_atomic_write_replaces_whole_files_only(tmp_path):
    target = tmp_path / "record.json"
    _files.atomic_write(target, "one")
    _files.atomic_write(target, b"two")
    assert target.read_bytes() == b"two"
    with pytest.raises(TypeError):
        _files.atomic_write(target, 12345)  # not text: fails half way
    assert target.read_bytes() == b"two"
    assert [p.name for p in tmp_path.iterdir()] == ["record.json"]
    # the sweep's and the report cache's writes are this function
    assert sweep.atomic_write is _files.atomic_write is rc.atomic_write
