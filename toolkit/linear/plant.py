"""The plant convention (documented in docs/conventions.md), checked in one place.

A plant is a continuous ``control.StateSpace`` with one input named ``friction`` (the
friction torque or force that the friction law produces, N m or N) and one output named
``velocity`` (the rate the law reads, rad/s or m/s). Every other input is exogenous
(rate command, dither, wind ...). Feedthrough from an exogenous input to ``velocity`` is
allowed (a dither added at the friction law's input); feedthrough from ``friction`` to
``velocity`` is not, since the law would then read a velocity that depends on the
torque it is producing in the same instant (an algebraic loop through a discontinuity).

:func:`check_plant` is the one check of that convention used by the simulator
(:mod:`toolkit.simulation.simulator`), the linear loop of the averaged analysis
(:mod:`toolkit.linear.averaged`) and the limit-cycle predictor
(:mod:`toolkit.analysis.limitcycle`); each
of those adds the checks only it needs (the simulator's one-step relative-degree test,
the linear loop's stability test, the predictor's integrator test).

References
----------
.. [1] W. Gawronski and B. Parvin, "Radiotelescope low rate tracking using dither",
   JPL / AIAA 1997, eq. 1-3 (the plant with the friction torque as an input and the
   wheel rate as the output the friction law reads).
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

import numpy as np

from toolkit.core.checks import ParameterError
from toolkit.core.signature import keywords
from toolkit.errors import PlantTypeError  # noqa: F401 (re-exported)

__all__ = ["FRICTION", "VELOCITY", "PlantMatrices", "plant_matrices", "plant_of", "check_plant",
           "error_output",
           "PlantTypeError"]

#: name of the plant input that the friction law drives
FRICTION = "friction"
#: name of the plant output that the friction law reads
VELOCITY = "velocity"


@keywords
@dataclass(frozen=True)
class PlantMatrices:
    """A plant that follows the convention, as float arrays and labels.

    Parameters
    ----------
    A, B, C, D, inputs, outputs, states, friction, velocity, exogenous, name, error_output
        The attributes of the same names.

    Attributes
    ----------
    A, B, C, D : numpy.ndarray
        State-space matrices (copies, float64), shapes (n, n), (n, m), (p, n), (p, m).
    inputs, outputs, states : tuple of str
        Signal labels; ``inputs[friction] == "friction"`` and
        ``outputs[velocity] == "velocity"``.
    friction : int
        Index of the ``friction`` input (column of B and D).
    velocity : int
        Index of the ``velocity`` output (row of C and D).
    exogenous : tuple of int
        Indices of the other inputs, in order.
    name : str
        The system's name (``""`` if it has none).
    error_output : str
        The pointing output the plant declares as its error, the one a dither design
        minimises (``""``: none declared, :func:`error_output` chooses).
    """

    A: np.ndarray
    B: np.ndarray
    C: np.ndarray
    D: np.ndarray
    inputs: tuple[str, ...]
    outputs: tuple[str, ...]
    states: tuple[str, ...]
    friction: int
    velocity: int
    exogenous: tuple[int, ...]
    name: str = ""
    error_output: str = ""

    @property
    def n(self) -> int:
        """Number of states."""
        return self.A.shape[0]

    def statespace(self):
        """The plant as a continuous ``control.StateSpace`` with these labels.

        Analyses that take a plant accept a ``PlantMatrices`` as it is; this builds the
        python-control object (and imports python-control) for the code that wants one.
        """
        import control as ct  # python-control: only for the code that wants its object

        return ct.ss(self.A, self.B, self.C, self.D, inputs=list(self.inputs),
                     outputs=list(self.outputs), states=list(self.states),
                     name=self.name or None)


@keywords
def plant_matrices(A, B, C, D, inputs, outputs, states, *, name: str = "",
                   parameter: str = "plant", error_output: str = "") -> PlantMatrices:
    """A continuous plant given by its matrices and labels, checked against the plant
    convention as :func:`check_plant` checks a ``control.StateSpace`` (without building
    one, so without importing python-control).

    Parameters
    ----------
    A, B, C, D : array_like
        State-space matrices, shapes (n, n), (n, m), (p, n), (p, m); n >= 1.
    inputs, outputs, states : sequence of str
        Labels of the m inputs, p outputs and n states.
    name : str
        The system's name.
    parameter : str
        The parameter name used in error messages.
    error_output : str
        The output declared as the plant's error (``""``: none declared).

    Returns
    -------
    PlantMatrices
    """
    A, B, C, D = (np.atleast_2d(np.array(M, dtype=float)) for M in (A, B, C, D))
    ins, outs, sts = (tuple(str(x) for x in labels) for labels in (inputs, outputs, states))
    n = A.shape[0]
    if (A.shape != (n, n) or B.shape[0] != n or C.shape[1:] != (n,)
            or D.shape != (C.shape[0], B.shape[1])
            or (len(ins), len(outs), len(sts)) != (B.shape[1], C.shape[0], n)):
        raise ParameterError(
            parameter, f"{parameter} matrices and labels must agree in shape: A (n, n), "
                       f"B (n, m), C (p, n), D (p, m), m inputs, p outputs, n states; got "
                       f"A {A.shape}, B {B.shape}, C {C.shape}, D {D.shape}, {len(ins)} "
                       f"inputs, {len(outs)} outputs, {len(sts)} states")
    pm = _checked(A, B, C, D, ins, outs, sts, str(name or ""), parameter)
    if error_output:
        if error_output not in outs:
            raise ParameterError("error_output", f"error_output must be one of the outputs "
                                                 f"{list(outs)}, got {error_output!r}")
        pm = dataclasses.replace(pm, error_output=error_output)
    return pm


@keywords
def error_output(plant) -> str | None:
    """The pointing error a plant's dither design minimises: the output the plant
    declares (``error_output`` of a :class:`PlantMatrices` or of a model), else
    ``cross_elevation_error`` (an azimuth axis), else ``elevation_error`` (an elevation
    axis), else None.

    Parameters
    ----------
    plant : plant or model
        A plant of the convention, a :class:`PlantMatrices` or a model.
    """
    declared = getattr(plant, "error_output", "") or getattr(
        getattr(plant, "plant_matrices", None), "error_output", "")
    outputs = tuple(getattr(plant_of(plant), "output_labels", None)
                    or getattr(plant_of(plant), "outputs", ()) or ())
    if isinstance(declared, str) and declared in outputs:
        return declared
    for name in ("cross_elevation_error", "elevation_error"):
        if name in outputs:
            return name
    return None


@keywords
def plant_of(model_or_plant):
    """The plant of a model, or the plant itself.

    A model that keeps its plant as checked matrices (``plant_matrices``, as
    :class:`toolkit.models.telescope.TelescopeModel` does) gives those, so that no
    python-control object is built; another model gives its ``.plant``; anything else
    (a ``control.StateSpace``, a :class:`PlantMatrices`) is returned as it is.

    Parameters
    ----------
    model_or_plant : model or plant
        A model (anything with a ``plant``), or a plant of the convention.
    """
    pm = getattr(model_or_plant, "plant_matrices", None)
    if isinstance(pm, PlantMatrices):
        return pm
    if hasattr(model_or_plant, "A"):  # a PlantMatrices or a control.StateSpace
        return model_or_plant
    return getattr(model_or_plant, "plant", model_or_plant)


def _labels(plant, attr: str, n: int, default: str) -> tuple[str, ...]:
    labels = getattr(plant, attr, None)
    if labels is None or len(labels) != n:
        return tuple(f"{default}[{k}]" for k in range(n))
    return tuple(str(s) for s in labels)


@keywords
def check_plant(plant, *, name: str = "plant") -> PlantMatrices:
    """Check ``plant`` against the plant convention and return its matrices.

    Parameters
    ----------
    plant : control.StateSpace or PlantMatrices
        Continuous plant (dt = 0) with at least one state, finite matrices, exactly one
        input named ``friction`` (N m), exactly one output named ``velocity`` (rad/s),
        and ``D[velocity, friction] == 0``.
    name : str
        The parameter name used in error messages (``"plant"``, ``"model_or_plant"``).

    Returns
    -------
    PlantMatrices
        A ``PlantMatrices`` given is returned as it is (it was checked when made, by
        :func:`plant_matrices` or by this function).

    Raises
    ------
    PlantTypeError
        (a ``TypeError`` and a ``ValueError``) if ``plant`` is not a
        ``control.StateSpace``.
    ValueError
        If the plant is discrete, has no state, has NaN or inf entries, lacks the
        ``friction`` input or the ``velocity`` output (or has either twice), or has
        feedthrough from ``friction`` to ``velocity``.

    Examples
    --------
    >>> import control as ct
    >>> from toolkit.linear.plant import check_plant
    >>> mass = ct.ss([[0.0]], [[0.5, 0.5]], [[1.0]], 0.0, inputs=["friction", "push"],
    ...              outputs=["velocity"])        # a 2 kg mass: v' = (T + push) / m
    >>> p = check_plant(mass)
    >>> p.friction, p.velocity, p.exogenous
    (0, 0, (1,))
    >>> try:
    ...     check_plant(ct.ss([[0.0]], [[0.5]], [[1.0]], 0.0, inputs=["u"],
    ...                       outputs=["velocity"]))
    ... except ValueError as exc:
    ...     print(exc)
    plant inputs must include exactly one named 'friction' ... got inputs ['u']
    """
    if isinstance(plant, PlantMatrices):  # checked when it was made
        return plant
    import control as ct  # python-control: only for a plant that is not yet checked

    if not isinstance(plant, ct.StateSpace):
        raise PlantTypeError(
            f"{name} must be a control.StateSpace (continuous, with an input named "
            f"'friction' and an output named 'velocity'), got {type(plant).__name__}")
    if plant.isdtime(strict=True):
        raise ParameterError(
            name, f"{name} must be continuous (dt = 0), got a discrete system with "
                  f"dt={plant.dt!r}")
    A = np.array(plant.A, dtype=float)
    B = np.array(plant.B, dtype=float)
    C = np.array(plant.C, dtype=float)
    D = np.array(plant.D, dtype=float)
    ins = _labels(plant, "input_labels", B.shape[1], "u")
    outs = _labels(plant, "output_labels", C.shape[0], "y")
    sts = _labels(plant, "state_labels", A.shape[0], "x")
    return _checked(A, B, C, D, ins, outs, sts, str(getattr(plant, "name", "") or ""), name)


def _checked(A, B, C, D, ins, outs, sts, sysname, name) -> PlantMatrices:
    """The convention's checks of the matrices and labels (see :func:`check_plant`)."""
    n = A.shape[0]
    if n == 0:
        raise ParameterError(name, f"{name} must have at least one state, got a static gain")
    for nm, M in (("A", A), ("B", B), ("C", C), ("D", D)):
        if not np.all(np.isfinite(M)):
            raise ParameterError(
                name, f"{name}.{nm} must be finite, got a {M.shape[0]}x{M.shape[1]} "
                      f"matrix containing NaN or inf")
    if ins.count(FRICTION) != 1:
        raise ParameterError(name, f"{name} inputs must include exactly one named 'friction' (the "
                         f"friction torque), got inputs {list(ins)!r}")
    if outs.count(VELOCITY) != 1:
        raise ParameterError(name, f"{name} outputs must include exactly one named 'velocity' (the "
                         f"rate the friction law reads), got outputs {list(outs)!r}")
    jf = ins.index(FRICTION)
    iv = outs.index(VELOCITY)
    if D[iv, jf] != 0.0:
        raise ParameterError(
            name, f"{name} D['velocity', 'friction'] must be 0 (no feedthrough from "
                  f"the friction to the velocity it reads), got {float(D[iv, jf])!r}")
    exo = tuple(k for k in range(len(ins)) if k != jf)
    return PlantMatrices(A, B, C, D, ins, outs, sts, jf, iv, exo, sysname)
