"""The dither-frequency constraint of a sampled controller: the held waveform's delivery.

A controller that generates the dither in its own sampled loop sends the drives a held,
sampled waveform: the dither's fundamental and each of its harmonics ``n f0`` reach the
mechanics attenuated by the hold's sinc ``sin(pi n f0 Ts) / (pi n f0 Ts)``, delayed by
half a sample and by the computation delay (the phase ``-pi n f0 Ts - 2 pi n f0 d Ts``),
and with images at ``k fs +- n f0``. The design's predictions already hold the first
part: the loop's responses to the dither are those of the sampled loop
(:func:`toolkit.models.servo_response.hybrid_response`: the sinc, the phase and the closed loop
at ``z = exp(j w Ts)``). What they do not hold are the images. So, where the axis is
sampled, the constraint is the *image share* of the wheel's dither motion::

    share = sqrt(I / (P + I)),  P = sum_n |c_n V_0(n w0)|^2,
                                I = sum_n sum_(k != 0) |c_n V_k(n w0)|^2

with ``c_n`` the waveform's harmonics, ``V_0`` the wheel rate's response at the
harmonic (what the design predicts) and ``V_k`` its images
(:func:`toolkit.models.servo_response.held_images`, :data:`IMAGES` on each side): the share of
the wheel's dither motion (rms) that the predictions do not describe. It replaces the fixed
samples-per-period rule, which applies only where the controller is continuous (there
the dither is generated outside the loop and the rule is a stand-in for the generator's
own sampling).

Assumed: :data:`MAX_IMAGE_SHARE` = 0.1, i.e. the images carry at most 10 % of the
wheel's dither rms, a part the breakaway, linear-band and leakage predictions leave
out; the harmonics are those of :data:`toolkit.design.engine.HARMONICS`, which the
leakage prediction carries. Measured on three axes at 250 Hz with one sample of delay
(friction-free runs of the sampled simulator): at 97 Hz the images' share of the wheel
rate is 0.187, 0.219, 0.193 simulated against 0.180, 0.212, 0.176 predicted; at 120 Hz
0.597, 0.608, 0.595 against 0.597, 0.608, 0.595.
"""

from __future__ import annotations

import math

import numpy as np

from toolkit.core import checks as check
from toolkit.core.signature import keywords

__all__ = ["MAX_IMAGE_SHARE", "IMAGES", "RULE", "uses_held_rule", "image_share",
           "held_limit", "constraint"]

#: the largest image share a design on a sampled controller accepts (module docstring;
#: assumed)
MAX_IMAGE_SHARE = 0.1
#: images of the held waveform on each side, ``k = +-1`` to ``+-IMAGES``: their sum is
#: within 1 % of that with 40 on the built-in model at 250 Hz (the hold's images fall
#: as ``1 / k`` and the mechanics' response as ``1 / k`` or faster)
IMAGES = 12
#: how the design table names the rule that sets the sampling constraint
RULE = {"held": "held-waveform delivery (sampled controller)",
        "samples": "samples per dither period (continuous controller)"}


@keywords
def uses_held_rule(model_or_plant, sample_rate) -> bool:
    """Whether a design applies the held-waveform rule: a model whose controller is
    sampled; the sample rate the design is given must then be the axis's own.

    Parameters
    ----------
    model_or_plant : object
        The design's model or plant.
    sample_rate : float or None
        The sample rate the design uses, Hz.

    Raises
    ------
    ParameterError
        ``sample_rate`` not the sampled axis's own.
    """
    if getattr(model_or_plant, "controller", None) != "sampled":
        return False
    own = float(model_or_plant.sample_rate)
    if sample_rate is not None and abs(sample_rate - own) > 1e-9 * own:
        raise check.ParameterError(
            "sample_rate", f"sample_rate = {sample_rate:g} Hz: the axis's controller is "
                           f"sampled at {own:g} Hz and generates the dither itself; "
                           f"allowed: its own sample_rate (change it in the axis file)")
    return True


@keywords
def image_share(model, frequencies, *, waveform: str = "sine") -> np.ndarray:
    """The held waveform's image share at the wheel at each dither frequency (module
    docstring), in [0, 1).

    Parameters
    ----------
    model : toolkit.models.telescope.TelescopeModel
        The axis, its controller sampled.
    frequencies : array_like
        Dither frequencies, Hz, below the Nyquist frequency.
    waveform : {"sine", "triangle", "square"}
        The dither waveform.

    Returns
    -------
    numpy.ndarray
        Shaped like ``frequencies``.
    """
    from toolkit.design.engine import HARMONICS, waveform_coefficients
    from toolkit.models.servo_response import held_images, hybrid_response

    f = check.finite_array("frequencies", frequencies, positive_=True)
    coef = np.abs(waveform_coefficients(waveform))
    keep = coef > 1e-12 * coef.max()
    P = np.zeros(f.size)
    image = np.zeros(f.size)
    for n, c in zip(HARMONICS[keep], coef[keep], strict=True):
        w = 2.0 * math.pi * n * f.reshape(-1)
        V0 = hybrid_response(model, w, input_names=["dither"], outputs=["velocity"])[:, 0, 0]
        Vk = held_images(model, w, images=IMAGES)
        P += (c * np.abs(V0)) ** 2
        image += c ** 2 * np.sum(np.abs(Vk) ** 2, axis=1)
    return np.sqrt(image / (P + image)).reshape(f.shape)


@keywords
def held_limit(model, f_lo: float, *, points: int = 200) -> float:
    """The highest dither frequency, Hz, up to which a held sine keeps its image share
    within :data:`MAX_IMAGE_SHARE` from ``f_lo`` on: the first crossing on a log grid of
    ``points`` from ``f_lo`` to 0.999 times the Nyquist frequency (that top when none).

    Parameters
    ----------
    model : toolkit.models.telescope.TelescopeModel
        The axis, its controller sampled.
    f_lo : float
        The lowest frequency considered, Hz (the structure's limit).
    points : int
        Points of the grid.
    """
    top = 0.999 * model.sample_rate / 2.0
    lo = min(max(f_lo, 1e-3), 0.5 * top)
    grid = np.geomspace(lo, top, points)
    ok = image_share(model, grid) <= MAX_IMAGE_SHARE
    if ok.all():
        return float(top)
    bad = int(np.argmin(ok))
    return float(grid[max(bad - 1, 0)])


@keywords
def constraint(pred, f0: float, satisfied: bool):
    """The design table's row of the held rule at the chosen frequency.

    Parameters
    ----------
    pred : toolkit.design.predictor.DitherPredictor
        The design's predictor (its ``sampling_rule`` ``"held"``).
    f0 : float
        The chosen frequency, Hz.
    satisfied : bool
        Whether the constraint holds there.

    Returns
    -------
    toolkit.design.results.Constraint
    """
    from toolkit.design.results import Constraint

    share = float(pred.image_share([f0])[0])
    return Constraint(
        "sampling", share, MAX_IMAGE_SHARE, "<=", satisfied,
        f"rule: {RULE['held']}. Rms share of the wheel's dither motion in the images at "
        f"k fs +- n f0 of the waveform the sampled loop holds at {pred.sample_rate:g} Hz "
        f"(its fundamental and harmonics, after the hold's sinc and the delay, are in the "
        f"predictions); met up to {pred.sampling_limit:.4g} Hz. The samples-per-period "
        f"rule ({pred.sample_rate / f0:.3g} samples) is not applied", "1")
