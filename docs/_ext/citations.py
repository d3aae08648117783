"""Keep a docstring's citation of its module's references from breaking the build.

Function and class docstrings often cite the references listed once in their module's
docstring (``see [1]_``, with ``.. [1]`` defined at the top of the module). Rendered on
its own, such a docstring has no target for ``[1]_``, which docutils reports as an
error. Before numpydoc processes a docstring, this handler turns every citation whose
label the same docstring does not define into plain text ``[1]``; citations the
docstring defines itself are left alone.
"""

from __future__ import annotations

import re

_DEFINED = re.compile(r"^\s*\.\.\s+\[([^\]]+)\]", re.M)
_CITED = re.compile(r"\[([A-Za-z0-9_-]+)\]_")


def unlink_orphan_citations(app, what, name, obj, options, lines):
    defined = set(_DEFINED.findall("\n".join(lines)))
    for i, line in enumerate(lines):
        lines[i] = _CITED.sub(
            lambda m: m.group(0) if m.group(1) in defined else f"[{m.group(1)}]", line)


def setup(app):
    app.connect("autodoc-process-docstring", unlink_orphan_citations, priority=100)
    return {"version": "1", "parallel_read_safe": True}
