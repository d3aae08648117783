"""The averaged (dithered, linearised) system of the paper's eq. 15, and the linear
analysis it rests on.

With a dither of frequency w0 far above the loop dynamics, the dry friction acting on
the wheel is, over one dither period, its *smooth image* (paper eq. 10-12), and for small
slow wheel rates the smooth image is a viscous gain ``k = dT̂/dv`` at ``v = 0`` (eq.
13-14). Closing the plant's friction input with that gain gives a linear system for the
slow motion (eq. 15). The smooth image needs the dither amplitude *at the wheel*, which
this module computes from the commanded dither through the closed loop, self-consistently
with the friction's own describing function at the dither frequency.

References
----------
.. [1] W. Gawronski and B. Parvin, "Radiotelescope low rate tracking using dither",
   JPL / AIAA 1997, eq. 8 (dither), eq. 9-12 (averaging, smooth image), eq. 13-14
   (linearised gain), eq. 15 (averaged linear system).
.. [2] A. Gelb and W. E. Vander Velde, "Multiple-Input Describing Functions and
   Nonlinear System Design", McGraw-Hill 1968, ch. 2 and 5 (sinusoidal and
   bias-plus-sinusoid describing functions of the relay).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from functools import cached_property

import numpy as np
import scipy.linalg as sla

from toolkit.core import checks as check
from toolkit.core import summary as _summary
from toolkit.core.roots import brentq
from toolkit.core.signature import keywords
from toolkit.friction.formulas import (
    bias_amplitude_gain,
    bias_describing_function,
    linear_band,
    linear_gain,
)
from toolkit.friction.waveforms import WAVEFORMS
from toolkit.linear.eigen import complex_schur
from toolkit.linear.freqresp import HessenbergForm, frequency_response, use_hessenberg
from toolkit.linear.plant import (
    PlantMatrices,
    check_plant,
    error_output,
    plant_matrices,
    plant_of,
)
from toolkit.linear.sampled import sampled_of

__all__ = ["POINTING_OUTPUTS", "LinearLoop", "as_loop", "coulomb_torque", "exogenous_vector",
           "wheel_amplitude_balance", "AveragedSystem", "dither_parameters", "averaged_system"]

#: outputs whose stability the linear checks require, when the plant has them
POINTING_OUTPUTS = ("cross_elevation_error", "elevation_error", "encoder_error")


# ---------------------------------------------------------------------------------------
# the linear loop: convention checks, frequency responses, steady state
# ---------------------------------------------------------------------------------------
@keywords
class LinearLoop:
    """The plant (docs/conventions.md) as matrices, with the linear analysis the design uses.

    Parameters
    ----------
    plant : control.StateSpace or toolkit.linear.plant.PlantMatrices
        Continuous plant with an input named ``friction`` (friction torque at the wheel,
        N m) and an output named ``velocity`` (the wheel rate the friction law reads,
        rad/s); every other input is exogenous.
    name : str
        The parameter name used in error messages.
    sampled : callable, optional
        For an axis whose controller is sampled: ``sampled(w, inputs, outputs)``, the
        fundamental responses (shape as :meth:`freqresp`) from the inputs ``friction``
        and ``dither`` (names) of the loop on ``z = exp(j w Ts)`` with the hold and the
        delay (:func:`toolkit.models.servo_response.hybrid_response`); :meth:`freqresp` of this
        loop's own matrices then gives them. The steady state and the loops closed with
        another ``A`` stay the continuous plant's (the same at ``z = 1``, and the slow
        averaged loop's poles are far below the sample rate). None: the continuous loop.

    Raises
    ------
    TypeError
        If ``plant`` is not a ``control.StateSpace`` (``toolkit.linear.plant.PlantTypeError``).
    ValueError
        If the plant breaks the convention (see ``toolkit.linear.plant.check_plant``: discrete,
        no state, NaN or inf entries, no single ``friction`` input or ``velocity``
        output, feedthrough from ``friction`` to ``velocity``), or if its linear loop
        (friction removed) is unstable in a mode that the velocity or a pointing output
        sees.
    """

    def __init__(self, plant, name: str = "plant", *, sampled=None):
        pm = check_plant(plant, name=name)
        #: the responses of the loop's sampled controller (a callable ``(w, inputs,
        #: outputs) -> H`` by names, as :meth:`freqresp`), or None for a continuous one
        self.sampled = sampled
        self.inputs, self.outputs = pm.inputs, pm.outputs
        self.A, self.B, self.C, self.D = pm.A, pm.B, pm.C, pm.D
        self.i_f, self.o_v = pm.friction, pm.velocity
        #: the pointing output a dither design minimises (toolkit.linear.plant.error_output)
        self.error_output = error_output(plant)
        self.name = name
        self.plant = plant
        self.states = pm.states
        self.n = pm.n
        self._hessenberg = None     # reduction of A for frequency scans, made on first use
        self._steady_split = None   # balanced A and its ordered Schur form, on first use
        self._steady_lu = None      # LU of the balanced A for the steady states, on first use
        #: the Hessenberg scans' responses already computed, per (input, output) index
        #: pair: angular frequency (rad/s) -> complex response (no D term)
        self._responses = {}
        #: results of the design's eigenvalue analyses of this loop, by their arguments
        #: (see toolkit.design.engine.PredictionEngine), shared by every predictor made on it
        self.memo = {}
        self._check_stable()

    # -- indices -----------------------------------------------------------------------
    def inp(self, label: str) -> int:
        if label not in self.inputs:
            raise check.ParameterError(
                "inputs", f"{self.name} has no input named {label!r}; inputs are "
                          f"{list(self.inputs)}")
        return self.inputs.index(label)

    def out(self, label: str) -> int:
        if label not in self.outputs:
            raise check.ParameterError(
                "outputs", f"{self.name} has no output named {label!r}; outputs are "
                           f"{list(self.outputs)}")
        return self.outputs.index(label)

    def pointing_outputs(self) -> list[str]:
        """The error output first, then the other pointing errors the plant has
        (``cross_elevation_error``, ``elevation_error``): the outputs a design bounds."""
        first = [self.error_output] if self.error_output else []
        return first + [o for o in ("cross_elevation_error", "elevation_error")
                        if o in self.outputs and o not in first]

    def watched_outputs(self) -> list[int]:
        """Velocity and the pointing outputs that the plant has."""
        return [self.o_v] + [self.outputs.index(o) for o in POINTING_OUTPUTS
                             if o in self.outputs]

    # -- stability ---------------------------------------------------------------------
    def _marginal_split(self, A):
        """Ordered complex Schur form with the eigenvalues of Re >= -tol first.

        One Schur decomposition: its diagonal gives the eigenvalues (and the tolerance,
        relative to the largest), and the marginal ones are moved to the front by
        reordering it (LAPACK ``trsen``, what a sorted ``schur`` does internally).
        """
        T, Z = complex_schur(A)  # shared by the loops of the same matrix
        lam = np.diag(T)
        scale = max(1.0, float(np.max(np.abs(lam)))) if self.n else 1.0
        tol = 1e-9 * scale
        select = lam.real >= -tol
        k = int(select.sum())
        if 0 < k < self.n and not select[:k].all():
            T, Z, _, _, _, _, info = sla.lapack.ztrsen(select.astype(np.int32), T, Z,
                                                       job="N")
            if info != 0:
                raise np.linalg.LinAlgError(f"Schur reordering failed (ztrsen info={info})")
        return T, Z, k, tol

    def _open_split(self):
        """The balanced open loop and its ordered Schur form, made once (shared by the
        stability check and the steady states)."""
        if self._steady_split is None:
            Ab, (sc, _) = sla.matrix_balance(self.A, permute=False, separate=True)
            T, Z, k, tol = self._marginal_split(Ab)
            self._steady_split = (Ab, sc, T, Z, k, tol)
        return self._steady_split

    def _check_stable(self):
        if self.n == 0:
            return
        # the balanced loop's Schur form (needed for the steady states anyway) has the
        # same eigenvalues to rounding: when every one is clear of the tolerance (twice
        # over) the loop is stable and the check is done; otherwise it is made on A itself
        _, _, T, _, _, tol = self._open_split()
        if np.all(np.diag(T).real < -2.0 * tol):
            return
        T, Z, k, tol = self._marginal_split(self.A)
        if k == 0:
            return
        Cw = self.C[self.watched_outputs()]
        norms = np.maximum(np.linalg.norm(Cw, axis=1), 1e-300)
        seen = (np.abs(Cw @ Z[:, :k]) / norms[:, None]).max(axis=0)
        lam = np.diag(T)[:k]
        bad = seen > 1e-6
        if np.any(bad):
            worst = lam[bad][np.argmax(lam[bad].real)]
            raise check.ParameterError(
                "plant",
                f"{self.name}: the linear loop (friction removed) is not asymptotically "
                f"stable: eigenvalue {worst.real:.4g}{worst.imag:+.4g}j (rad/s) is seen by "
                f"the velocity or pointing outputs; stabilise the loop before designing "
                f"dither")

    # -- frequency response ------------------------------------------------------------
    def freqresp(self, w, inputs, outputs, A=None, B=None, C=None, D=None) -> np.ndarray:
        """Complex responses at angular frequencies ``w`` (rad/s).

        Returns an array of shape ``(len(w), len(outputs), len(inputs))``: one complex
        solve per frequency, batched.

        Parameters
        ----------
        w : float or array_like
            Angular frequencies, rad/s.
        inputs : sequence of str or int
            The inputs, by name or index.
        outputs : sequence of str or int
            The outputs, by name or index.
        A, B, C, D : ndarray, optional
            Matrices of another loop with the same inputs and outputs, used
            instead of this loop's (default this loop's ``A``, ``B``, ``C``,
            ``D``).
        """
        own = A is None and B is None and C is None and D is None
        A = self.A if A is None else A
        B = self.B if B is None else B
        C = self.C if C is None else C
        D = self.D if D is None else D
        w = np.atleast_1d(np.asarray(w, dtype=float))
        ii = [self.inp(i) if isinstance(i, str) else i for i in inputs]
        oo = [self.out(o) if isinstance(o, str) else o for o in outputs]
        if own and self.sampled is not None:
            return self.sampled(w, [self.inputs[i] for i in ii], [self.outputs[o] for o in oo])
        form = None
        if A is self.A and use_hessenberg(self.n, w.size):
            if self._hessenberg is None:
                self._hessenberg = HessenbergForm(A)
            form = self._hessenberg
            if B is self.B and C is self.C:
                return self._scan(form, w, ii, oo) + D[np.ix_(oo, ii)][None]
        H = frequency_response(A, B[:, ii], C[oo], w, form=form)
        return H + D[np.ix_(oo, ii)][None]

    def _scan(self, form, w, ii, oo):
        """The Hessenberg scan of the loop's own matrices at ``w`` for the inputs ``ii``
        and outputs ``oo`` (indices), each frequency and pair solved once per loop: the
        design asks for the same frequencies again (the candidates' fundamentals, the
        delivery's grid of every predictor). A frequency's response depends on nothing
        else in its scan (:class:`~toolkit.linear.freqresp.HessenbergForm` projects each
        input and output on its own), so the kept values are those a new scan gives."""
        pairs = [(i, o) for o in oo for i in ii]
        kept = [self._responses.setdefault(pq, {}) for pq in pairs]
        wl = w.tolist()
        missing = list(dict.fromkeys(x for x in wl if any(x not in d for d in kept)))
        if missing:
            H = form.response(np.array(missing), self.B[:, ii], self.C[oo])
            for (i, o), d in zip(pairs, kept, strict=True):
                col = H[:, oo.index(o), ii.index(i)].tolist()
                d.update(zip(missing, col, strict=True))
        out = np.empty((w.size, len(oo), len(ii)), dtype=complex)
        for (i, o), d in zip(pairs, kept, strict=True):
            out[:, oo.index(o), ii.index(i)] = [d[x] for x in wl]
        return out

    # -- steady state ------------------------------------------------------------------
    def steady_outputs(self, u: np.ndarray, A=None, B=None, C=None, D=None) -> np.ndarray:
        """Outputs at steady state for constant inputs ``u`` (all plant inputs).

        Marginal modes (a rigid-body angle that ramps while tracking) are allowed when
        no watched output sees them; they are split off with an ordered Schur form.

        Parameters
        ----------
        u : ndarray
            The constant value of every plant input, in the plant's units.
        A, B, C, D : ndarray, optional
            Matrices of another loop with the same inputs and outputs, used
            instead of this loop's (default this loop's ``A``, ``B``, ``C``,
            ``D``).
        """
        A = self.A if A is None else A
        B = self.B if B is None else B
        C = self.C if C is None else C
        D = self.D if D is None else D
        if self.n == 0:
            return D @ u
        # balance first: telescope matrices mix torques of 1e10 N m with rates of 1e-5
        # rad/s, and the Schur form loses digits on the unbalanced matrix
        if A is self.A:  # the open loop's split, made once
            Ab, sc, T, Z, k, _ = self._open_split()
        else:
            Ab, (sc, _) = sla.matrix_balance(A, permute=False, separate=True)
            T, Z, k, _ = self._marginal_split(Ab)
        bu = (B @ u) / sc
        if k == 0:
            if A is self.A:  # the open loop's LU, made once: O(n^2) per forcing
                if self._steady_lu is None:
                    self._steady_lu = sla.lu_factor(Ab)
                xb = sla.lu_solve(self._steady_lu, -bu)
            else:
                xb = np.linalg.solve(Ab, -bu)
            return C @ (sc * xb) + D @ u
        z = Z.conj().T @ bu
        z2 = np.linalg.solve(T[k:, k:], -z[k:]) if k < self.n else np.zeros(0)
        y = ((C * sc[None, :]) @ Z[:, k:]) @ z2 + D @ u
        return y.real


@keywords
def as_loop(plant, *, name: str = "plant") -> LinearLoop:
    """A ``LinearLoop`` from a plant or from a model with a ``.plant`` attribute.

    Parameters
    ----------
    plant : plant or model or LinearLoop
        A plant of the convention, a model with a ``.plant``, or a loop (returned as
        it is). A model with ``controller == "sampled"`` gives the loop whose responses
        are the sampled loop's (``LinearLoop(sampled=...)``, from
        :func:`toolkit.linear.sampled.sampled_of`).
    name : str
        The loop's name, for messages.
    """
    if isinstance(plant, LinearLoop):
        return plant
    return LinearLoop(plant_of(plant), name, sampled=sampled_of(plant))


@keywords
def coulomb_torque(friction, *, name: str = "friction") -> tuple[float, float]:
    """``(Tc, Ts)`` of a friction law (``Karnopp`` or anything with ``Tc`` and ``Ts``).

    Parameters
    ----------
    friction : friction law
        Anything with ``Tc`` (and optionally ``Ts``; default ``Tc``), plant units.
    name : str
        What the law is, for the error message.
    """
    if not hasattr(friction, "Tc"):
        raise check.ParameterTypeError(
            name, f"{name} must be a friction law with attributes Tc and Ts (for "
                  f"example toolkit.friction.karnopp.Karnopp), got {type(friction).__name__}")
    Tc = check.positive(f"{name}.Tc", friction.Tc)
    Ts = check.positive(f"{name}.Ts", getattr(friction, "Ts", Tc))
    return Tc, Ts


@keywords
def exogenous_vector(loop: LinearLoop, *, rate=None, inputs=None, need_rate=False) -> np.ndarray:
    """Constant input vector from ``rate`` (to the input ``rate``) and ``inputs``.

    Parameters
    ----------
    loop : LinearLoop
        The loop.
    rate : float, optional
        The tracking rate, rad/s, > 0, for the input ``rate``.
    inputs : dict of str to float, optional
        Constant values of other inputs, in the plant's units (not ``friction``).
    need_rate : bool
        Refuse a loop with a ``rate`` input when neither ``rate`` nor ``inputs``
        gives it.
    """
    u = np.zeros(len(loop.inputs))
    inputs = {} if inputs is None else dict(inputs)
    if rate is not None:
        r = check.positive("rate", rate)
        if "rate" not in loop.inputs:
            raise check.ParameterError(
                "rate", f"rate was given ({rate!r}) but {loop.name} has no input named "
                        f"'rate'; inputs are {list(loop.inputs)}")
        inputs["rate"] = r
    elif need_rate and "rate" in loop.inputs and "rate" not in inputs:
        raise check.ParameterError(
            "rate", "rate must be given (tracking rate, rad/s, > 0) for a plant with "
                    "a 'rate' input")
    for key, val in inputs.items():
        if key == "friction":
            raise check.ParameterError(
                "inputs", "inputs must not set 'friction'; the friction law drives it")
        u[loop.inp(key)] = check.real_scalar(f"inputs[{key!r}]", val)
    return u


# ---------------------------------------------------------------------------------------
# the wheel's dither motion: single-harmonic balance with the friction's DF
# ---------------------------------------------------------------------------------------
@keywords
def wheel_amplitude_balance(h_dv, h_fv, drive, bias, Tc):
    """Wheel dither amplitude ``a`` from ``a |1 + H_fv N(a, bias)| = |H_dv| drive``.

    Parameters
    ----------
    h_dv, h_fv : complex
        Responses from the dither input and from the friction input to the wheel rate at
        the dither frequency, plant with the friction input open.
    drive : float
        Amplitude of the commanded dither's fundamental, rad/s.
    bias : float
        Slow wheel rate, rad/s (the bias of the bias-plus-sinusoid DF).
    Tc : float
        Coulomb torque, N m.

    Returns
    -------
    a : float
        The wheel amplitude (rad/s), or 0.0 when the commanded dither cannot carry the
        wheel through zero velocity (no root with ``a > |bias|``).
    roots : list of float
        Every root found on a fine scan (more than one: an ambiguous balance).
    """
    target = abs(h_dv) * drive
    b = abs(bias)
    if target <= b:
        return 0.0, []

    def g(a):
        return a * np.abs(1.0 + h_fv * bias_amplitude_gain(a, b, Tc)) - target

    relay = float(bias_describing_function(1.0, 0.0, Tc)[0])  # a N(a, 0), N m
    hi = target + abs(h_fv) * relay + b
    lo = max(b, 1e-12 * hi)
    grid = np.geomspace(lo, hi, 200) if b == 0 else b + np.geomspace(1e-9 * hi, hi, 200)
    vals = g(grid)
    idx = np.nonzero(np.sign(vals[:-1]) * np.sign(vals[1:]) <= 0)[0]
    roots = [brentq(lambda x: float(g(x)), grid[i], grid[i + 1], xtol=1e-14 * hi,
                    rtol=1e-13) for i in idx]
    if not roots:
        return 0.0, []
    return roots[0], roots


# ---------------------------------------------------------------------------------------
# averaged system
# ---------------------------------------------------------------------------------------
@keywords
@dataclass(frozen=True, repr=False)
class AveragedSystem(_summary.Summary):
    """The averaged linear system of eq. 15 and the quantities it was built from.

    Parameters
    ----------
    matrices, valid, reason, commanded_amplitude, wheel_amplitude, wheel_phasor, frequency
        The attributes of the same names.
    waveform, k, k_o, slow_wheel_rate, linear_band_ratio, linear_band_limit, in_linear_band
        The attributes of the same names.
    roots, discrete
        The attributes of the same names.

    Attributes
    ----------
    sys : control.StateSpace or None
        The plant with its friction input closed by the linearised smooth image
        ``T = k v`` (inputs: the plant's inputs, ``friction`` now an extra torque; outputs:
        the plant's outputs), built on first use from ``matrices``. ``None`` when
        ``valid`` is False.
    matrices : toolkit.linear.plant.PlantMatrices or None
        The same system as arrays and labels (no python-control object).
    valid : bool
        False when the averaging does not apply (the dither cannot reverse the wheel).
    reason : str
        Why the result is valid or not.
    commanded_amplitude : float
        Commanded dither amplitude, rad/s (at the plant's ``dither`` input).
    wheel_amplitude : float
        Amplitude of the dither's fundamental in the wheel rate, rad/s.
    wheel_phasor : complex
        Phasor of the wheel rate's dither fundamental (sine reference: the wheel rate is
        ``Im(wheel_phasor exp(j w0 t))``), rad/s; ``|wheel_phasor| = wheel_amplitude``.
    frequency : float
        Dither frequency, Hz.
    waveform : str
        Dither waveform.
    k : float
        Linearised smooth-image gain dT̂/dv at v = 0 (eq. 13), N m / (rad/s), < 0.
    k_o : float or None
        The paper's eq. 14 gain k_o = k k_r (N m per rad/s of *commanded* rate), where
        k_r = slow wheel rate / tracking rate; None without a tracking rate.
    slow_wheel_rate : float
        Steady wheel rate of the averaged system at the given inputs, rad/s.
    linear_band_ratio : float
        ``slow_wheel_rate / wheel_amplitude``.
    linear_band_limit : float
        The ratio at which the linearised smooth image is 5 % off (``linear_band(0.05)``).
    in_linear_band : bool
        ``linear_band_ratio <= linear_band_limit``.
    roots : tuple of float
        All wheel amplitudes satisfying the harmonic balance (one when unambiguous).
    discrete : control.StateSpace or None
        For an axis whose controller is sampled: the averaged loop at its sampling
        instants, a python-control discrete-time system (``dt = 1 / sample_rate``; the
        smooth image's viscous gain closed in the continuous mechanics, then the
        mechanics held and sampled with the controller and its delay,
        :func:`toolkit.models.servo.sampled_systems`; inputs ``rate`` and ``dither``);
        None for a continuous controller or an invalid averaging.
    """

    matrices: PlantMatrices | None = field(repr=False)
    valid: bool
    reason: str
    commanded_amplitude: float
    wheel_amplitude: float
    wheel_phasor: complex
    frequency: float
    waveform: str
    k: float
    k_o: float | None
    slow_wheel_rate: float
    linear_band_ratio: float
    linear_band_limit: float
    in_linear_band: bool
    roots: tuple = field(default=())
    discrete: object = field(default=None, repr=False)

    @cached_property
    def sys(self):
        """The averaged system as a ``control.StateSpace`` (None when not valid)."""
        return None if self.matrices is None else self.matrices.statespace()

    def _summary(self):
        title = (f"AveragedSystem: {self.waveform} dither at {self.frequency:.4g} Hz, "
                 f"{'valid' if self.valid else 'not valid'}")
        return title, [
            ("commanded amplitude", self.commanded_amplitude, "deg/s"),
            ("wheel amplitude", self.wheel_amplitude, "deg/s"),
            ("gain k (eq. 13)", self.k, "N m s/rad"), ("gain k_o (eq. 14)", self.k_o, "N m s/rad"),
            ("slow wheel rate", self.slow_wheel_rate, "mdeg/s"),
            ("linear band ratio", self.linear_band_ratio, "1"),
            ("linear band limit", self.linear_band_limit, "1"),
            ("in linear band", self.in_linear_band, ""),
            ("states", None if self.matrices is None else self.matrices.n, ""),
            ("reason", self.reason, "")]


@keywords
def dither_parameters(dither, *, name: str = "dither") -> tuple[float, float, str]:
    """``(amplitude rad/s, frequency Hz, waveform)`` of a dither object.

    Parameters
    ----------
    dither : Dither
        Anything with ``amplitude`` (rad/s), ``frequency`` (Hz) and optionally
        ``waveform`` (default sine).
    name : str
        What the dither is, for the error message.
    """
    for attr in ("amplitude", "frequency"):
        if not hasattr(dither, attr):
            raise check.ParameterTypeError(
                name, f"{name} must have attributes amplitude (rad/s), frequency (Hz) "
                      f"and waveform, for example toolkit.friction.dither.Dither; got "
                      f"{type(dither).__name__}")
    d0 = check.positive(f"{name}.amplitude", dither.amplitude)
    f0 = check.positive(f"{name}.frequency", dither.frequency)
    wf = check.choice(f"{name}.waveform", getattr(dither, "waveform", "sine"), WAVEFORMS)
    return d0, f0, wf


@keywords
def averaged_system(plant, friction, dither, *, rate=None, inputs=None) -> AveragedSystem:
    """Averaged linear system of a dithered plant with dry friction (paper eq. 15).

    Parameters
    ----------
    plant : control.StateSpace or model
        Continuous plant following docs/conventions.md (input ``friction``, output
        ``velocity``, exogenous input ``dither``), or a model with ``.plant``.
    friction : Karnopp
        The friction law; its Coulomb torque ``Tc`` (N m) gives the smooth image.
    dither : Dither
        Commanded dither: ``amplitude`` (rad/s, at the ``dither`` input), ``frequency``
        (Hz) and ``waveform``. Only ``"sine"`` is averaged here (see Notes).
    rate : float, optional
        Tracking rate at the input ``rate``, rad/s, > 0.
    inputs : dict, optional
        Other exogenous inputs held constant, by name.

    Returns
    -------
    AveragedSystem

    Notes
    -----
    *Wheel amplitude.* The smooth image (eq. 12) takes the dither amplitude at the wheel,
    not the commanded one (the paper equates them). With the friction input open, the
    wheel-rate phasor at w0 is ``V = H_dv D + H_fv T1`` and the friction's fundamental is
    ``T1 = -N(a, v_s) V`` with ``N`` the bias-plus-sinusoid describing function of the
    relay ``Tc sgn`` (real, [2]_), so ``a = |V|`` solves
    ``a |1 + H_fv N(a, v_s)| = |H_dv| d0``, found by ``brentq``. Assumed: the wheel's
    dither motion is a single harmonic (the friction's odd harmonics are filtered by the
    wheel's inertia) and the slow wheel rate ``v_s`` is a constant bias over one period.

    *Closing the loop.* The friction input is closed with ``T = k v``,
    ``k = linear_gain(Tc, a)`` (eq. 13), which makes the averaged friction a viscous
    damping. The paper's eq. 15 writes the same torque as ``k_o r`` fed forward
    (``B_ro = B_r + k_o B_f``, "B_n" in eq. 15b is a typo for B_f); the two agree when
    ``v = k_r r`` holds, and the feedback form also holds during transients.

    *Validity.* The line is within 5 % of the smooth image for
    ``|v_s| / a <= linear_band(0.05)`` (issue "theory" item 2); outside it the result is
    still returned, with ``in_linear_band=False``. If the commanded dither cannot carry
    the wheel through zero (no root with ``a > |v_s|``) the averaging does not apply and
    ``valid`` is False.

    References
    ----------
    .. [1] Gawronski and Parvin 1997, eq. 8, 10-15.
    .. [2] Gelb and Vander Velde 1968, bias-plus-sinusoid DF of the ideal relay.
    """
    loop = as_loop(plant)
    Tc, _ = coulomb_torque(friction)
    d0, f0, wf = dither_parameters(dither)
    if wf != "sine":
        raise check.ParameterError(
            "dither.waveform", f"dither.waveform must be 'sine' for averaged_system (the wheel "
                               f"motion of other waveforms is not a single harmonic), got {wf!r}")
    i_d = loop.inp("dither")
    u = exogenous_vector(loop, rate=rate, inputs=inputs)
    w0 = 2.0 * math.pi * f0
    H = loop.freqresp([w0], [i_d, loop.i_f], [loop.o_v])[0, 0]
    h_dv, h_fv = complex(H[0]), complex(H[1])
    band = float(linear_band(tol=0.05, waveform="sine"))

    # slow wheel rate and wheel amplitude depend on each other through k; iterate
    v_s = float(loop.steady_outputs(u)[loop.o_v])
    # the closed loop's steady wheel rate from the open loop's: closing T = k v on a
    # steady state v = v_exo + h_f T gives v = v_exo / (1 - k h_f) (one steady state of
    # the open loop per unit friction instead of an ordered Schur form per iteration)
    e_f = np.zeros(len(loop.inputs))
    e_f[loop.i_f] = 1.0
    v_exo, h_f = v_s, float(loop.steady_outputs(e_f)[loop.o_v])
    a, roots, k, closed = 0.0, [], 0.0, None
    for _ in range(50):
        a, roots = wheel_amplitude_balance(h_dv, h_fv, d0, v_s, Tc)
        if a <= 0.0:
            break
        k = float(linear_gain(Tc, a, waveform="sine"))
        closed = _close(loop, k)
        v_new = v_exo / (1.0 - k * h_f)
        if abs(v_new - v_s) <= 1e-12 * max(abs(v_new), a):
            v_s = v_new
            break
        v_s = v_new
    k_r_rate = u[loop.inputs.index("rate")] if "rate" in loop.inputs else 0.0
    k_o = k * v_s / k_r_rate if (k_r_rate and a > 0.0) else None
    if a <= 0.0:
        return AveragedSystem(
            matrices=None, valid=False,
            reason=(f"the commanded dither ({d0:.4g} rad/s at {f0:g} Hz) cannot carry the "
                    f"wheel through zero rate against Coulomb friction Tc={Tc:.4g} N m "
                    f"(|H_dv| d0 = {abs(h_dv) * d0:.4g} rad/s, slow wheel rate "
                    f"{v_s:.4g} rad/s): no smooth image"),
            commanded_amplitude=d0, wheel_amplitude=0.0, wheel_phasor=0j, frequency=f0,
            waveform=wf, k=0.0, k_o=None, slow_wheel_rate=v_s,
            linear_band_ratio=math.inf, linear_band_limit=band, in_linear_band=False,
            roots=())
    n_a = float(bias_amplitude_gain(a, v_s, Tc))
    phasor = h_dv * d0 / (1.0 + h_fv * n_a)
    ratio = abs(v_s) / a
    A, B, C, D = closed
    averaged = plant_matrices(A, B, C, D, loop.inputs, loop.outputs, loop.states,
                              name="averaged")
    inside = ratio <= band
    reason = ("averaging applies; slow wheel rate inside the linear band" if inside else
              f"slow wheel rate / wheel amplitude = {ratio:.3g} exceeds the 5 % linear band "
              f"{band:.3g}: the linearised smooth image is off by more than 5 %")
    if len(roots) > 1:
        reason += f"; the harmonic balance has {len(roots)} roots, the smallest is used"
    discrete = None if loop.sampled is None or not hasattr(loop.sampled, "averaged") \
        else loop.sampled.averaged(k)
    return AveragedSystem(
        matrices=averaged, valid=True, reason=reason, commanded_amplitude=d0, wheel_amplitude=a,
        wheel_phasor=phasor, frequency=f0, waveform=wf, k=k, k_o=k_o, slow_wheel_rate=v_s,
        linear_band_ratio=ratio, linear_band_limit=band, in_linear_band=inside,
        roots=tuple(roots), discrete=discrete)


def _close(loop: LinearLoop, k: float):
    """Matrices of the plant with ``friction = k velocity + friction_extra`` (feedback)."""
    # u = r + K y with K = k e_f e_v^T: as D[v, f] = 0, (I - K D)^{-1} = I + K D and
    # (I + K D) K = K, so the loop closes without a solve
    bf, dv = loop.B[:, loop.i_f], loop.D[loop.o_v]
    cv, df = loop.C[loop.o_v], loop.D[:, loop.i_f]
    return (loop.A + k * np.outer(bf, cv), loop.B + k * np.outer(bf, dv),
            loop.C + k * np.outer(df, cv), loop.D + k * np.outer(df, dv))
