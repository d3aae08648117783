"""The report's disk cache: keys follow the inputs, values survive a rebuild."""

from __future__ import annotations

import dataclasses

import control as ct
import numpy as np
import pytest

from reports.cache import Cache, CacheEntryWarning, fingerprint


@dataclasses.dataclass(frozen=True)
class Law:
    Tc: float
    Ts: float


def _plant(k=1.0):
    return ct.ss([[-k]], [[1.0, 1.0]], [[1.0]], [[0.0, 0.0]],
                 inputs=["rate", "friction"], outputs=["velocity"])


def test_key_changes_with_every_input():
    base = fingerprint(_plant(), Law(1.0, 1.25), {"rate": 1e-5}, 1e-3, 40.0)
    assert base == fingerprint(_plant(), Law(1.0, 1.25), {"rate": 1e-5}, 1e-3, 40.0)
    variants = [
        fingerprint(_plant(2.0), Law(1.0, 1.25), {"rate": 1e-5}, 1e-3, 40.0),
        fingerprint(_plant(), Law(1.0, 1.3), {"rate": 1e-5}, 1e-3, 40.0),
        fingerprint(_plant(), Law(1.0, 1.25), {"rate": 2e-5}, 1e-3, 40.0),
        fingerprint(_plant(), Law(1.0, 1.25), {"rate": 1e-5}, 5e-4, 40.0),
        fingerprint(_plant(), Law(1.0, 1.25), {"rate": 1e-5}, 1e-3, 20.0),
        # the smallest change of a float changes the key (floats are hashed exactly)
        fingerprint(_plant(), Law(1.0, np.nextafter(1.25, 2.0)), {"rate": 1e-5}, 1e-3, 40.0),
    ]
    assert len({base, *variants}) == 1 + len(variants)


def test_unhashable_object_is_refused():
    with pytest.raises(TypeError, match="cannot fingerprint"):
        fingerprint(object())


def test_hit_after_miss_and_recompute_of_a_corrupt_entry(tmp_path):
    calls = []

    def compute():
        calls.append(1)
        return {"x": np.arange(3.0)}

    c = Cache(tmp_path)
    v1 = c.get("run", (1.0, "a"), compute)
    v2 = Cache(tmp_path).get("run", (1.0, "a"), compute)
    assert len(calls) == 1 and np.array_equal(v1["x"], v2["x"])
    Cache(tmp_path).get("run", (2.0, "a"), compute)
    assert len(calls) == 2
    for entry in tmp_path.glob("run-*.pkl"):
        entry.write_bytes(b"not a pickle")
    c3 = Cache(tmp_path)
    with pytest.warns(CacheEntryWarning, match="not used: not a cache entry"):
        c3.get("run", (1.0, "a"), compute)
    assert len(calls) == 3 and c3.misses == 1 and c3.hits == 0
    assert not list(tmp_path.glob("*.tmp"))


def test_disabled_cache_always_computes(tmp_path):
    calls = []
    c = Cache(tmp_path, enabled=False)
    c.get("run", (1,), lambda: calls.append(1))
    c.get("run", (1,), lambda: calls.append(1))
    assert len(calls) == 2 and not list(tmp_path.iterdir())


def test_unpicklable_value_is_returned_and_not_stored(tmp_path):
    c = Cache(tmp_path)
    value = c.get("lc", (1,), lambda: (lambda: 42))
    assert value() == 42 and c.unstorable == ["lc"]
    assert not list(tmp_path.glob("*.pkl")) and not list(tmp_path.glob("*.tmp"))


def test_entries_of_other_code_are_pruned(tmp_path, monkeypatch):
    from reports import cache as rc

    Cache(tmp_path).get("run", (1,), lambda: 1)
    Cache(tmp_path).get("other", (1,), lambda: 1)
    assert len(list(tmp_path.glob("run-*.pkl"))) == 1
    # the code changes: a new entry replaces the old one, other names are left alone
    monkeypatch.setattr(rc, "code_identity", lambda: "0.0.0+edited")
    c = Cache(tmp_path)
    c.get("run", (1,), lambda: 2)
    assert c.misses == 1
    assert len(list(tmp_path.glob("run-*.pkl"))) == 1
    assert len(list(tmp_path.glob("other-*.pkl"))) == 1
