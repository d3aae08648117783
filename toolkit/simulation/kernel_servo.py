"""Compiled step loop of a sampled servo around the mechanics (numba, cached to disk).

The loop of :func:`toolkit.simulation.kernel.run_case` (the Karnopp law on a plant
discretised with a zero-order hold at the step ``dt``), with the servo's controller
taken out of the plant and run here, sampled: the plant is the continuous mechanics
alone, whose drive torque this loop writes (its column ``drv`` of the stacked product
added after the product of the other inputs). It stands apart from
:mod:`toolkit.simulation.kernel`, whose loops it calls but never changes, so that a run
without a servo is the same compiled code as before.

Every ``M`` steps (a controller sample, at t_i with ``i % M == 0``, sample
``k = i // M``) the controller:

1. reads its sensors from the state: the encoder error ``e = S[0] x_i`` (relative to the
   command) and the motor rate ``w = S[1] x_i``;
2. quantises the encoder: with ``res > 0`` the absolute reading is ``c res``, ``c =
   floor((theta_i + e) / res + 0.5)`` (an integer count, ``theta_i`` the commanded angle,
   ``sum_j<i rate_j dt``), and the controller's error is ``c res - theta_i``;
3. adds the rate sensor's noise ``noise[k]`` (when ``noise`` is not empty) to ``w``;
4. reads the rate command and the dither at t_i (its own input program: the dither is
   generated at the sample rate, and held through the drive);
5. steps its discrete state-space ``xc+ = Ac xc + Bc q``, ``T = Cc xc + Dc q`` on
   ``q = [e_read, w_read, rate, dither]``;
6. pushes ``T`` into a delay line of ``d`` samples: the torque applied (held) over the
   next ``M`` steps is the one computed ``d`` samples earlier (``T`` itself for d = 0).

Arrays written besides those of :func:`~toolkit.simulation.kernel.run_case`, per kept
sample: ``READ`` the encoder error the controller last read (rad), ``CNT`` its count
(:data:`NO_COUNT` everywhere without quantisation) and ``DRIVE`` the torque applied.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

# installs the toolkit's cache locator before the @njit below (the cache folder)
from toolkit.core.numba_cache import LOOP_OPTIONS
from toolkit.core.signature import keywords
from toolkit.simulation.kernel import (
    INPUT_BLOCK,
    STUCK,
    advance,
    block_inputs,
    free_velocity,
    input_step,
    loop_start,
    step_outputs,
    store_sample,
    window_update,
)
from toolkit.simulation.kernel_events import event_step, scratch, split_state

__all__ = ["run_servo", "servo_loop", "controller_sample", "joint_product", "NSERVO", "NO_COUNT"]

#: the encoder count recorded without quantisation (the most negative int64: no real
#: count of an axis reaches it)
NO_COUNT = -(2**63)

#: entries of the servo's integer settings ``iset``: M (steps per sample), d (delay,
#: samples), j_rate (the rate command among the plant's inputs, for the commanded angle)
NSERVO = 3


@njit(cache=True, nogil=True, fastmath=False)
def joint_product(W, v, z):
    """z = W^T v for the stacked matrix ``W`` = [MT; NT] of the state and the inputs
    and ``v`` = [x; u]: the product of :func:`toolkit.simulation.kernel.stacked_product`
    with the states and the inputs in one run of fused passes (four columns a pass, the
    last one to three together), each element summed in the order j = 0 .. n + m - 1.

    The mechanics of a servo has fewer states and more inputs than a closed loop (the
    drive, the wind); one sequence of passes over both keeps the cost of a step that of
    the closed loop's."""
    K = W.shape[0]
    R = W.shape[1]
    K4 = K - K % 4
    for k in range(R):
        z[k] = 0.0
    for j in range(0, K4, 4):
        v0 = v[j]
        v1 = v[j + 1]
        v2 = v[j + 2]
        v3 = v[j + 3]
        for k in range(R):
            acc = z[k] + W[j, k] * v0
            acc = acc + W[j + 1, k] * v1
            acc = acc + W[j + 2, k] * v2
            z[k] = acc + W[j + 3, k] * v3
    rest = K - K4
    if rest == 3:
        v0 = v[K4]
        v1 = v[K4 + 1]
        v2 = v[K4 + 2]
        for k in range(R):
            acc = z[k] + W[K4, k] * v0
            acc = acc + W[K4 + 1, k] * v1
            z[k] = acc + W[K4 + 2, k] * v2
    elif rest == 2:
        v0 = v[K4]
        v1 = v[K4 + 1]
        for k in range(R):
            z[k] = z[k] + W[K4, k] * v0 + W[K4 + 1, k] * v1
    elif rest == 1:
        v0 = v[K4]
        for k in range(R):
            z[k] += W[K4, k] * v0


