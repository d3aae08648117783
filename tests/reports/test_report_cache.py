"""The report's disk cache: keys follow the inputs, values survive a rebuild, and an
entry holds data that a forger can neither turn into code nor into a number used."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from reports.cache import Cache, CacheEntryWarning, fingerprint
from tests.lazy import ct


@pytest.fixture(autouse=True)
def _key_file(tmp_path_factory, monkeypatch):
    """Each test under a cache key of its own, outside its cache folder."""
    monkeypatch.setenv("DITHER_TOOLKIT_KEY_FILE",
                       str(tmp_path_factory.mktemp("config") / "cache.key"))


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
    for entry in tmp_path.glob("run-*.entry"):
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
    assert not list(tmp_path.glob("*.entry")) and not list(tmp_path.glob("*.tmp"))


def test_entries_of_other_code_are_pruned(tmp_path, monkeypatch):
    from reports import cache as rc

    Cache(tmp_path).get("run", (1,), lambda: 1)
    Cache(tmp_path).get("other", (1,), lambda: 1)
    assert len(list(tmp_path.glob("run-*.entry"))) == 1
    # the code changes: a new entry replaces the old one, other names are left alone
    monkeypatch.setattr(rc, "code_identity", lambda: "0.0.0+edited")
    c = Cache(tmp_path)
    c.get("run", (1,), lambda: 2)
    assert c.misses == 1
    assert len(list(tmp_path.glob("run-*.entry"))) == 1
    assert len(list(tmp_path.glob("other-*.entry"))) == 1


# --------------------------------------------------------------------------- forgery

TRUE_PP = 1.0e-5


def _true_value():
    return {"pp": TRUE_PP, "samples": np.linspace(0.0, 1.0, 5)}


def _counting():
    calls = []

    def compute():
        calls.append(1)
        return _true_value()

    return calls, compute


def _forged_header(path, payload: bytes) -> bytes:
    """The entry's own header line with the plain SHA-256 of ``payload`` in place of its
    HMAC: what a forger without the key would write."""
    import hashlib

    schema, key, _mac = path.read_bytes().partition(b"\n")[0].split(b" ")
    return b" ".join((schema, key, hashlib.sha256(payload).hexdigest().encode()))


def test_a_forged_number_with_its_checksum_redone_is_not_used(tmp_path):
    calls, compute = _counting()
    Cache(tmp_path).get("run", (1,), compute)
    (entry,) = tmp_path.glob("run-*.entry")
    payload = entry.read_bytes().partition(b"\n")[2]
    assert repr(TRUE_PP).encode() in payload
    forged = payload.replace(repr(TRUE_PP).encode(), repr(1000 * TRUE_PP).encode())
    entry.write_bytes(_forged_header(entry, forged) + b"\n" + forged)
    c = Cache(tmp_path)
    with pytest.warns(CacheEntryWarning, match=rf"{entry.name}.*not authenticated"):
        value = c.get("run", (1,), compute)
    assert value["pp"] == TRUE_PP and len(calls) == 2 and c.hits == 0
    # the recomputed entry replaced the forged one and is used from then on
    again = Cache(tmp_path)
    assert again.get("run", (1,), compute)["pp"] == TRUE_PP and again.hits == 1


def test_an_entry_written_under_another_key_is_not_used(tmp_path, monkeypatch):
    calls, compute = _counting()
    Cache(tmp_path).get("run", (1,), compute)
    monkeypatch.setenv("DITHER_TOOLKIT_KEY_FILE", str(tmp_path.parent / "other.key"))
    with pytest.warns(CacheEntryWarning, match="another key"):
        Cache(tmp_path).get("run", (1,), compute)
    assert len(calls) == 2


class _Marker:
    """Unpickling this writes a file: the proof that a pickle ran."""

    def __init__(self, path):
        self.path = str(path)

    def __reduce__(self):
        return _write_marker, (self.path,)


def _write_marker(path):
    with open(path, "w") as fh:
        fh.write("code ran")
    return _true_value()


@pytest.mark.parametrize("schema", [b"dither-report-cache/3", b"dither-report-cache/2"])
def test_a_pickle_in_an_entry_never_runs(tmp_path, schema):
    import pickle

    calls, compute = _counting()
    Cache(tmp_path).get("run", (1,), compute)
    (entry,) = tmp_path.glob("run-*.entry")
    marker = tmp_path.parent / f"marker-{schema[-1:].decode()}"
    payload = pickle.dumps(_Marker(marker))
    pickle.loads(payload)  # the payload does run code when unpickled ...
    assert marker.exists()
    marker.unlink()
    header = _forged_header(entry, payload)
    entry.write_bytes(schema + header[header.index(b" "):] + b"\n" + payload)
    with pytest.warns(CacheEntryWarning, match=entry.name):
        value = Cache(tmp_path).get("run", (1,), compute)
    assert not marker.exists()  # ... and the cache never ran it
    assert value["pp"] == TRUE_PP and len(calls) == 2
    # an old pickled entry beside it is pruned, not read
    old = tmp_path / "run-0000-abcd.pkl"
    old.write_bytes(payload)
    Cache(tmp_path).get("run", (2,), compute)
    assert not old.exists() and not marker.exists()


def test_the_format_rebuilds_only_the_registered_classes():
    from reports import serial
    from toolkit.analysis.results import Motion
    from toolkit.friction.karnopp import Karnopp

    law = Karnopp(Tc=2.0, Ts=2.5, vc=1e-6)
    value = (law, Motion.STUCK, np.float64(0.1), np.arange(4, dtype=">i2"), 1 + 2j,
             {("a", 1): [float("nan"), -0.0, float("inf")]}, b"\x00\xff", np.bool_(True))
    back = serial.loads(serial.dumps(value))
    assert back[0] == law and type(back[0]) is Karnopp and back[1] is Motion.STUCK
    assert type(back[2]) is np.float64 and back[2] == 0.1
    assert back[3].dtype == np.dtype(">i2") and np.array_equal(back[3], np.arange(4))
    assert back[4] == 1 + 2j and back[6] == b"\x00\xff" and type(back[7]) is np.bool_
    nan, zero, inf = back[5][("a", 1)]
    assert np.isnan(nan) and str(zero) == "-0.0" and inf == float("inf")
    # a class outside the registry, even a dataclass, is neither stored nor rebuilt
    with pytest.raises(serial.NotStorable, match="Law"):
        serial.dumps([Law(1.0, 1.25)])
    with pytest.raises(serial.NotStorable):
        serial.dumps(np.array([object()]))
    doc = serial.dumps(law).replace(b"toolkit.friction.karnopp.Karnopp", b"os.system")
    with pytest.raises(serial.NotLoadable, match="os.system"):
        serial.loads(doc)
    for bad in (b'{"$nd":["|O8",[1],0,8]}\n' + bytes(8), b'{"$nd":["<f8",[2],0,16]}\n',
                b'{"x":1}\n', b'{"$enum":["builtins.print","x"]}\n', b"NaN\n", b"\x80\n"):
        with pytest.raises(serial.NotLoadable):
            serial.loads(bad)


def test_an_unusable_key_file_disables_the_cache_with_a_warning(tmp_path, monkeypatch):
    key = tmp_path / "short.key"
    key.write_bytes(b"too short")
    monkeypatch.setenv("DITHER_TOOLKIT_KEY_FILE", str(key))
    calls, compute = _counting()
    c = Cache(tmp_path / "cache")
    with pytest.warns(CacheEntryWarning, match="short.key.*does not hold a key"):
        assert c.get("run", (1,), compute)["pp"] == TRUE_PP
    c.get("run", (1,), compute)
    assert len(calls) == 2 and not (tmp_path / "cache").exists()
