"""Deprecated alias of :mod:`toolkit.core.resources`,
kept for one release; import from there."""

from toolkit.compat import alias

alias(__name__)
