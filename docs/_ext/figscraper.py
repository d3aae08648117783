"""Gallery image scraper for figures created without pyplot.

The toolkit draws on ``matplotlib.figure.Figure`` objects that pyplot does not manage
(no global state), which sphinx-gallery's own matplotlib scraper cannot see. This
scraper looks, after each code block of an example, for such figures among the
example's variables and saves each new one once.
"""

from __future__ import annotations

_seen: dict[str, set[int]] = {}


def figure_scraper(block, block_vars, gallery_conf):
    """Save the unmanaged figures a code block created; return their reST."""
    from matplotlib.figure import Figure
    from sphinx_gallery.scrapers import figure_rst

    seen = _seen.setdefault(str(block_vars.get("src_file")), set())
    paths = []
    for value in list(block_vars["example_globals"].values()):
        if not isinstance(value, Figure) or id(value) in seen:
            continue
        if getattr(value.canvas, "manager", None) is not None:
            continue  # a pyplot figure: sphinx-gallery's matplotlib scraper has it
        seen.add(id(value))
        path = next(block_vars["image_path_iterator"])
        value.savefig(path, dpi=90)
        paths.append(path)
    return figure_rst(paths, gallery_conf["src_dir"])
