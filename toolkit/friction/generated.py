"""Numeric friction formulas, generated from the sympy derivations in ``theory/``.

Do not edit: this file is written by ``python -m theory.codegen`` and a test checks that
regenerating it gives identical bytes. Each function is vectorised (numpy broadcasting)
and returns a numpy array; out-of-branch evaluations inside ``numpy.where`` are
discarded, so their floating-point warnings are silenced.
"""
# ruff: noqa: E501

import numpy
import scipy.special

WAVEFORMS = ('sine', 'triangle', 'square', 'gaussian')


def smooth_image_sine(v, T_c, d_0):
    """Friction torque T_hat(v), N m: theory.smooth_image.smooth_image('sine')."""
    with numpy.errstate(invalid="ignore", divide="ignore", over="ignore"):
        return numpy.where(numpy.greater(d_0, abs(v)), -2*T_c*numpy.arcsin(v/d_0)/numpy.pi, -T_c*numpy.sign(v))


def smooth_image_triangle(v, T_c, d_0):
    """Friction torque T_hat(v), N m: theory.smooth_image.smooth_image('triangle')."""
    with numpy.errstate(invalid="ignore", divide="ignore", over="ignore"):
        return numpy.where(numpy.greater(d_0, abs(v)), -T_c*v/d_0, -T_c*numpy.sign(v))


def smooth_image_square(v, T_c, d_0):
    """Friction torque T_hat(v), N m: theory.smooth_image.smooth_image('square')."""
    with numpy.errstate(invalid="ignore", divide="ignore", over="ignore"):
        return numpy.where(numpy.greater(d_0, abs(v)), 0.0, numpy.where(numpy.equal(d_0, abs(v)), -1/2*T_c*numpy.sign(v), -T_c*numpy.sign(v)))


def smooth_image_gaussian(v, T_c, d_0):
    """Friction torque T_hat(v), N m: theory.smooth_image.smooth_image('gaussian')."""
    with numpy.errstate(invalid="ignore", divide="ignore", over="ignore"):
        return -T_c*scipy.special.erf((1/2)*numpy.sqrt(2)*v/d_0)


def linear_gain_sine(T_c, d_0):
    """dT_hat/dv at 0, N m s/rad: theory.linearisation.linear_gain('sine')."""
    with numpy.errstate(invalid="ignore", divide="ignore", over="ignore"):
        return -2*T_c/(numpy.pi*d_0)


def linear_gain_triangle(T_c, d_0):
    """dT_hat/dv at 0, N m s/rad: theory.linearisation.linear_gain('triangle')."""
    with numpy.errstate(invalid="ignore", divide="ignore", over="ignore"):
        return -T_c/d_0


def linear_gain_square(T_c, d_0):
    """dT_hat/dv at 0, N m s/rad: theory.linearisation.linear_gain('square')."""
    with numpy.errstate(invalid="ignore", divide="ignore", over="ignore"):
        return numpy.zeros(numpy.broadcast(T_c, d_0).shape) + (0)


def linear_gain_gaussian(T_c, d_0):
    """dT_hat/dv at 0, N m s/rad: theory.linearisation.linear_gain('gaussian')."""
    with numpy.errstate(invalid="ignore", divide="ignore", over="ignore"):
        return -numpy.sqrt(2)*T_c/(numpy.sqrt(numpy.pi)*d_0)


def linearisation_error_sine(x):
    """Relative error of the tangent at ``x = |v|/d0 > 0``: theory.linearisation.relative_error('sine')."""
    with numpy.errstate(invalid="ignore", divide="ignore", over="ignore"):
        return numpy.where(numpy.less(x, 1), abs(x/numpy.arcsin(x) - 1), abs(2*x - numpy.pi)/numpy.pi)


def linearisation_error_triangle(x):
    """Relative error of the tangent at ``x = |v|/d0 > 0``: theory.linearisation.relative_error('triangle')."""
    with numpy.errstate(invalid="ignore", divide="ignore", over="ignore"):
        return numpy.where(numpy.less(x, 1), 0.0, abs(x - 1))


def linearisation_error_square(x):
    """Relative error of the tangent at ``x = |v|/d0 > 0``: theory.linearisation.relative_error('square')."""
    with numpy.errstate(invalid="ignore", divide="ignore", over="ignore"):
        return numpy.where(numpy.less(x, 1), 0.0, 1.0)


