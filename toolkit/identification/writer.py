"""An identification as an axis file: the identified ``mu`` and ``a`` (and any servo
parameters identified) on the axis file the logs were replayed on, each with
``provenance = "measured"``, the logs' names and
SHA-256 hashes and the fit's 95 % interval in its ``source``; a parameter not
identified is left to the base, with a comment saying why.
"""

from __future__ import annotations

import os
from pathlib import Path

from toolkit.core import checks as check
from toolkit.core.files import atomic_write, check_output_path
from toolkit.core.signature import keywords
from toolkit.identification.fit import PARAMETERS
from toolkit.models.schema import GBT_TOML, is_built_in

__all__ = ["write_identified"]

_LAW_NAMES = {"stribeck": "Stribeck", "lugre": "LuGre"}


def _toml_str(text: str) -> str:
    return '"' + text.replace("\\", "\\\\").replace('"', '\\"') + '"'


def _base_text(out: Path, base) -> str:
    if base is None or Path(base).resolve() == GBT_TOML.resolve():
        return "gbt"
    if Path(base).resolve() == out.resolve():
        raise check.ParameterError(
            "out", f"out: {str(out)!r} is the axis file the logs were replayed on; write "
                   f"the identified file to another file (it names this one as base)")
    return os.path.relpath(Path(base).resolve(), out.resolve().parent)


def _logs_text(result) -> str:
    return ", ".join(f"{lg.name} (sha256 {lg.sha256})" for lg in result.logs)


def _servo_lines(servo, logs: str) -> list[str]:
    """The ``[parameters]`` lines of a servo identification's parameters."""
    lines = []
    for key in servo.parameters:
        if not servo.identified[key]:
            lines.append(f"# {key}: not identified, kept from the base "
                         f"({servo.model.value(key):.6g} Hz); " + "; ".join(
                             n for n in servo.notes if n.startswith(key)))
            continue
        lo, hi = servo.intervals[key]
        e = servo.errors[key]
        source = (f"identified from logs {logs} by replaying them with the servo fitted; "
                  f"95 % interval {lo:.6g} Hz to {hi:.6g} Hz; standard error "
                  f"{100 * e['jacobian']:.3g} % (Jacobian), {100 * e['bootstrap']:.3g} % "
                  f"(bootstrap over log segments)")
        lines.append(f"{key} = {{ value = \"{float(servo.values[key])!r} Hz\", "
                     f"provenance = \"measured\", source = {_toml_str(source)} }}")
    return lines


@keywords
def write_identified(result, *, out, base=None, name: str | None = None,
                     command: str = "", law=None, servo=None) -> Path:
    """Write the identified friction as an axis file on ``base``.

    Parameters
    ----------
    result : toolkit.identification.fit.Identification
        The identification.
    out : path
        The new file: never the built-in model's, nor ``base`` itself, nor a file inside
        the distribution's packages.
    base : path or None
        The axis file the logs were replayed on (written relative to ``out``'s folder);
        None for the built-in GBT-like model.
    name : str, optional
        The new axis's name (default the model's name + " (identified)").
    command : str
        How the file was made, recorded in its first comment.
    law : toolkit.identification.laws_fit.LawIdentification, optional
        A Stribeck or LuGre fit of the same logs, recorded in the file's comments; where
        it identifies ``Tc`` and ``Ts``, the file's ``mu`` and ``a`` (the levels of an
        axis file's Karnopp law) are its, with its intervals, instead of ``result``'s.
    servo : toolkit.identification.servo_fit.ServoIdentification, optional
        A servo fit of the same logs: its identified parameters are written (in Hz,
        provenance "measured", with their intervals), and its lines recorded in the
        file's comments.

    Returns
    -------
    pathlib.Path
        ``out``.
    """
    out = Path(out)
    if is_built_in(out):
        raise check.ParameterError(
            "out", f"out: {str(out)!r} is the built-in model file, which is never written")
    check_output_path(out, parameter="out")
    base_text = _base_text(out, base)
    name = name or f"{result.model.name} (identified)"
    logs = _logs_text(result)
    lines = [f"# Axis with its friction identified from logs, on base {base_text}.",
             f"# Logs: {logs}."]
    if command:
        lines.append(f"# Made by: {command}")
    lines += [f"# {ln}" for ln in result.lines()]
    if law is not None:
        lines += [f"# {ln}" for ln in law.lines()]
    if servo is not None:
        lines += [f"# {ln}" for ln in servo.lines()]
    what = "friction" if servo is None else f"friction and {', '.join(servo.parameters)}"
    description = (f"{what} identified from {', '.join(lg.name for lg in result.logs)} "
                   f"(start: {result.start}; simulation step {result.dt * 1e3:.4g} ms)")
    lines += ["", f"name = {_toml_str(name)}", f"base = {_toml_str(base_text)}",
              f"description = {_toml_str(description)}", "", "[parameters]"]
    levels = {} if law is None else law.levels
    for key in PARAMETERS:
        if key in levels:
            value, (lo, hi), se = levels[key]
            source = (f"identified from logs {logs} as the level of the fitted "
                      f"{_LAW_NAMES[law.kind]} law; 95 % interval {lo:.6g} to {hi:.6g}; "
                      f"standard error {100 * se:.3g} % (the larger of Jacobian and bootstrap)")
            lines.append(f"{key} = {{ value = {float(value)!r}, "
                         f"provenance = \"measured\", source = {_toml_str(source)} }}")
            continue
        if not result.identified[key]:
            lines.append(f"# {key}: not identified, kept from the base "
                         f"({result.model.value(key):.6g}); " + "; ".join(
                             n for n in result.notes if n.startswith(key)))
            continue
        lo, hi = result.intervals[key]
        e = result.errors[key]
        source = (f"identified from logs {logs}; 95 % interval {lo:.6g} to {hi:.6g}; "
                  f"standard error {100 * e['jacobian']:.3g} % (Jacobian), "
                  f"{100 * e['bootstrap']:.3g} % (bootstrap over log segments)")
        if result.correlation is not None:
            source += f"; correlation of mu and a {result.correlation:+.3f}"
        lines.append(f"{key} = {{ value = {float(result.values[key])!r}, "
                     f"provenance = \"measured\", source = {_toml_str(source)} }}")
    if servo is not None:
        lines += _servo_lines(servo, logs)
    atomic_write(out, "\n".join(lines) + "\n")
    return out
