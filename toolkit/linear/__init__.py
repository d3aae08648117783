"""Linear analysis of a plant of the convention: its checks, frequency responses and the
averaged (dithered, linearised) loop.
"""

__all__: list[str] = []
