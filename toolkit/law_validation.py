"""Deprecated alias of :mod:`toolkit.design.law_validation`,
kept for one release; import from there."""

from toolkit.compat import alias

alias(__name__)
