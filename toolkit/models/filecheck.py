"""An axis file read and checked without building its model, and without importing what
the model needs (scipy, python-control, the compiled kernels).

The command line checks its ``--config`` file here first, so that bad input (a unit
that is an expression, a file nested too deep, too many structural modes) is refused in
the time it takes to read the file, not after the analyses' imports. An azimuth file is
read in full by the loader of :mod:`toolkit.models.axisfile` (the schema; no numpy):
every refusal is the one building its model would give. An elevation file's loader stands
on the model's module, which does import those; of such a file this module checks what
could make the reading itself unbounded: the text of each quantity
(:func:`toolkit.core.units.split_quantity`, the grammar every quantity of a file is read
with, so that the message is the loader's) and the length of the per-mode lists
(:data:`toolkit.models.axisfile.MAX_MODES`). The rest of such a file is checked when its
model is built.
"""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path

from toolkit.core.signature import keywords
from toolkit.core.units import split_quantity
from toolkit.errors import ParameterError
from toolkit.models import axisfile

__all__ = ["check_axis_file"]


@keywords
def check_axis_file(path) -> str:
    """Read and check an axis file of either kind without building its model.

    Parameters
    ----------
    path : str or os.PathLike
        The axis file.

    Returns
    -------
    str
        The kind of axis it describes, ``"azimuth"`` or ``"elevation"``.

    Raises
    ------
    toolkit.errors.ParameterError
        What the loader refuses (an azimuth file), or a quantity that is not a number
        with a unit or a per-mode list over the limit (an elevation file); the message
        names the key, as the loader's does.
    OSError
        A file that cannot be read.

    See Also
    --------
    toolkit.models.axisfile.load : the loader of an azimuth file.
    toolkit.models.elevation.load_axis : the model of a file of either kind.
    """
    p = Path(path)
    if not p.is_file():
        raise ParameterError("path", f"path must be an existing TOML file, got {str(path)!r}")
    table = axisfile._read_toml(str(p.resolve()), p.stat().st_mtime)
    if table.get("kind") == "elevation":
        _check_elevation(table)
        return "elevation"
    axisfile.load(p)
    return "azimuth"


def _check_elevation(table: Mapping) -> None:
    """The quantities' text and the per-mode lists' length of an elevation file."""
    body = table.get("parameters", {})
    if not isinstance(body, Mapping):
        return  # the loader says what a [parameters] table must be
    for key, entry in body.items():
        raw, unit = entry, None
        if isinstance(entry, Mapping):
            raw, unit = entry.get("value"), entry.get("unit")
        if unit is not None:
            continue  # a text beside a unit: the loader refuses it, in its own words
        if isinstance(raw, list):
            if len(raw) > axisfile.MAX_MODES:
                raise ParameterError(key, f"{key}: {len(raw)} structural modes, more than "
                                          f"the limit of MAX_MODES = {axisfile.MAX_MODES} "
                                          f"modes of an axis file")
            for i, item in enumerate(raw):
                if isinstance(item, str):
                    split_quantity(item, name=f"{key}[{i}]")
        elif isinstance(raw, str):
            split_quantity(raw, name=key)
