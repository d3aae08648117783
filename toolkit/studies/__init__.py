"""Studies on the reference simulator: sweeps, Monte Carlo robustness, the mechanism and
ramp studies.

:mod:`toolkit.studies.sweeps` is the sweep's public face; its pieces are
:mod:`~toolkit.studies.cases`, :mod:`~toolkit.studies.runs`,
:mod:`~toolkit.studies.records`, :mod:`~toolkit.studies.executors` and
:mod:`~toolkit.studies.table`. Nothing is imported here, so that importing one study
does not import the others.
"""

__all__: list[str] = []
