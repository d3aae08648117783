"""Axis models: the schema, axis files, the built-in GBT-like model and small example plants.
"""

__all__: list[str] = []
