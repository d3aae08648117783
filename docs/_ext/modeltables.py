"""Directives that print the built-in model's parameters and loop margins at build time.

``{model-parameters}`` renders every parameter of the GBT-like model
(:func:`toolkit.models.telescope.gbt`, from ``toolkit/models/data/gbt.toml``) with its value, unit,
coordinate, provenance and source; ``{model-margins}`` renders the margins of its
friction-free loops (:meth:`toolkit.models.telescope.TelescopeModel.margins`);
``{plausible-ranges}`` renders the range of real telescope axes of each parameter
(:data:`toolkit.models.schema.PLAUSIBLE`). All are computed while the documentation is
built, so they always show the committed model and ranges.
"""

from __future__ import annotations

import math

from docutils import nodes
from docutils.statemachine import StringList
from sphinx.util.docutils import SphinxDirective

_DISPLAY = {"rad/s": ("mdeg/s", 180.0e3 / math.pi), "rad": ("deg", 180.0 / math.pi)}


def _fmt(value) -> str:
    if isinstance(value, tuple | list):
        return "[" + ", ".join(f"{x:.4g}" for x in value) + "]"
    return f"{value:.6g}"


def _scaled(value, factor):
    if isinstance(value, tuple | list):
        return tuple(v * factor for v in value)
    return value * factor


def parameter_markdown() -> str:
    """The parameter table of the built-in model, as Markdown."""
    from toolkit.models.telescope import gbt

    model = gbt()
    lines = ["| parameter | value | unit | coordinate | provenance | source, reason or target |",
             "|---|---|---|---|---|---|"]
    for row in model.parameter_rows():
        value, unit = row["value"], row["unit"]
        if unit in _DISPLAY:
            unit, factor = _DISPLAY[unit]
            value = _scaled(value, factor)
        note = str(row["note"]).replace("|", "/")
        lines.append(f"| `{row['name']}` | {_fmt(value)} | {unit} | {row['coordinate']} | "
                     f"{row['provenance']} | {note} |")
    tc, ts = model.pinion_friction
    fr = model.friction
    lines += ["", f"Derived: wheel ratio (wheel rate per azimuth rate) {model.wheel_ratio:.4f}; "
              f"total wheel friction Tc = {fr.Tc:.5g} N m, Ts = {fr.Ts:.5g} N m; per drive at "
              f"the pinion Tc = {tc:.5g} N m, Ts = {ts:.5g} N m (the paper: below 5642 N m)."]
    return "\n".join(lines)


def margins_markdown() -> str:
    """The loop margins and closed-loop poles of the built-in model, as Markdown."""
    import numpy as np

    from toolkit.models.telescope import gbt

    m = gbt().margins()
    lines = ["| loop | gain margin | phase margin (deg) | crossover (Hz) |", "|---|---|---|---|",
             f"| rate (opened at the motor torque) | {m.rate_gain_margin:.3g} | "
             f"{m.rate_phase_margin:.3g} | {m.rate_crossover:.3g} |",
             f"| position (opened at the position-PI output) | {m.position_gain_margin:.3g} | "
             f"{m.position_phase_margin:.3g} | {m.position_crossover:.3g} |", ""]
    poles = [p for p in m.poles if p.imag >= 0]
    poles.sort(key=abs)
    text = "; ".join(f"{abs(p) / (2 * np.pi):.3g} Hz / {-p.real / abs(p):.3g}" for p in poles)
    lines.append(f"Closed-loop poles (friction removed), frequency / damping: {text}. "
                 f"Stable: {'yes' if m.stable else 'no'}.")
    return "\n".join(lines)


def plausible_markdown() -> str:
    """The plausible range of each parameter (toolkit.models.schema.PLAUSIBLE), as Markdown,
    in the units `dither config check` shows."""
    from toolkit.models.axisfile import display_unit
    from toolkit.models.schema import PLAUSIBLE, SCHEMA

    lines = ["| parameter | from | to | unit | basis |", "|---|---|---|---|---|"]
    for key in SCHEMA:
        if key not in PLAUSIBLE:
            lines.append(f"| `{key}` | | | | none beyond the range the model allows |")
            continue
        lo, hi, basis = PLAUSIBLE[key]
        unit, factor = display_unit(SCHEMA[key][0])
        lines.append(f"| `{key}` | {lo / factor:.6g} | {hi / factor:.6g} | "
                     f"{'' if unit == '1' else unit} | {basis.replace('|', '/')} |")
    return "\n".join(lines)


class _Generated(SphinxDirective):
    has_content = False
    render = staticmethod(parameter_markdown)

    def run(self):
        container = nodes.container()
        self.state.nested_parse(StringList(self.render().splitlines(), source="generated"),
                                self.content_offset, container)
        return container.children


class ModelParameters(_Generated):
    render = staticmethod(parameter_markdown)


class ModelMargins(_Generated):
    render = staticmethod(margins_markdown)


class PlausibleRanges(_Generated):
    render = staticmethod(plausible_markdown)


def setup(app):
    app.add_directive("model-parameters", ModelParameters)
    app.add_directive("model-margins", ModelMargins)
    app.add_directive("plausible-ranges", PlausibleRanges)
    return {"version": "1", "parallel_read_safe": True}
