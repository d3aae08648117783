"""Deprecated alias of :mod:`toolkit.core.units`,
kept for one release; import from there."""

from toolkit.compat import alias

alias(__name__)
