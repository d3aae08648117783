"""Deprecated alias of :mod:`toolkit.simulation.simulate_laws`,
kept for one release; import from there."""

from toolkit.compat import alias

alias(__name__)
