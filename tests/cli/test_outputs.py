"""Output paths: a folder that refuses the write is bad input of the option (exit 2,
one line), whether found before the run or when the file is written."""

from __future__ import annotations

import pytest

from tests.cli_helpers import assert_usage_error, run_main

SHORT = ["--duration", "1s", "--window", "0.5s", "1s"]


def test_out_onto_a_directory_is_refused_before_the_run(tmp_path, capsys):
    status, out, err = run_main(["simulate", *SHORT, "--out", str(tmp_path)], capsys)
    assert_usage_error(status, out, err, "--out")


@pytest.mark.parametrize("argv, option", [
    (["simulate", *SHORT, "--out", "{d}/run.csv"], "--out"),
    (["simulate", *SHORT, "--plot", "{d}/run.png"], "--plot"),
    (["sweep", "--amplitude", "0deg/s", *SHORT, "--workers", "1", "--no-progress",
      "--out", "{d}/table.csv"], "--out"),
])
def test_a_write_the_folder_refuses_is_bad_input(tmp_path, capsys, monkeypatch, argv, option):
    # a read-only folder, simulated: running as root, chmod does not stop a write
    from toolkit.cli import output
    from toolkit.studies import sweeps as sweep
    from toolkit.studies import table

    def refuse(path, data):
        raise PermissionError(13, "Permission denied", str(path))

    # every module that writes a result file, each through its own name of atomic_write
    for module in (sweep, table, output):
        monkeypatch.setattr(module, "atomic_write", refuse)
    argv = [a.replace("{d}", str(tmp_path)) for a in argv]
    status, out, err = run_main(argv, capsys)
    assert status == 2, err
    lines = err.strip().splitlines()
    assert len(lines) == 1 and option in lines[0] and "Permission denied" in lines[0]
    assert "Traceback" not in err
    assert not list(tmp_path.iterdir())  # nothing half-written
