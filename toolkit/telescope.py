"""Deprecated alias of :mod:`toolkit.models.telescope`,
kept for one release; import from there."""

from toolkit.compat import alias

alias(__name__)
