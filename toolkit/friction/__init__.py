"""Friction: the laws (Karnopp, Stribeck, LuGre), dither signals and waveforms, and the
numeric formulas generated from ``theory/`` (smooth images, linearisation, describing
functions).

The describing-function classes subclass python-control's
``DescribingFunctionNonlinearity``; they live in :mod:`toolkit.friction.elements` and are
imported on first use, so that the formulas (the design's and the predictors' path) do
not import python-control; the formulas, in :mod:`toolkit.friction.formulas`, are
imported on first use too, so that the command line's parser, which needs only the
waveforms' names, loads neither numpy nor scipy.
"""

#: the formulas, loaded from :mod:`toolkit.friction.formulas` on first use (with numpy and
#: scipy.special), so that a module that needs only the waveforms' names
#: (:mod:`toolkit.friction.waveforms`, the command line's parser) loads neither
_FORMULAS = ("WAVEFORMS", "Karnopp", "bias_amplitude_gain", "bias_describing_function",
             "coulomb_describing_function", "describing_function_peak",
             "dithered_bias_describing_function", "dithered_describing_function",
             "linear_band", "linear_gain", "linearisation_error", "reversal_fundamental",
             "reversal_torque", "smooth_image")

_ELEMENTS = ("FrictionElement", "CoulombFriction", "DitheredFriction", "RelayHysteresis",
             "DeadZoneRelay", "Backlash", "ZERO_GAIN")

__all__ = ["Karnopp", "WAVEFORMS", "smooth_image", "linear_gain", "linearisation_error",
           "linear_band", "coulomb_describing_function", "dithered_describing_function",
           "describing_function_peak", "bias_describing_function", "bias_amplitude_gain",
           "dithered_bias_describing_function", "reversal_torque", "reversal_fundamental",
           *_ELEMENTS]


def __getattr__(name):
    if name in _ELEMENTS:
        from toolkit.friction import elements  # python-control: on first use of a class

        return getattr(elements, name)
    if name in _FORMULAS:
        from toolkit.friction import formulas  # numpy, scipy.special: on first use

        return getattr(formulas, name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


def __dir__():
    return sorted(set(globals()) | set(_ELEMENTS) | set(_FORMULAS))
