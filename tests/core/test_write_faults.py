"""An output that cannot be written (a full disk, a folder that takes no files, no
permission) is refused in one line naming the path, exit 2, and leaves nothing behind:
no temporary file, and the old file as it was."""

from __future__ import annotations

import os
import tempfile

import pytest

from toolkit.cli import commands as cli
from toolkit.core import files
from toolkit.errors import WriteError


@pytest.fixture
def full_disk(monkeypatch, tmp_path):
    """Every temporary file of :func:`files.atomic_write` is /dev/full, as on a disk with
    no space left: the write fails with ENOSPC when it is flushed."""
    if not os.path.exists("/dev/full"):
        pytest.skip("no /dev/full on this system")
    real = tempfile.mkstemp
    made = []

    def mkstemp(prefix="", suffix="", dir=None):
        fd, name = real(prefix=prefix, suffix=suffix, dir=dir)
        os.close(fd)
        made.append(name)
        return os.open("/dev/full", os.O_WRONLY), name

    monkeypatch.setattr(tempfile, "mkstemp", mkstemp)
    return made


def test_atomic_write_on_a_full_disk_keeps_the_old_file(tmp_path, full_disk):
    target = tmp_path / "table.csv"
    target.write_text("old\n")
    with pytest.raises(WriteError) as info:
        files.atomic_write(target, "new contents\n" * 1000)
    assert str(info.value) == f"cannot write {str(target)!r}: No space left on device"
    assert info.value.path == str(target)
    assert isinstance(info.value, OSError)
    assert target.read_text() == "old\n"
    assert [p.name for p in tmp_path.iterdir()] == ["table.csv"]  # no temporary left


def test_cli_full_disk_is_one_line_exit_2(tmp_path, full_disk, capsys):
    out = tmp_path / "axis.toml"
    status = cli.main(["config", "template", "--out", str(out)])
    err = capsys.readouterr().err.strip().splitlines()
    assert status == 2
    assert len(err) == 1 and err[0].startswith("dither config")
    assert err[0].endswith(f": error: cannot write {str(out)!r}: No space left on device")
    assert not out.exists()
    assert list(tmp_path.iterdir()) == []


@pytest.mark.skipif(not os.path.isdir("/proc/self"), reason="no /proc")
def test_cli_out_in_proc_is_one_line_exit_2(capsys):
    status = cli.main(["config", "template", "--out", "/proc/x.toml"])
    err = capsys.readouterr().err.strip().splitlines()
    assert status == 2
    assert len(err) == 1 and err[0].startswith("dither config")
    assert err[0].endswith(": error: cannot write '/proc/x.toml': the folder '/proc' "
                           "takes no new files")


def test_cli_unwritable_folder_is_one_line_exit_2(tmp_path, capsys):
    if os.geteuid() == 0:
        # root writes through permission bits: a folder that refuses files is needed
        if not os.path.isdir("/sys/kernel"):
            pytest.skip("no read-only folder to write into")
        folder = "/sys/kernel"
    else:
        locked = tmp_path / "locked"
        locked.mkdir()
        locked.chmod(0o500)
        folder = str(locked)
    status = cli.main(["config", "template", "--out", f"{folder}/x.toml"])
    err = capsys.readouterr().err.strip().splitlines()
    assert status == 2
    assert len(err) == 1 and err[0].startswith("dither config")
    assert f": error: cannot write '{folder}/x.toml': " in err[0]
