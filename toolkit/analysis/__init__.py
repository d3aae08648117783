"""Friction limit cycles of a linear loop: exact stick-slip orbits and describing functions.
"""

__all__: list[str] = []
