"""The user's cache key: created once, owner-only, outside the caches; HMACs verify only
under the key that made them."""

from __future__ import annotations

import os
import stat
from concurrent.futures import ThreadPoolExecutor

import pytest

from toolkit.core import authkey


def test_the_key_is_created_once_with_mode_0600(tmp_path, monkeypatch):
    monkeypatch.delenv(authkey.KEY_ENV, raising=False)
    monkeypatch.setenv("XDG_CONFIG_HOME", str(tmp_path / "config"))
    path = authkey.key_path()
    assert path == tmp_path / "config" / "dither-toolkit" / "cache.key"
    key = authkey.load_key()
    assert len(key) == authkey.KEY_BYTES and path.read_bytes() == key
    assert stat.S_IMODE(path.stat().st_mode) == 0o600
    assert stat.S_IMODE(path.parent.stat().st_mode) == 0o700
    assert authkey.load_key() == key
    assert [p.name for p in path.parent.iterdir()] == ["cache.key"]  # no temporary left


def test_the_default_place_is_under_the_home_config(tmp_path, monkeypatch):
    monkeypatch.delenv(authkey.KEY_ENV, raising=False)
    monkeypatch.delenv("XDG_CONFIG_HOME", raising=False)
    monkeypatch.setenv("HOME", str(tmp_path))
    assert authkey.key_path() == tmp_path / ".config" / "dither-toolkit" / "cache.key"


def test_processes_creating_the_key_at_once_share_it(tmp_path, monkeypatch):
    path = tmp_path / "k" / "cache.key"
    monkeypatch.setenv(authkey.KEY_ENV, str(path))
    with ThreadPoolExecutor(4) as ex:
        for _ in range(8):
            list(ex.map(lambda _: authkey._create(path), range(4)))
    key = path.read_bytes()
    assert len(key) == authkey.KEY_BYTES and os.listdir(path.parent) == ["cache.key"]


def test_a_file_that_is_not_a_key_is_refused(tmp_path, monkeypatch):
    for name, make in (("short", lambda p: p.write_bytes(b"x" * 31)),
                       ("dir", lambda p: p.mkdir())):
        path = tmp_path / name
        make(path)
        monkeypatch.setenv(authkey.KEY_ENV, str(path))
        with pytest.raises(authkey.CacheKeyError, match=name):
            authkey.load_key()


def test_an_hmac_verifies_only_for_its_payload_and_key(tmp_path, monkeypatch):
    monkeypatch.setenv(authkey.KEY_ENV, str(tmp_path / "cache.key"))
    mac = authkey.record_mac(b"payload")
    assert authkey.verify_mac(b"payload", mac=mac)
    assert not authkey.verify_mac(b"payloae", mac=mac)
    assert not authkey.verify_mac(b"payload", mac=mac, key=b"k" * 32)
    assert not authkey.verify_mac(b"payload", mac=None)
    import hashlib

    assert not authkey.verify_mac(b"payload", mac=hashlib.sha256(b"payload").hexdigest())
