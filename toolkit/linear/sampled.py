"""Where the linear loop finds the responses of a sampled controller.

The linear floor imports no model: :mod:`toolkit.models.servo` registers here, when it
loads, the factory of a model's sampled loop (its responses from the friction and the
dither on ``z = exp(j w Ts)`` and its averaged loop at the sampling instants), and
:func:`toolkit.linear.averaged.as_loop` asks it for a model whose controller is
sampled.
"""

from __future__ import annotations

from toolkit.core.signature import keywords

__all__ = ["register", "sampled_of"]

#: the registered factory, ``factory(model) -> responses`` (one at most)
_FACTORY: list = []


@keywords
def register(factory) -> None:
    """Register the factory of a sampled loop's responses (replacing any earlier one).

    Parameters
    ----------
    factory : callable
        ``factory(model)``: an object called as ``(w, inputs, outputs) -> H`` (names;
        shape as :meth:`toolkit.linear.averaged.LinearLoop.freqresp`), with a method
        ``averaged(k)`` (the loop with the viscous friction ``T = k v``, sampled).
    """
    _FACTORY[:] = [factory]


@keywords
def sampled_of(model):
    """The sampled loop's responses of ``model``, or None when its controller is not
    sampled (or nothing is registered).

    Parameters
    ----------
    model : object
        A model (``controller == "sampled"``) or a plant.
    """
    if getattr(model, "controller", None) != "sampled" or not _FACTORY:
        return None
    return _FACTORY[0](model)
