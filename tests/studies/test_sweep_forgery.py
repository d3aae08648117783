"""A sweep cache record edited by someone without the user's cache key is never used:
neither with its old SHA-256 recomputed nor signed under another key; the case is
computed again, its number is the true one and a warning names the file."""

from __future__ import annotations

import hashlib
import json
import warnings

import pytest

from tests.sweep_helpers import CountingExecutor
from toolkit.core.units import MDEG
from toolkit.studies import sweeps as sw

RUN = {"duration": 2.0, "dt": 1e-3, "window": (1.0, 2.0)}
GRID = {"rate": [0.3 * MDEG]}


@pytest.fixture(autouse=True)
def _key_file(tmp_path_factory, monkeypatch):
    monkeypatch.setenv("DITHER_TOOLKIT_KEY_FILE",
                       str(tmp_path_factory.mktemp("config") / "cache.key"))


def _sweep(model, cache):
    ex = CountingExecutor()
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        table = sw.sweep(model, grid=GRID, executor=ex, cache_dir=cache, **RUN)
    notes = [str(w.message) for w in caught if issubclass(w.category, sw.CacheRecordWarning)]
    return table, ex.cases, notes


def _forge(path):
    """Halve the cross-elevation error (a plausible, better number) and redo the
    checksum as a forger would: the plain SHA-256 of key, case and statistics."""
    rec = json.loads(path.read_text())
    rec["stats"]["max_xel"] *= 0.5
    text = json.dumps({"key": rec["key"], "case": rec["case"], "stats": rec["stats"]},
                      sort_keys=True, allow_nan=False)
    rec["sha256"] = rec["hmac"] = hashlib.sha256(text.encode()).hexdigest()
    path.write_text(json.dumps(rec))
    return rec["stats"]["max_xel"]


def test_a_forged_statistic_with_its_checksum_redone_is_not_used(model, tmp_path):
    fresh, n, notes = _sweep(model, tmp_path)
    assert n == 1 and not notes
    (record,) = tmp_path.iterdir()
    forged = _forge(record)
    again, n, notes = _sweep(model, tmp_path)
    assert n == 1  # recomputed
    assert again.rows == fresh.rows and again.rows[0]["max_xel"] != forged
    assert len(notes) == 1 and record.name in notes[0] and "not authenticated" in notes[0]
    third, n, notes = _sweep(model, tmp_path)  # the true record replaced the forged one
    assert n == 0 and not notes and third.rows == fresh.rows


def test_a_record_written_under_another_key_is_not_used(model, tmp_path, monkeypatch):
    fresh, _, _ = _sweep(model, tmp_path)
    monkeypatch.setenv("DITHER_TOOLKIT_KEY_FILE", str(tmp_path.parent / "another.key"))
    again, n, notes = _sweep(model, tmp_path)
    assert n == 1 and again.rows == fresh.rows
    assert len(notes) == 1 and "another key" in notes[0]


def test_without_a_usable_key_nothing_is_cached_and_the_sweep_runs(model, tmp_path,
                                                                   monkeypatch):
    blocker = tmp_path / "not-a-folder"
    blocker.write_text("")
    monkeypatch.setenv("DITHER_TOOLKIT_KEY_FILE", str(blocker / "cache.key"))
    cache = tmp_path / "cache"
    table, n, notes = _sweep(model, cache)
    assert n == 1 and len(table) == 1
    assert notes and all("cannot be created" in m for m in notes)
    assert not list(cache.iterdir())