def linearisation_error_gaussian(x):
    """Relative error of the tangent at ``x = |v|/d0 > 0``: theory.linearisation.relative_error('gaussian')."""
    with numpy.errstate(invalid="ignore", divide="ignore", over="ignore"):
        return abs(numpy.sqrt(2)*x - numpy.sqrt(numpy.pi)*scipy.special.erf((1/2)*numpy.sqrt(2)*x))/(numpy.sqrt(numpy.pi)*scipy.special.erf((1/2)*numpy.sqrt(2)*x))


def describing_function_coulomb(A, T_c):
    """DF of F = Tc sgn, 4 Tc/(pi A): theory.describing.coulomb_describing_function()."""
    with numpy.errstate(invalid="ignore", divide="ignore", over="ignore"):
        return 4*T_c/(numpy.pi*A)


def bias_describing_function_amplitude(A, B, T_c):
    """N_A of Tc sgn(B + A sin): theory.describing.bias_describing_function()[0]."""
    with numpy.errstate(invalid="ignore", divide="ignore", over="ignore"):
        return numpy.where(numpy.equal(B, 0), 4*T_c/(numpy.pi*A), numpy.where(numpy.greater(A, abs(B)), 4*T_c*numpy.sqrt(1 - (B/A)**2)/(numpy.pi*A), 0.0))


def bias_describing_function_bias(A, B, T_c):
    """N_B of Tc sgn(B + A sin): theory.describing.bias_describing_function()[1]."""
    with numpy.errstate(invalid="ignore", divide="ignore", over="ignore"):
        return numpy.where(numpy.equal(B, 0), 2*T_c/(numpy.pi*A), numpy.where(numpy.greater(A, abs(B)), 2*T_c*numpy.arcsin(B/A)/(numpy.pi*B), numpy.where(numpy.equal(B, 0), 0.0, T_c/abs(B))))


def describing_function_sine(A, T_c, d_0):
    """DF of the sine-dithered law: theory.describing.dithered_describing_function('sine')."""
    with numpy.errstate(invalid="ignore", divide="ignore", over="ignore"):
        return numpy.where(numpy.less(A, d_0), 8*T_c*(-(scipy.special.elliprd(0, 1 - ((A/d_0)**2), 1)/3) + scipy.special.ellipk((A/d_0)**2))/(numpy.pi**2*d_0), 8*T_c*scipy.special.ellipe((d_0/A)**2)/(numpy.pi**2*A))


def describing_function_triangle(A, T_c, d_0):
    """DF of the triangle-dithered law: theory.describing.dithered_describing_function('triangle')."""
    with numpy.errstate(invalid="ignore", divide="ignore", over="ignore"):
        return numpy.where(numpy.less_equal(A, d_0), T_c/d_0, 2*T_c*(numpy.arcsin(d_0/A) + d_0*numpy.sqrt(1 - (d_0/A)**2)/A)/(numpy.pi*d_0))


def describing_function_square(A, T_c, d_0):
    """DF of the square-dithered law: theory.describing.dithered_describing_function('square')."""
    with numpy.errstate(invalid="ignore", divide="ignore", over="ignore"):
        return numpy.where(numpy.less_equal(A, d_0), 0.0, 4*T_c*numpy.sqrt(1 - (d_0/A)**2)/(numpy.pi*A))


def describing_function_gaussian(A, T_c, d_0):
    """DF of the gaussian-dithered law: theory.describing.dithered_describing_function('gaussian')."""
    with numpy.errstate(invalid="ignore", divide="ignore", over="ignore"):
        return numpy.sqrt(2)*T_c*(scipy.special.i0e((A*((1/2)/d_0))**2) + scipy.special.i1e((A*((1/2)/d_0))**2))/(numpy.sqrt(numpy.pi)*d_0)


def zero_bias_gain_sine(A, T_c, d_0):
    """N_B(A, B -> 0) of the sine-dithered law, N m s/rad: theory.describing.zero_bias_gain('sine')."""
    with numpy.errstate(invalid="ignore", divide="ignore", over="ignore"):
        return numpy.where(numpy.less(A, d_0), 4*T_c*scipy.special.ellipk((A/d_0)**2)/(numpy.pi**2*d_0), 4*T_c*scipy.special.ellipk((d_0/A)**2)/(numpy.pi**2*A))


def zero_bias_gain_triangle(A, T_c, d_0):
    """N_B(A, B -> 0) of the triangle-dithered law, N m s/rad: theory.describing.zero_bias_gain('triangle')."""
    with numpy.errstate(invalid="ignore", divide="ignore", over="ignore"):
        return numpy.where(numpy.less_equal(A, d_0), T_c/d_0, 2*T_c*numpy.arcsin(d_0/A)/(numpy.pi*d_0))


