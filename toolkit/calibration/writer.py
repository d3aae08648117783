"""A calibration as an axis file: the fitted values on the calibrated model's file, each
with ``provenance = "calibrated"`` and the targets it serves.
"""

from __future__ import annotations

import os
from collections.abc import Mapping
from pathlib import Path

from toolkit.core import checks as check
from toolkit.core.files import atomic_write, check_output_path
from toolkit.core.signature import keywords
from toolkit.models.schema import GBT_TOML, SCHEMA, is_built_in

__all__ = ["write_calibrated", "write_axis_file"]


@keywords
def write_calibrated(result, *, out, base: str | os.PathLike | None = None,
                     name: str | None = None, source: str = "") -> Path:
    """Write the fitted values as an axis file on ``base``: with ``provenance =
    "calibrated"`` when every target is met, else ``"assumed"`` (the header says which
    targets were missed), so that a fit that misses or worsens is never read as a
    calibration.

    Parameters
    ----------
    result : toolkit.calibration.optimiser.FitResult
        The fit.
    out : path
        The new file. Never the built-in ``toolkit/models/data/gbt.toml``, nor the base
        itself, nor a file inside the distribution's packages.
    base : path or None
        The calibrated model's file (written relative to ``out``'s folder); None for the
        built-in GBT-like model (``base = "gbt"``).
    name : str, optional
        The new axis's name (default: the model's name + " (calibrated)").
    source : str
        How the file was made (e.g. the command), recorded with each value.

    Returns
    -------
    pathlib.Path
        ``out``.

    See Also
    --------
    write_axis_file : any values, with their targets' text.
    toolkit.calibration.optimiser.fit
    """
    name = name or f"{result.model.name} (calibrated)"
    served = "; ".join(t.describe(measured=v) for t, v in zip(result.targets, result.after,
                                                                strict=True))
    if result.met:
        header = f"Targets (all met): {served}"
    else:  # a fit that misses (or moved away from) a target is no calibration
        header = (f"Targets NOT all met, so the values are written as assumed, not "
                  f"calibrated: {served}")
    return write_axis_file(out, values=result.values,
                           targets={k: served for k in result.values},
                           base=base, name=name, source=source, header=header,
                           provenance="calibrated" if result.met else "assumed")


@keywords
def write_axis_file(out, *, values: Mapping, targets: Mapping, base=None, name: str,
                    source: str = "", header: str = "",
                    provenance: str = "calibrated") -> Path:
    """Write ``values`` (SI) as an axis file on ``base`` with their ``provenance``.

    The file is written atomically; the built-in ``toolkit/models/data/gbt.toml`` is
    never written, nor the base itself, nor any file inside the distribution's packages
    (:func:`toolkit.core.files.check_output_path`).

    Parameters
    ----------
    out : path
        The new file.
    values : mapping
        Parameter -> value, SI (a list for a per-mode parameter).
    targets : mapping
        Parameter -> the text of the target(s) it serves.
    base : path or None
        The file the new one is on (written relative to ``out``'s folder); None for the
        built-in model.
    name : str
        The new axis's name.
    source : str
        How the file was made, recorded with each value.
    header : str
        A comment line under the file's first.
    provenance : {"calibrated", "assumed"}
        The provenance every value is written with: "calibrated" only for a fit that met
        its targets.

    Returns
    -------
    pathlib.Path
        ``out``.

    See Also
    --------
    write_calibrated
    """
    check.choice("provenance", provenance, ("calibrated", "assumed"))
    out = Path(out)
    if is_built_in(out):
        raise check.ParameterError(
            "out", f"out: {str(out)!r} is the built-in model file, which is never "
                   f"written; choose another file")
    check_output_path(out, parameter="out")
    if base is None or Path(base).resolve() == GBT_TOML.resolve():
        base_text = "gbt"
    else:
        if Path(base).resolve() == out.resolve():
            raise check.ParameterError(
                "out", f"out: {str(out)!r} is the model being calibrated; write the "
                       f"calibration to another file (it names this one as base)")
        base_text = os.path.relpath(Path(base).resolve(), out.resolve().parent)
    lines = [f"# Calibrated axis: the fitted parameters on base {base_text}."]
    if header:
        lines.append(f"# {header}")
    lines += ["", f"name = {_toml_str(name)}", f"base = {_toml_str(base_text)}", "",
              "[parameters]"]
    for key, val in values.items():
        unit = SCHEMA[key][0]
        if isinstance(val, list | tuple):
            text = "[" + ", ".join(repr(float(v)) for v in val) + "]"
        elif unit == "1":
            text = repr(float(val))
        else:
            text = _toml_str(f"{float(val)!r} {unit}")
        lines.append(f"{key} = {{ value = {text}, provenance = \"{provenance}\", "
                     f"target = {_toml_str(targets[key])}"
                     + (f", source = {_toml_str(source)}" if source else "") + " }")
    atomic_write(out, "\n".join(lines) + "\n")
    return out


def _toml_str(text: str) -> str:
    return '"' + text.replace("\\", "\\\\").replace('"', '\\"') + '"'
