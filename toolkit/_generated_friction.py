"""Numeric friction formulas, generated from the sympy derivations in ``theory/``.

Do not edit: this file is written by ``python -m theory.codegen`` and a test checks that
regenerating it gives identical bytes. Each function is vectorised (numpy broadcasting)
and returns a numpy array; out-of-branch evaluations inside ``numpy.select`` are
discarded, so their floating-point warnings are silenced.
"""
# ruff: noqa: E501

import numpy
import scipy.special


def smooth_image_sine(v, T_c, d_0):
    """Friction torque T_hat(v), N m: theory.smooth_image.smooth_image('sine')."""
    with numpy.errstate(invalid="ignore", divide="ignore", over="ignore"):
        return numpy.select([numpy.greater(d_0, abs(v)),True], [-2*T_c*numpy.arcsin(v/d_0)/numpy.pi,-T_c*numpy.sign(v)], default=numpy.nan)


def smooth_image_triangle(v, T_c, d_0):
    """Friction torque T_hat(v), N m: theory.smooth_image.smooth_image('triangle')."""
    with numpy.errstate(invalid="ignore", divide="ignore", over="ignore"):
        return numpy.select([numpy.greater(d_0, abs(v)),True], [-T_c*v/d_0,-T_c*numpy.sign(v)], default=numpy.nan)


def smooth_image_square(v, T_c, d_0):
    """Friction torque T_hat(v), N m: theory.smooth_image.smooth_image('square')."""
    with numpy.errstate(invalid="ignore", divide="ignore", over="ignore"):
        return numpy.select([numpy.greater(d_0, abs(v)),numpy.equal(d_0, abs(v)),True], [0,-1/2*T_c*numpy.sign(v),-T_c*numpy.sign(v)], default=numpy.nan)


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
    """Relative error of the tangent at x = |v|/d0 > 0: theory.linearisation.relative_error('sine')."""
    with numpy.errstate(invalid="ignore", divide="ignore", over="ignore"):
        return numpy.select([numpy.less(x, 1),True], [abs(x/numpy.arcsin(x) - 1),abs(2*x - numpy.pi)/numpy.pi], default=numpy.nan)


def linearisation_error_triangle(x):
    """Relative error of the tangent at x = |v|/d0 > 0: theory.linearisation.relative_error('triangle')."""
    with numpy.errstate(invalid="ignore", divide="ignore", over="ignore"):
        return numpy.select([numpy.less(x, 1),True], [0,abs(x - 1)], default=numpy.nan)


def linearisation_error_square(x):
    """Relative error of the tangent at x = |v|/d0 > 0: theory.linearisation.relative_error('square')."""
    with numpy.errstate(invalid="ignore", divide="ignore", over="ignore"):
        return numpy.select([numpy.less(x, 1),True], [0,1], default=numpy.nan)


def linearisation_error_gaussian(x):
    """Relative error of the tangent at x = |v|/d0 > 0: theory.linearisation.relative_error('gaussian')."""
    with numpy.errstate(invalid="ignore", divide="ignore", over="ignore"):
        return abs(numpy.sqrt(2)*x - numpy.sqrt(numpy.pi)*scipy.special.erf((1/2)*numpy.sqrt(2)*x))/(numpy.sqrt(numpy.pi)*scipy.special.erf((1/2)*numpy.sqrt(2)*x))


__all__ = [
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
]
