"""Symbolic derivations (sympy): the single source of every closed-form formula.

Nothing here imports the numeric toolkit; ``toolkit`` imports from here, and only
lazily or through generated code, so that ``import toolkit`` does not load sympy.
"""
