"""The loops' block-generated inputs and their split state update are bitwise those of
the per-step functions they replace (:func:`toolkit.simulation.kernel.input_block`,
:func:`toolkit.simulation.kernel.block_inputs`,
:func:`toolkit.simulation.kernel_events.split_state`).

The loops generate the exogenous inputs a block of
:data:`~toolkit.simulation.kernel.INPUT_BLOCK` steps at a time and call the split
update only at the steps with an event; every value must stay the one the per-step
generation gives (exact equality: the same operations in the same order), across
block boundaries, at the end of a run, for every input kind.
"""

from __future__ import annotations

import math

import numpy as np
import pytest


def _program(kinds, n_steps, hold=3):
    """An input program of the given kinds (one row of U and of G where needed)."""
    from toolkit.simulation import kernel as K

    m = len(kinds)
    par = np.zeros((m, K.NPAR))
    rng = np.random.default_rng(7)
    U = rng.standard_normal((1, n_steps // hold + 2))
    G = rng.standard_normal((1, 400))
    for j, kind in enumerate(kinds):
        f = 17.3 + 4.1 * j
        par[j] = [0.3 + 0.1 * j, 2 * math.pi * f, f, 0.13, 2 * math.pi * 0.13,
                  0.0 if j % 2 else 0.05, 0, hold]
        if kind == K.IN_CONSTANT:
            par[j, 0] = -1.7e-3
    return np.array(kinds, dtype=np.int64), par, U, G


# (blocks, extra): runs of blocks * INPUT_BLOCK + extra steps (the compiled loops are
# imported by the tests, not when they are collected)
@pytest.mark.parametrize("blocks, extra", [(0, 1), (1, -1), (1, 0), (3, 5)])
def test_block_inputs_equal_the_per_step_inputs(blocks, extra):
    """Steps 1 .. n_steps read through the block equal input_step's, bit for bit."""
    from toolkit.simulation import kernel as K

    n_steps = blocks * K.INPUT_BLOCK + extra
    kinds, par, U, G = _program((K.IN_ARRAY, K.IN_CONSTANT, K.IN_SINE, K.IN_TRIANGLE,
                                 K.IN_SQUARE, K.IN_GAUSSIAN), n_steps + 1)
    dt = 1.0159e-4
    u = np.empty(len(kinds))
    ref = np.empty(len(kinds))
    ib = np.empty((len(kinds), K.INPUT_BLOCK))
    start = -K.INPUT_BLOCK
    for i in range(1, n_steps + 1):
        start = K.block_inputs(kinds, par, U, G, dt, i, n_steps, ib, start, u)
        K.input_step(kinds, par, U, G, i, dt, ref)
        assert np.array_equal(u, ref), (i, u, ref)


def test_input_block_stops_at_its_count():
    """A block asked for ``count`` steps writes those columns only (the last block of a
    run reads no input sample beyond the run)."""
    from toolkit.simulation import kernel as K

    kinds, par, U, G = _program((K.IN_ARRAY, K.IN_SINE), 10)
    out = np.full((2, 8), 12345.0)
    K.input_block(kinds, par, U, G, 1e-3, 4, 3, out)
    assert np.all(out[:, 3:] == 12345.0)
    ref = np.empty((2, 3))
    K.input_table(kinds, par, U, G, 1e-3, 4, ref)
    assert np.array_equal(out[:, :3], ref)


def test_split_state_is_split_advance():
    """The called split update gives the inlined one's state and status, bit for bit."""
    from toolkit.simulation import kernel_events as E

    rng = np.random.default_rng(3)
    n = 11
    z, bdf = rng.standard_normal(n), rng.standard_normal(n)
    wc = rng.standard_normal((7, n)) * 1e-3
    for th, bound in ((0.37, 1e30), (0.999, 1e30), (0.5, 0.1)):
        x1, x2 = np.empty(n), np.empty(n)
        b1 = E.split_state(z, bdf, wc, th, 0.4, -0.6, x1, bound)
        b2 = E.step_advance(z, bdf, wc, th, 0.4, -0.6, x2, bound)
        assert b1 == b2
        assert np.array_equal(x1, x2)


def test_a_dithered_track_works_out_its_step_once(tmp_path, monkeypatch):
    """``track`` works out the step of a dithered run once and the simulator takes it as
    it is, on the 34-m class axis of tests/example_axes.py, whether the step is given or
    not. With the events located the step needs no averaged-system analysis; with them
    at the step boundaries it needs one (the band-ratio rule), once per run."""
    import toolkit.linear.averaged
    import toolkit.simulation.steps as steps
    from tests.example_axes import AXIS_34M
    from toolkit.core.units import DEG, MDEG
    from toolkit.friction.dither import Dither
    from toolkit.models.telescope import from_toml

    path = tmp_path / "axis34.toml"
    path.write_text(AXIS_34M)
    axis = from_toml(path)
    calls, steps_calls = [], []
    original, original_step = toolkit.linear.averaged.averaged_system, steps.resolving_step

    def counted(*args, **kwargs):
        calls.append(args)
        return original(*args, **kwargs)

    def counted_step(*args, **kwargs):
        steps_calls.append(args)
        return original_step(*args, **kwargs)

    monkeypatch.setattr(toolkit.linear.averaged, "averaged_system", counted)
    monkeypatch.setattr(steps, "resolving_step", counted_step)
    dither = Dither(0.2 * DEG, 35.0)
    run = axis.track(0.3 * MDEG, dither=dither, duration=0.05)
    assert len(steps_calls) == 1 and calls == []
    again = axis.track(0.3 * MDEG, dither=dither, duration=0.05, dt=run.dt)
    assert len(steps_calls) == 2 and calls == []
    assert np.array_equal(again.velocity, run.velocity)
    boundary = axis.track(0.3 * MDEG, dither=dither, duration=0.05, events=False)
    assert len(steps_calls) == 3 and len(calls) == 1
    assert boundary.dt <= run.dt
