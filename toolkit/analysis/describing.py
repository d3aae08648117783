"""The describing-function pieces of the harmonic balance of a friction loop.

The bias-plus-sinusoid describing function of the Coulomb law (or of a Stribeck curve's
level), the DC balance that fixes the bias (the mean velocity) of a loop with exogenous
inputs, the Loeb stability test of a harmonic-balance solution, and the biased Coulomb
element that python-control's describing-function response draws. The prediction that
combines them is :func:`toolkit.analysis.harmonic.predict_df`.

References
----------
.. [1] A. Gelb and W. E. Vander Velde, "Multiple-Input Describing Functions and
   Nonlinear System Design", McGraw-Hill 1968: sinusoidal and bias-plus-sinusoid
   describing functions, the Loeb stability criterion.
"""

from __future__ import annotations

import math

import numpy as np

from toolkit.core.roots import brentq
from toolkit.core.signature import keywords
from toolkit.friction import bias_describing_function
from toolkit.linear.eigen import eigenvalues
from toolkit.linear.freqresp import frequency_response

__all__ = ["loop_response", "bias_df", "coulomb_bias_df", "dc_bias", "dc_balance_problem",
           "loeb", "biased_coulomb", "SampledLoop", "sampled_loop"]


@keywords
def loop_response(A, b, c, *, omega, form=None):
    """``c (j w I - A)^{-1} b`` for every ``w`` in ``omega``: O(n^2) Hessenberg solves for a
    scan, a dense solve for a few frequencies (the refinement steps) unless a reduction
    of ``A`` is given, which then serves them too (O(n^2) each instead of O(n^3)).

    Parameters
    ----------
    A : ndarray, shape (n, n)
        State matrix of the loop.
    b : ndarray, shape (n,)
        Input column of the friction.
    c : ndarray, shape (n,)
        Output row of the velocity.
    omega : array_like
        Angular frequencies, rad/s.
    form : toolkit.linear.freqresp.HessenbergForm, optional
        A reduction of ``A`` made earlier, used for every frequency.

    Returns
    -------
    ndarray of complex
        The loop's response from friction to velocity at each frequency.
    """
    return frequency_response(A, b, c, omega, form=form)[:, 0, 0]


@keywords
def bias_df(A, B, *, Tc):
    """Gains ``(N_A, N_B)`` of the bias-plus-sinusoid describing function of the law.

    Parameters
    ----------
    A : float or array_like
        Amplitude of the sinusoid at the law's input, rad/s.
    B : float or array_like
        Bias at the law's input, rad/s.
    Tc : float or StribeckLevel
        Coulomb level, N m; a Stribeck law's level
        (:class:`toolkit.friction.law_analysis.StribeckLevel`) gives its own gains.

    Returns
    -------
    tuple
        ``(N_A, N_B)``, broadcast over ``A`` and ``B``.

    See Also
    --------
    coulomb_bias_df : the same at one amplitude, as floats.
    toolkit.friction.bias_describing_function : the Coulomb law's gains.
    """
    if hasattr(Tc, "bias_df"):
        return Tc.bias_df(A, B)
    return bias_describing_function(A, B, Tc=Tc)


@keywords
def coulomb_bias_df(A, B, *, Tc):
    """:func:`bias_df` at one amplitude and bias, as a pair of floats.

    Parameters
    ----------
    A : float
        Amplitude of the sinusoid at the law's input, rad/s.
    B : float
        Bias at the law's input, rad/s.
    Tc : float or StribeckLevel
        Coulomb level, N m.

    Returns
    -------
    tuple of float
        ``(N_A, N_B)``.

    See Also
    --------
    bias_df : the gains over arrays.
    """
    NA, NB = bias_df(A, B, Tc=Tc)
    return float(NA), float(NB)


class _NoBalance(ValueError):
    """The DC balance of the mean velocity has no solution."""