def zero_bias_gain_square(A, T_c, d_0):
    """N_B(A, B -> 0) of the square-dithered law, N m s/rad: theory.describing.zero_bias_gain('square')."""
    with numpy.errstate(invalid="ignore", divide="ignore", over="ignore"):
        return numpy.where(numpy.less(A, d_0), 0.0, 2*T_c/(numpy.pi*A*numpy.sqrt(1 - (d_0/A)**2)))


def zero_bias_gain_gaussian(A, T_c, d_0):
    """N_B(A, B -> 0) of the gaussian-dithered law, N m s/rad: theory.describing.zero_bias_gain('gaussian')."""
    with numpy.errstate(invalid="ignore", divide="ignore", over="ignore"):
        return numpy.sqrt(2)*T_c*scipy.special.i0e((A*((1/2)/d_0))**2)/(numpy.sqrt(numpy.pi)*d_0)


def describing_function_peak_amplitude_sine(T_c, d_0):
    """Amplitude of the DF's peak, rad/s: describing_function_peak('sine')[0]."""
    with numpy.errstate(invalid="ignore", divide="ignore", over="ignore"):
        return 1.10022068963366940390944608304*d_0


def describing_function_peak_sine(T_c, d_0):
    """Peak of the DF, N m s/rad: describing_function_peak('sine')[1]."""
    with numpy.errstate(invalid="ignore", divide="ignore", over="ignore"):
        return 0.854997577880549437154239223443*T_c/d_0


def describing_function_peak_amplitude_triangle(T_c, d_0):
    """Amplitude of the DF's peak, rad/s: describing_function_peak('triangle')[0]."""
    with numpy.errstate(invalid="ignore", divide="ignore", over="ignore"):
        return numpy.zeros(numpy.broadcast(T_c, d_0).shape) + (0)


def describing_function_peak_triangle(T_c, d_0):
    """Peak of the DF, N m s/rad: describing_function_peak('triangle')[1]."""
    with numpy.errstate(invalid="ignore", divide="ignore", over="ignore"):
        return T_c/d_0


def describing_function_peak_amplitude_square(T_c, d_0):
    """Amplitude of the DF's peak, rad/s: describing_function_peak('square')[0]."""
    with numpy.errstate(invalid="ignore", divide="ignore", over="ignore"):
        return numpy.sqrt(2)*d_0


def describing_function_peak_square(T_c, d_0):
    """Peak of the DF, N m s/rad: describing_function_peak('square')[1]."""
    with numpy.errstate(invalid="ignore", divide="ignore", over="ignore"):
        return 2*T_c/(numpy.pi*d_0)


def describing_function_peak_amplitude_gaussian(T_c, d_0):
    """Amplitude of the DF's peak, rad/s: describing_function_peak('gaussian')[0]."""
    with numpy.errstate(invalid="ignore", divide="ignore", over="ignore"):
        return numpy.zeros(numpy.broadcast(T_c, d_0).shape) + (0)


def describing_function_peak_gaussian(T_c, d_0):
    """Peak of the DF, N m s/rad: describing_function_peak('gaussian')[1]."""
    with numpy.errstate(invalid="ignore", divide="ignore", over="ignore"):
        return numpy.sqrt(2)*T_c/(numpy.sqrt(numpy.pi)*d_0)


def reversal_torque(T_c, T_s):
    """Smallest applied-torque amplitude reversing an inertial wheel without sticking, N m: theory.breakaway.reversal_torque()."""
    with numpy.errstate(invalid="ignore", divide="ignore", over="ignore"):
        return (1/2)*numpy.sqrt(numpy.pi**2*T_c**2 + 4*T_s**2)


def reversal_fundamental(T_c, T_s):
    """omega J a of the DF model of the inertia at that amplitude, N m: theory.breakaway.reversal_fundamental()."""
    with numpy.errstate(invalid="ignore", divide="ignore", over="ignore"):
        return numpy.sqrt(-16*T_c**2/numpy.pi**2 + (1/4)*numpy.pi**2*T_c**2 + T_s**2)


def describing_function_backlash_real(A, b):
    """Re N of backlash of play b, dimensionless: theory.backlash.backlash_describing_function()[0]."""
    with numpy.errstate(invalid="ignore", divide="ignore", over="ignore"):
        return numpy.where(numpy.less_equal(A, (1/2)*b), 0.0, ((1 - b/A)*numpy.sqrt(1 - (1 - b/A)**2) + numpy.arcsin(1 - b/A))/numpy.pi + 1/2)