@njit(cache=True, nogil=True, fastmath=False, inline="always")
def joint_start(MT, NT):
    """The stacked matrix [MT; NT] of :func:`joint_product` and its vector's space."""
    n = MT.shape[0]
    W = np.empty((n + NT.shape[0], MT.shape[1]))
    W[:n] = MT
    W[n:] = NT
    return W, np.empty(W.shape[0])


@njit(cache=True, nogil=True, fastmath=False, inline="always")
def joint_load(xu, x, u):
    """``xu`` = [x; u] (copied: separate arrays keep the other loops' access
    contiguous); returns it."""
    n = x.shape[0]
    for j in range(n):
        xu[j] = x[j]
    for j in range(u.shape[0]):
        xu[n + j] = u[j]
    return xu


@njit(cache=True, nogil=True, fastmath=False, inline="always")
def controller_sample(S, Ac, Bc, Cc, Dc, xc, xn, buf, pos, d, q, x, theta, res, noise, k,
                      rate, dither, drive, count):
    """One sample ``k`` of the controller (steps 1-6 of the module docstring): reads the
    sensors from the state ``x``, steps ``xc`` (``xn`` scratch) and the delay line
    ``buf`` (next slot ``pos``). Returns the drive to hold, the encoder error read, its
    count (``count`` unchanged without quantisation) and the delay line's next slot."""
    n = x.shape[0]
    nc = xc.shape[0]
    nn = noise.shape[0]
    e = 0.0
    w = 0.0
    for j in range(n):
        e += S[0, j] * x[j]
        w += S[1, j] * x[j]
    if res > 0.0:
        cnt = math.floor((theta + e) / res + 0.5)
        count = int(cnt)
        e_read = cnt * res - theta
    else:
        e_read = e
    if nn > 0:
        w += noise[k if k < nn else nn - 1]
    q[0] = e_read
    q[1] = w
    q[2] = rate
    q[3] = dither
    cmd = 0.0
    for a in range(nc):
        cmd += Cc[a] * xc[a]
    for b in range(4):
        cmd += Dc[b] * q[b]
    for a in range(nc):
        acc = 0.0
        for b in range(nc):
            acc += Ac[a, b] * xc[b]
        for b in range(4):
            acc += Bc[a, b] * q[b]
        xn[a] = acc
    for a in range(nc):
        xc[a] = xn[a]
    if d == 0:
        return cmd, e_read, count, pos
    drive = buf[pos]
    buf[pos] = cmd
    return drive, e_read, count, (pos + 1 if pos + 1 < d else 0)


@keywords
def run_servo(MT, NT, bdf, dv, dyf, iv, kinds, par, U, G, dt, N, x0, params, bound,
              Y, V, T, TD, STUCK_OUT, X, UO, store, every, lo, hi, stats, info,
              S, Ac, Bc, Cc, Dc, xc0, buf0, iset, res, noise, drv, ckinds, cpar, CU, CG,
              READ, CNT, DRIVE, vx, vu, wc, gs, gd, dvx, dvu, dg, vdrv, dvdrv, located):
    """Integrate ``N`` steps of one case with a sampled controller (module docstring).

    The arguments up to ``info`` are those of :func:`toolkit.simulation.kernel.run_case`;
    then the sensor rows ``S`` (2, n), the controller ``Ac`` (nc, nc), ``Bc`` (nc, 4),
    ``Cc`` (nc,), ``Dc`` (4,) and its initial state ``xc0``, the delay line's initial
    torques ``buf0`` (d,), oldest first, the integer settings ``iset`` (:data:`NSERVO`),
    the encoder resolution ``res`` (rad; 0: none), the rate noise ``noise`` (one
    value per controller sample, or empty), the drive's column ``drv`` (n + 1,) of the
    stacked product (the drive is not among the inputs of ``kinds``: it is added to
    the state and velocity rows after the product), the input program of the
    controller's references (rate command and dither, evaluated at its samples only)
    and the kept samples' ``READ``, ``CNT`` and ``DRIVE``; then the series of
    :class:`toolkit.simulation.substep.SubstepSeries` for the inputs of ``kinds``
    (``vx``, ``vu``, ``wc`` = w, ``gs`` = g, ``gd``, ``dvx``, ``dvu``, ``dg``), the drive's
    velocity series ``vdrv`` and its rate at the step's end ``dvdrv``, and ``located``:
    locate the stick, slip and reversal events inside their steps
    (:func:`toolkit.simulation.kernel_events.located_step`), else take them at the step
    boundaries. The work arrays are made here (in Python, as
    :func:`toolkit.simulation.kernel.run_case`) and the steps run in :func:`servo_loop`.
    """
    x, z, y, ua, ub = loop_start(kinds, par, U, G, dt, x0, MT.shape[1], dyf.shape[0], stats,
                                 info)
    W, xu = joint_start(MT, NT)
    cs1, cs2, cs3 = scratch(vx.shape[0])
    servo_loop(MT, NT, bdf, dv, dyf, iv, kinds, par, U, G, dt, N, params, bound,
               Y, V, T, TD, STUCK_OUT, X, UO, store, every, lo, hi, stats, info,
               S, Ac, Bc, Cc, Dc, xc0.copy(), buf0.copy(), iset, res, noise, drv, ckinds,
               cpar, CU, CG, READ, CNT, DRIVE, vx, vu, wc, gs, gd, dvx, dvu, dg, vdrv,
               dvdrv, located, x, z, y, ua, ub, np.empty((NT.shape[0], INPUT_BLOCK)), W, xu,
               np.empty(ckinds.shape[0]), np.empty(xc0.shape[0]), np.empty(4), cs1, cs2, cs3)


