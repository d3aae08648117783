"""The annotated starter axis file that ``dither config template`` writes: every
parameter of the schema commented out at the base model's value, with its unit, its
coordinate and where the base value comes from."""

from __future__ import annotations

from toolkit.core import checks as check
from toolkit.core.signature import keywords
from toolkit.models import axisfile
from toolkit.models.drives import TEMPLATE as DRIVES_TEMPLATE
from toolkit.models.schema import COORDINATES, DESCRIPTIONS, FULL_SCHEMA, TEXT_CHOICES, Parameter
from toolkit.models.telescope import from_toml

__all__ = ["template", "RANGE_TEMPLATE"]

#: the lines of the starter axis file (:func:`template`) on
#: the range form of the friction parameters
RANGE_TEMPLATE = (
    "# The friction parameters mu, a and vc may be given as a range, with an",
    "# optional nominal value inside it (default: the middle):",
    "#   mu = { min = 0.0012, max = 0.002 }",
    "#   a = { min = 1.2, max = 1.3, value = 1.25 }",
    "# `dither select` then chooses the dither with the least worst-case",
    "# predicted error over the range, and reports the corner that sets it.",
)


@keywords
def template(*, base: str = "gbt") -> str:
    """An annotated starter axis file: every parameter commented out at the base value.

    Uncommenting a line and changing its value is all a user has to do; the file loads
    as it stands (it is the base under another name).

    Parameters
    ----------
    base : str
        The built-in model the file starts from (:data:`toolkit.models.axisfile.BUILTIN_BASES`).

    Returns
    -------
    str
        The file's text.

    See Also
    --------
    from_toml : loads the file once edited.
    toolkit.models.axisfile.load : the rules the file follows.
    """
    check.choice("base", base, axisfile.BUILTIN_BASES)
    model = from_toml(axisfile.builtin_path(base))
    lines = [
        "# Axis file for the dither toolkit. Check it with `dither config check FILE`.",
        "#",
        "# Give only what differs from the base; everything else comes from it.",
        "# Values take any unit of the right dimension: \"2700 t\", \"8e4 kN m/rad\",",
        "# \"60 lbf ft/rad\", \"0.67 mdeg/s\". A plain number is in the SI unit shown.",
        "# The table form records where a value comes from:",
        "#   track_radius = { value = \"19.8 m\", provenance = \"measured\", "
        "source = \"site drawing\" }",
        "# provenance: published, measured, assumed (the default) or calibrated.",
        "# Changing the number of structural modes means giving all six mode_* lists.",
        "# The servo keys from `controller` on may be left out: the default is the",
        "# paper's ideal servo (continuous loops, exact sensors, no wind). A delay is",
        "# a time (\"4 ms\") or samples (\"1 sample\"); a noise density is written",
        "# per root hertz, \"2e-4 deg/s/sqrt(Hz)\".", *RANGE_TEMPLATE,
        "",
        'name = "my azimuth axis"',
        f'base = "{base}"',
        "",
        "[parameters]",
    ]
    for key, (si_unit, _kind) in FULL_SCHEMA.items():
        lines += _template_lines(key, si_unit, model.all_params[key])
    lines += ["", *DRIVES_TEMPLATE]
    return "\n".join(lines) + "\n"


def _template_lines(key: str, si_unit: str, par: Parameter) -> list[str]:
    """The two lines of one parameter in :func:`template`: what it is, and its value."""
    coord = COORDINATES[key]
    where = "" if coord == "none" else f", {coord} coordinate"
    if isinstance(par.value, str):  # controller, wind_spectrum, wind_series
        what = " or ".join(TEXT_CHOICES.get(key, ("a file path, relative to this file",)))
        return [f"# {DESCRIPTIONS[key]} [{what}]; base: {par.provenance}",
                f'# {key} = "{par.value}"']
    unit, factor = axisfile.display_unit(si_unit)
    shown = unit.replace("1", "number") if si_unit == "1" else unit
    text = axisfile.format_value(par.value, si_unit)
    if isinstance(par.value, tuple):
        vals = ", ".join(f"{v / factor:.6g}" for v in par.value)
        val = (f"[{vals}]" if unit == "1"
               else "[" + ", ".join(f'"{v} {unit}"' for v in vals.split(", ")) + "]")
    else:
        val = f'"{text}"' if " " in text else text
    return [f"# {DESCRIPTIONS[key]} [{shown}{where}]; base: {par.provenance}", f"# {key} = {val}"]
