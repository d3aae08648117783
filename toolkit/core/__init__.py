"""The ground floor: units, errors, input checks, files, threads, roots, result printing
and the compiled kernels' cache folder.

Imports nothing of the toolkit.
"""

__all__: list[str] = []
