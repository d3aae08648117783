"""Drawing functions on arrays: the paper's figures (:mod:`toolkit.plotting.figures`)
and the axes the results' ``plot()`` methods draw on (:mod:`toolkit.plotting.axes`).

Imports friction laws and the ground floor only; no analysis imports it at module level.
"""

__all__: list[str] = []
