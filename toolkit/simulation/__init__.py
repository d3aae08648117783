"""The reference nonlinear simulator of the raw friction law, its kernels, steps, resource
checks and the paper's run protocol.
"""

__all__: list[str] = []