@keywords
def dc_bias(A, *, Tc, v_e0, h0):
    """Mean velocity B with B = v_e0 + h0 * mean(T), mean(T) = -N_B(A, B) B.

    Parameters
    ----------
    A : float
        Amplitude of the velocity's sinusoid, rad/s.
    Tc : float or StribeckLevel
        Coulomb level, N m.
    v_e0 : float
        The steady velocity the exogenous inputs give without friction, rad/s.
    h0 : float
        The DC gain from a constant friction torque to the velocity (0 with integral
        action: then B = v_e0 exactly).

    Returns
    -------
    float
        The bias B, rad/s.

    Raises
    ------
    ValueError
        When the balance has no solution between 0 and ``v_e0``
        (:func:`dc_balance_problem` says so without raising).
    """
    if v_e0 == 0.0 or abs(h0) < 1e-14:
        return v_e0

    def f(B):
        _, NB = coulomb_bias_df(A, B, Tc=Tc)
        return B + h0 * NB * B - v_e0

    lo, hi = sorted((0.0, v_e0))
    flo, fhi = f(lo if lo != 0.0 else 1e-300 * np.sign(v_e0)), f(hi)
    if fhi == 0.0:
        return hi
    if np.sign(flo) == np.sign(fhi):
        raise _NoBalance(f"the DC balance of the mean velocity has no solution between 0 "
                         f"and {v_e0:.6g} (DC gain from friction to velocity {h0:.6g})")
    return brentq(f, lo, hi, xtol=1e-15 * abs(v_e0))


@keywords
def dc_balance_problem(A, *, Tc, v_e0, h0) -> str:
    """Why :func:`dc_bias` has no solution at amplitude ``A``, ``""`` when it has one.

    Parameters
    ----------
    A : float
        Amplitude of the velocity's sinusoid, rad/s.
    Tc : float or StribeckLevel
        Coulomb level, N m.
    v_e0 : float
        The steady velocity the exogenous inputs give without friction, rad/s.
    h0 : float
        The DC gain from a constant friction torque to the velocity.

    Returns
    -------
    str

    See Also
    --------
    dc_bias : the balance itself.
    """
    try:
        dc_bias(A, Tc=Tc, v_e0=v_e0, h0=h0)
    except _NoBalance as e:
        return str(e)
    return ""


@keywords
def loeb(loop, *, amplitude, omega, Tc, bias) -> bool:
    """Loeb criterion via the equivalent-gain loop: the pair near ``j omega`` must move
    into the left half-plane as the amplitude grows (and out of it as it shrinks).

    Parameters
    ----------
    loop : Loop
        The split loop.
    amplitude : float
        Velocity amplitude of the harmonic-balance solution, rad/s.
    omega : float
        Its angular frequency, rad/s.
    Tc : float or StribeckLevel
        Coulomb level, N m.
    bias : callable
        The bias at an amplitude (:func:`dc_bias` of the loop).

    Returns
    -------
    bool
        True when the solution is stable.
    """
    re = []
    for f in (1 + 1e-4, 1 - 1e-4):
        aa = amplitude * f
        N = coulomb_bias_df(aa, bias(aa), Tc=Tc)[0]
        lam = eigenvalues(loop.A - N * np.outer(loop.b, loop.c))
        re.append(lam[np.argmin(np.abs(lam - 1j * omega))].real)
    return bool(re[0] < 0 < re[1])


@keywords
def biased_coulomb(Tc, *, v_e0, h0):
    """Coulomb element seen by the sinusoidal part of B(A) + A sin(theta) (for plotting).

    The class is made on first use: its base, ``toolkit.friction.CoulombFriction``,
    imports python-control, which the predictions themselves do not need.

    Parameters
    ----------
    Tc : float
        Coulomb level, N m.
    v_e0 : float
        The steady velocity the exogenous inputs give without friction, rad/s.
    h0 : float
        The DC gain from a constant friction torque to the velocity.

    Returns
    -------
    toolkit.friction.CoulombFriction
        Whose describing function at amplitude A is ``N_A(A, B(A))``.
    """
    from toolkit.friction import CoulombFriction  # imports python-control: on first use

    class _BiasedCoulomb(CoulombFriction):
        def __init__(self, Tc, v_e0, h0):
            super().__init__(Tc)
            self.v_e0, self.h0 = v_e0, h0

        def _describing_function(self, A):
            def one(a):
                if not a > 0:  # NaN stays NaN; A = 0 is the relay's infinite gain
                    return math.inf if a == 0 else math.nan
                return coulomb_bias_df(a, dc_bias(a, Tc=self.Tc, v_e0=self.v_e0,
                                                  h0=self.h0), Tc=self.Tc)[0]

            return np.vectorize(one, otypes=[float])(A)

    return _BiasedCoulomb(Tc, v_e0, h0)