def describing_function_backlash_imag(A, b):
    """Im N of backlash of play b, dimensionless: theory.backlash.backlash_describing_function()[1]."""
    with numpy.errstate(invalid="ignore", divide="ignore", over="ignore"):
        return numpy.where(numpy.less_equal(A, (1/2)*b), 0.0, (-2*b/A + b**2/A**2)/numpy.pi)


def stribeck_excess_describing_function(A, v_s):
    """DF of the Stribeck excess exp(-u^2/vs^2) sgn(u), per rad/s: theory.stribeck.excess_describing_function()."""
    with numpy.errstate(invalid="ignore", divide="ignore", over="ignore"):
        return 4*v_s*scipy.special.dawsn(A/v_s)/(numpy.pi*A**2)


def stribeck_excess_image_triangle(v, d_0, v_s):
    """E[e(v + w)] of the Stribeck excess under the triangle dither: theory.stribeck.excess_smooth_image('triangle')."""
    with numpy.errstate(invalid="ignore", divide="ignore", over="ignore"):
        return (1/4)*numpy.sqrt(numpy.pi)*v_s*(-scipy.special.erf(abs(d_0 - v)/v_s) + scipy.special.erf(abs(d_0 + v)/v_s))/d_0


def stribeck_excess_image_square(v, d_0, v_s):
    """E[e(v + w)] of the Stribeck excess under the square dither: theory.stribeck.excess_smooth_image('square')."""
    with numpy.errstate(invalid="ignore", divide="ignore", over="ignore"):
        return (1/2)*numpy.exp(-(d_0 + v)**2/v_s**2)*numpy.sign(d_0 + v) + (1/2)*numpy.exp(-(-d_0 + v)**2/v_s**2)*numpy.sign(-d_0 + v)


def stribeck_excess_image_gaussian(v, d_0, v_s):
    """E[e(v + w)] of the Stribeck excess under the gaussian dither: theory.stribeck.excess_smooth_image('gaussian')."""
    with numpy.errstate(invalid="ignore", divide="ignore", over="ignore"):
        return v_s*numpy.exp((1/2)*v**2*(v_s**2/(2*d_0**2 + v_s**2) - 1)/d_0**2)*scipy.special.erf((1/2)*numpy.sqrt(2)*v*v_s/(d_0*numpy.sqrt(2*d_0**2 + v_s**2)))/numpy.sqrt(2*d_0**2 + v_s**2)


def lugre_presliding_describing_function_real(omega, sigma_0, sigma_1, sigma_2):
    """Real part of the LuGre pre-sliding DF, sigma1 + sigma2, N m s/rad: theory.stribeck.lugre_presliding_describing_function()."""
    with numpy.errstate(invalid="ignore", divide="ignore", over="ignore"):
        return sigma_1 + sigma_2


def lugre_presliding_describing_function_imag(omega, sigma_0, sigma_1, sigma_2):
    """Imaginary part of the LuGre pre-sliding DF, -sigma0/omega, N m s/rad: theory.stribeck.lugre_presliding_describing_function()."""
    with numpy.errstate(invalid="ignore", divide="ignore", over="ignore"):
        return -sigma_0/omega


__all__ = [
    "WAVEFORMS",
    "smooth_image_sine",
    "smooth_image_triangle",
    "smooth_image_square",
    "smooth_image_gaussian",
    "linear_gain_sine",
    "linear_gain_triangle",
    "linear_gain_square",
    "linear_gain_gaussian",
    "linearisation_error_sine",
    "linearisation_error_triangle",
    "linearisation_error_square",
    "linearisation_error_gaussian",
    "describing_function_coulomb",
    "bias_describing_function_amplitude",
    "bias_describing_function_bias",
    "describing_function_sine",
    "describing_function_triangle",
    "describing_function_square",
    "describing_function_gaussian",
    "zero_bias_gain_sine",
    "zero_bias_gain_triangle",
    "zero_bias_gain_square",
    "zero_bias_gain_gaussian",
    "describing_function_peak_amplitude_sine",
    "describing_function_peak_sine",
    "describing_function_peak_amplitude_triangle",
    "describing_function_peak_triangle",
    "describing_function_peak_amplitude_square",
    "describing_function_peak_square",
    "describing_function_peak_amplitude_gaussian",
    "describing_function_peak_gaussian",
    "reversal_torque",
    "reversal_fundamental",
    "describing_function_backlash_real",
    "describing_function_backlash_imag",
    "stribeck_excess_describing_function",
    "stribeck_excess_image_triangle",
    "stribeck_excess_image_square",
    "stribeck_excess_image_gaussian",
    "lugre_presliding_describing_function_real",
    "lugre_presliding_describing_function_imag",
]
