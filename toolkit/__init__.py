"""Design and analysis of dither for low-rate tracking of wheel-and-track telescopes.

Submodules are imported on demand; ``import toolkit`` stays cheap and does not load
sympy.
"""

__version__ = "0.1.0"
