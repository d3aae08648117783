"""Deprecated alias of :mod:`toolkit.friction.law_analysis`,
kept for one release; import from there."""

from toolkit.compat import alias

alias(__name__)
