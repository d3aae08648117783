"""The reference nonlinear simulator of the raw friction law: its runs and batches, the
Stribeck and LuGre simulator, the step rules and the paper's run protocol.

:mod:`toolkit.simulation.simulator` is the public face. Nothing is imported here, so that
importing the step rules or the protocol does not import the simulator.
"""

__all__: list[str] = []
