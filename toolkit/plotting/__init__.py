"""Drawing functions on arrays: the paper's figures and the results' ``plot()`` methods.

Imports friction laws and the ground floor only; no analysis imports it at module level.
"""
