"""A class re-exported by several documented modules, documented once per page.

autodoc documents a re-exported class on every page whose module lists it in ``__all__``,
each time with ``:canonical:`` naming its home (``toolkit.design.settings.DesignSettings``
on the pages of ``toolkit.design`` and ``toolkit.design.selection``, say). Sphinx records
each canonical name as an alias of the home entry, and warns of a duplicate when two
aliases of the same name are read before the home page. Two aliases of one name are the
same target: this domain keeps the first and warns only of real duplicates (two entries
that are not aliases, or an alias after an alias of a different object type).
"""

from __future__ import annotations

from sphinx.domains.python import PythonDomain


class _PythonDomain(PythonDomain):
    def note_object(self, name, objtype, node_id, aliased=False, location=None):
        other = self.objects.get(name)
        if aliased and other is not None and other.aliased and other.objtype == objtype:
            return  # the same canonical name, noted again from another face
        super().note_object(name, objtype, node_id, aliased=aliased, location=location)


def setup(app):
    app.add_domain(_PythonDomain, override=True)
    return {"parallel_read_safe": True, "parallel_write_safe": True}
