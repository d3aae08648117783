"""The time of a single command on a large model, estimated before the model is built
(toolkit.models.size): refused over its bound, said when long, never spent on a small
model."""

from __future__ import annotations

import pytest

from tests.cli_helpers import assert_usage_error, run_main
from tests.example_axes import AXIS_34M
from toolkit.errors import ResourceLimitError
from toolkit.models import size, telescope


def _modes_file(tmp_path, n: int):
    """A file of ``n`` structural modes (2 n + 8 states) on the built-in base."""
    vals = lambda x: "[" + ", ".join([repr(x)] * n) + "]"  # noqa: E731
    path = tmp_path / f"modes{n}.toml"
    path.write_text(
        f'name = "modes {n}"\nbase = "gbt"\n[parameters]\n'
        f'mode_frequency = {{ value = {vals(3.0)}, unit = "Hz" }}\n'
        f"mode_damping = {vals(0.02)}\nmode_participation = {vals(0.01)}\n"
        f"mode_encoder_gain = {vals(0.1)}\nmode_cross_elevation_gain = {vals(1.0)}\n"
        f"mode_elevation_gain = {vals(0.5)}\n")
    return path


def _no_probe():
    raise AssertionError("a small model was timed")


def test_a_small_model_is_not_timed(tmp_path, monkeypatch, capsys):
    monkeypatch.setattr(size, "probe_seconds", _no_probe)
    axis = tmp_path / "axis34.toml"
    axis.write_text(AXIS_34M)
    for command in size.COMMAND_COST:
        assert size.check_model_time(axis, command=command, max_time=None, what="x") is None
    status, out, err = run_main(["config", "check", "--config", str(axis)], capsys)
    assert status == 0 and err == "" and "phase margin" in out


def test_the_estimate_grows_with_the_states_and_the_probe():
    one = size.command_time(608, command="config check", probe=0.1)
    assert size.command_time(608, command="config check", probe=0.2) == pytest.approx(2 * one)
    assert size.command_time(2008, command="config check", probe=0.1) > 10 * one
    runs = [size.command_time(608, command="simulate", steps=s, probe=0.1)
            for s in (4e4, 8e4)]
    assert runs[1] > runs[0]
    with pytest.raises(ValueError, match="command must be one of"):
        size.command_time(100, command="sweep", probe=0.1)


@pytest.mark.parametrize("argv", [["config", "check"], ["select"], ["limit-cycle"],
                                  ["simulate"]])
def test_refused_before_the_model_is_built(argv, tmp_path, monkeypatch, capsys):
    def no_model(*a, **k):
        raise AssertionError("the model was built before its time was checked")

    monkeypatch.setattr(telescope, "from_toml", no_model)
    monkeypatch.setattr(size, "probe_seconds", lambda: 0.05)
    path = _modes_file(tmp_path, 100)
    status, out, err = run_main([*argv, "--config", str(path), "--max-time", "1s"], capsys)
    assert_usage_error(status, out, err, "--max-time", "208 states", "more than --max-time 1 s")
    monkeypatch.setattr(size, "DEFAULT_MAX_TIME", 1.0)
    status, out, err = run_main([*argv, "--config", str(path)], capsys)
    assert_usage_error(status, out, err, "--config", "208 states", "default bound of 1 s")


def test_a_long_command_says_its_estimate_and_runs(tmp_path, monkeypatch, capsys):
    path = _modes_file(tmp_path, 30)  # 68 states: timed, checked in a second
    monkeypatch.setattr(size, "probe_seconds", lambda: 0.1)
    estimate = size.command_time(68, command="config check", probe=0.1)
    assert 10.0 <= estimate < 600.0  # long enough to be said, short enough to run
    status, out, err = run_main(["config", "check", "--config", str(path)], capsys)
    assert status == 0 and "phase margin" in out
    (line,) = err.strip().splitlines()
    assert line.startswith("dither config check: note: estimated here now, at most about ")
    with pytest.raises(ResourceLimitError) as info:
        size.check_model_time(path, command="config check", max_time=estimate / 2, what="x")
    assert info.value.parameter == "max_time"