@njit(cache=True, nogil=True, fastmath=False, **LOOP_OPTIONS)
def servo_loop(MT, NT, bdf, dv, dyf, iv, kinds, par, U, G, dt, N, params, bound,
               Y, V, T, TD, STUCK_OUT, X, UO, store, every, lo, hi, stats, info,
               S, Ac, Bc, Cc, Dc, xc, buf, iset, res, noise, drv, ckinds, cpar, CU, CG,
               READ, CNT, DRIVE, vx, vu, wc, gs, gd, dvx, dvu, dg, vdrv, dvdrv, located,
               x, z, y, ua, ub, ib, W, xu, ref, xn, q, cs1, cs2, cs3):
    """The steps of :func:`run_servo`, given its work arrays (those of
    :func:`toolkit.simulation.kernel.loop_start`, the inputs' block ``ib``, the joint
    product's ``W`` and ``xu``, the references ``ref``, the controller's ``xc`` and
    ``xn``, the delay line ``buf``, ``q`` and the series' scratch); compiled without
    numba's reference counts, as :func:`toolkit.simulation.kernel_events.events_loop`
    is."""
    n = MT.shape[0]
    m = NT.shape[0]
    p = dyf.shape[0]
    Tc, Ts, vc, Tb, g = params[0], params[1], params[2], params[3], params[4]
    M, d, j_rate = iset[0], iset[1], iset[2]
    start = -INPUT_BLOCK
    pos = 0
    theta = 0.0  # commanded angle at t_i
    drive = buf[0] if d > 0 else 0.0
    e_read = 0.0
    count = NO_COUNT
    run = 0
    last = False
    flips = 0
    c = 0
    due = 0
    v = params[5]
    left = 1  # steps to the next controller sample
    k = 0  # the next sample
    for i in range(N):
        left -= 1
        if left == 0:
            left = M
            input_step(ckinds, cpar, CU, CG, i, dt, ref)
            drive, e_read, count, pos = controller_sample(
                S, Ac, Bc, Cc, Dc, xc, xn, buf, pos, d, q, x, theta, res, noise, k,
                ref[0], ref[1], drive, count)
            k += 1
        start = block_inputs(kinds, par, U, G, dt, i + 1, N, ib, start, ub)
        joint_product(W, joint_load(xu, x, ua), z)
        for j in range(n + 1):
            z[j] += drv[j] * drive
        v0 = free_velocity(z, n, dv, ub)
        T1, Ti, Tdi, vn, mode, th = event_step(v, v0, g, Tc, Ts, vc, Tb, x, ua, ub, dv, vx, vu,
                                               gs, gd, dvx, dvu, dg, cs1, cs2, cs3, vdrv,
                                               drive, dvdrv, located)
        stuck = mode == STUCK
        if stuck != last and i > 0:
            flips += 1
        last = stuck
        keep = store > 0 and i == due
        inwin = i >= lo and i < hi
        if keep or inwin:
            step_outputs(z, n, dyf, iv, v, T1, y)
            if keep:
                READ[c] = e_read
                CNT[c] = count
                DRIVE[c] = drive
                c = store_sample(c, store, y, v, Ti, Tdi, stuck, ua, x, Y, V, T, TD,
                                 STUCK_OUT, X, UO)
                due += every
            if inwin:
                run = window_update(stats, info, y, p, Ti, Tdi, stuck, run)
        # an event inside the step: the series (a call); else the plain update, inlined
        bad = (split_state(z, bdf, wc, th, T1, Ti, x, bound) if th < 1.0
               else advance(z, bdf, Ti, x, bound))
        if bad >= 0:
            info[0] = 1
            info[1] = i
            info[2] = bad
            info[5] = flips
            return
        v = vn
        theta += ua[j_rate] * dt
        for j in range(m):
            ua[j] = ub[j]
    info[5] = flips