@keywords
class SampledLoop:
    """The friction loop of an axis whose controller is sampled, as the describing
    function reads it: its response from the friction to the velocity (and to each
    output) on ``z = exp(j w Ts)`` with the zero-order hold and the computation delay
    (:func:`toolkit.models.servo_response.hybrid_response`, whose assumption it shares: the
    friction's fundamental only, the held drive's images left out of the balance), and
    the Loeb test on the sampled equivalent-gain loop.

    Parameters
    ----------
    model : toolkit.models.telescope.TelescopeModel
        The axis (``controller = "sampled"``).

    Attributes
    ----------
    model : toolkit.models.telescope.TelescopeModel
        The axis.
    sample_period : float
        ``1 / sample_rate``, s.
    nyquist : float
        ``pi / sample_period``, rad/s: the highest frequency the scan for the phase
        crossovers reaches (a cycle of the sampled loop above it is an alias).
    """

    def __init__(self, model):
        self.model = model
        self.sample_period = 1.0 / model.sample_rate
        self.nyquist = math.pi / self.sample_period

    def response(self, omega) -> np.ndarray:
        """The response from the friction to the velocity at ``omega``.

        Parameters
        ----------
        omega : array_like
            Angular frequencies, rad/s, > 0.
        """
        from toolkit.models.servo_response import hybrid_response

        return hybrid_response(self.model, np.atleast_1d(omega), input_names=["friction"],
                               outputs=["velocity"])[:, 0, 0]

    def outputs(self, omega: float, names) -> np.ndarray:
        """The responses from the friction to the outputs ``names`` at ``omega``.

        Parameters
        ----------
        omega : float
            Angular frequency, rad/s.
        names : sequence of str
            Output names.
        """
        from toolkit.models.servo_response import hybrid_response

        return hybrid_response(self.model, [omega], input_names=["friction"],
                               outputs=list(names))[0, :, 0]

    def loeb(self, *, amplitude, omega, Tc, bias) -> bool:
        """Loeb criterion on the sampled equivalent-gain loop (friction ``-N_A v``
        closed in the continuous mechanics, then sampled, :func:`loeb`'s test on its
        poles ``log(z) / Ts`` near ``j omega``).

        Parameters
        ----------
        amplitude : float
            Velocity amplitude of the harmonic-balance solution, rad/s.
        omega : float
            Its angular frequency, rad/s.
        Tc : float or StribeckLevel
            Coulomb level, N m.
        bias : callable
            The bias at an amplitude.
        """
        from toolkit.models.servo import s_poles, sampled_closed_loop

        re = []
        for f in (1 + 1e-4, 1 - 1e-4):
            aa = amplitude * f
            N = coulomb_bias_df(aa, bias(aa), Tc=Tc)[0]
            A, _ = sampled_closed_loop(self.model, friction_gain=N)
            lam = s_poles(np.linalg.eigvals(A), self.sample_period)
            re.append(lam[np.argmin(np.abs(lam - 1j * omega))].real)
        return bool(re[0] < 0 < re[1])


@keywords
def sampled_loop(model) -> SampledLoop | None:
    """The :class:`SampledLoop` of a model whose controller is sampled, else None.

    Parameters
    ----------
    model : object
        A model (``toolkit.models.telescope.TelescopeModel``) or a plant; anything
        without ``controller == "sampled"`` gives None.
    """
    if getattr(model, "controller", "continuous") != "sampled":
        return None
    return SampledLoop(model)
