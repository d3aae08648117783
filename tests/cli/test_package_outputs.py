"""No command and no library writer puts a file inside the distribution's packages
(toolkit.core.files.check_output_path): the built-in model files stay as they are, and
every such output path is bad input of its option (exit 2, one line, nothing written)."""

from __future__ import annotations

import hashlib
import os
from pathlib import Path

import pytest

import reports
import toolkit
from tests.cli.test_cli_json import TARGETS
from tests.cli_helpers import assert_usage_error, run_main
from toolkit.core.files import OUTPUT_DIRS, PACKAGE_DIRS, check_output_path
from toolkit.errors import ParameterError
from toolkit.models.schema import BUILT_IN_FILES, GBT_SOFT_DRIVE_TOML, GBT_TOML

PKG = Path(toolkit.__file__).resolve().parent
REPORTS = Path(reports.__file__).resolve().parent
SHORT = ["--duration", "1s", "--window", "0.5s", "1s"]
#: a file no test leaves behind in the package
NEW = "written-by-no-command"


def _digests() -> dict:
    return {p: hashlib.sha256(p.read_bytes()).hexdigest() for p in BUILT_IN_FILES}


def test_the_packages_are_the_installed_ones():
    assert PKG in PACKAGE_DIRS and REPORTS in PACKAGE_DIRS
    assert GBT_TOML.is_relative_to(PKG) and GBT_SOFT_DRIVE_TOML.is_relative_to(PKG)


#: (command line, option): {gbt}, {soft}, {pkg}, {reports} are the real paths
CASES = [
    (["config", "template", "--force", "--out", "{gbt}"], "--out"),
    (["config", "template", "--force", "--out", "{soft}"], "--out"),
    (["config", "template", "--out", "{pkg}/" + NEW + ".toml"], "--out"),
    (["config", "template", "--out", "{pkg}/models/data/" + NEW + ".toml"], "--out"),
    (["calibrate", "--targets", "{targets}", "--force", "--out", "{gbt}"], "--out"),
    (["calibrate", "--targets", "{targets}", "--out", "{pkg}/" + NEW + ".toml"], "--out"),
    (["simulate", *SHORT, "--out", "{pkg}/" + NEW + ".csv"], "--out"),
    (["simulate", *SHORT, "--out", "{pkg}/" + NEW + ".npz"], "--out"),
    (["simulate", *SHORT, "--plot", "{reports}/" + NEW + ".png"], "--plot"),
    (["sweep", "--amplitude", "0deg/s", *SHORT, "--workers", "1", "--no-progress",
      "--out", "{pkg}/" + NEW + ".csv"], "--out"),
    (["sweep", "--amplitude", "0deg/s", *SHORT, "--workers", "1", "--no-progress",
      "--cache", "{pkg}/" + NEW], "--cache"),
    (["report", "--quick", "--out", "{pkg}/models/data"], "--out"),
    (["report", "--quick", "--out", "{reports}"], "--out"),
    (["report", "--quick", "--out", "{pkg}/" + NEW], "--out"),
]


@pytest.mark.parametrize("argv, option", CASES)
def test_an_output_inside_the_package_is_refused(tmp_path, capsys, argv, option):
    (tmp_path / "targets.toml").write_text(TARGETS)
    fields = {"{gbt}": str(GBT_TOML), "{soft}": str(GBT_SOFT_DRIVE_TOML),
              "{pkg}": str(PKG), "{reports}": str(REPORTS),
              "{targets}": str(tmp_path / "targets.toml")}
    for key, value in fields.items():
        argv = [a.replace(key, value) for a in argv]
    before = _digests()
    status, out, err = run_main(argv, capsys)
    assert_usage_error(status, out, err, option, "inside the package folder")
    assert _digests() == before  # the built-in files, byte for byte
    assert not list(PKG.rglob(NEW + "*")) and not list(REPORTS.glob(NEW + "*"))


def test_relative_symlinked_and_dotted_paths_are_resolved(tmp_path, capsys, monkeypatch):
    link = tmp_path / "link"
    link.symlink_to(PKG / "models" / "data", target_is_directory=True)
    before = _digests()
    monkeypatch.chdir(PKG.parent)
    for path in ("toolkit/models/data/gbt.toml", f"{link}/gbt.toml",
                 f"{tmp_path}/{os.path.relpath(PKG, tmp_path)}/{NEW}.toml"):
        status, out, err = run_main(["config", "template", "--force", "--out", path], capsys)
        assert_usage_error(status, out, err, "--out", path)
    assert _digests() == before
    assert not list(PKG.rglob(NEW + "*"))


def test_a_file_outside_the_package_is_written(tmp_path, capsys):
    status, out, err = run_main(["config", "template", "--out", str(tmp_path / "a.toml")],
                                capsys)
    assert status == 0, err
    assert (tmp_path / "a.toml").read_text().startswith("#")


# ---------------------------------------------------------------------------------------
# the guard and the library's writers
# ---------------------------------------------------------------------------------------

def test_the_guard_names_the_parameter_and_the_path(tmp_path):
    with pytest.raises(ParameterError) as info:
        check_output_path(GBT_TOML, parameter="--out")
    assert info.value.parameter == "--out"
    assert str(info.value).startswith("--out: ") and str(GBT_TOML) in str(info.value)
    assert check_output_path(tmp_path / "x.csv", parameter="out") == tmp_path / "x.csv"
    # the report's output folder, inside the reports package, is for output
    for folder in OUTPUT_DIRS:
        assert check_output_path(folder / "dither-design.pdf", parameter="out")
        with pytest.raises(ParameterError):
            check_output_path(folder / ".." / "build.py", parameter="out")
    # more roots to refuse, more folders to allow
    with pytest.raises(ParameterError, match="never written"):
        check_output_path(tmp_path / "a" / "b.csv", parameter="out", protected=[tmp_path])
    assert check_output_path(tmp_path / "a" / "b.csv", parameter="out",
                             protected=[tmp_path], allowed=[tmp_path / "a"])


def test_the_library_writers_refuse_the_package(tmp_path):
    from reports.build import Options, build
    from toolkit.calibration.writer import write_axis_file
    from toolkit.studies.table import Table

    before = _digests()
    for out in (GBT_TOML, PKG / f"{NEW}.toml"):
        with pytest.raises(ParameterError) as info:
            write_axis_file(out, values={"mu": 0.0015}, targets={"mu": "t"}, name="x")
        assert info.value.parameter == "out"
    with pytest.raises(ParameterError, match="path"):
        Table(rows=[{"a": 1.0}], columns=("a",)).to_csv(PKG / f"{NEW}.csv")
    with pytest.raises(ParameterError) as info:
        build(Options(out=PKG / NEW, quick=True), progress=lambda s: None)
    assert info.value.parameter == "out"
    assert _digests() == before
    assert not list(PKG.rglob(NEW + "*"))


def test_the_report_entry_point_refuses_the_package(capsys):
    from reports.build import main

    with pytest.raises(SystemExit) as info:
        main(["--out", str(REPORTS), "--quick"])
    assert info.value.code == 2
    err = capsys.readouterr().err
    assert len(err.strip().splitlines()) == 1 and "--out" in err and str(REPORTS) in err
