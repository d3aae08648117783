"""Compiled step loops of the reference simulator (numba, cached to disk, fastmath off).

Nothing here validates its input: :mod:`toolkit.simulation.simulator` builds the dense arrays and
calls these functions. Importing this module compiles nothing; the first call does (and
writes the cache in the user's cache folder: :mod:`toolkit.core.numba_cache`).

Arrays (n states, m exogenous inputs, p plant outputs, N steps). The state update,
the zero-friction velocity prediction and the outputs come from one stacked matrix, so
that each step is a single pass of contiguous axpy operations (which vectorise without
reassociating any sum: every element is summed in the same order, j = 0 .. n-1)::

    z = [Ad; Cv Ad; Cy; 0] x_i + [Bde; Cv Bde; Dye; 0] u_i        (R rows, R = n + 1 + p
                                                                   rounded up to 4)
    x_{i+1} = z[:n] + Bdf T_i
    v0      = z[n] + Dve u_{i+1}
    y_i     = z[n+1 : n+1+p] + Dyf T_i

- ``MT`` (n, R): the transpose of the stacked state/velocity/output matrix;
  ``NT`` (m, R): the same for the exogenous inputs; ``bdf`` (n,): friction column of
  Bd; ``dv`` (m,): velocity feedthrough of the exogenous inputs; ``dyf`` (p,): friction
  feedthrough into the outputs; ``iv``: index of the velocity among the outputs (its
  value is replaced by the law's exact one).
- The exogenous inputs u_0 .. u_N (the stick prediction at step i needs the input at
  i + 1) are generated from an *input program* (:func:`input_value`), by the loops a
  block of :data:`INPUT_BLOCK` steps at a time (:func:`input_block`, the same values):
  ``kinds`` (m,) says what each input is (:data:`IN_ARRAY` samples of ``U``, a
  constant, or one of the dither waveforms of :class:`toolkit.friction.dither.Dither`), ``par``
  (m, NPAR) its parameters, ``U`` (rows, columns) the sampled inputs (arbitrary
  arrays and callables, the only inputs stored as arrays) and ``G`` (rows, K) the
  Gaussian dither sequences. Time is t_i = i dt.
- A stored trace is gathered a block of :data:`RECORD_BLOCK` samples at a time, one
  contiguous row per sample (:func:`record_sample`: the stacked product ``z``, the
  velocity, the frictions, the applied torque, the inputs), and written to the output
  arrays when the block is full or the run ends (:func:`flush_records`, which adds the
  friction feedthrough to the product's output rows with the operations of
  :func:`step_outputs`: bitwise the same samples as writing each step's values
  directly).
- ``params`` (6,): Tc, Ts, vc, Tb (friction after breakaway from the band), g = Cv Bdf
  (> 0) and the velocity at t_0.

The entry points that make a loop's work arrays (:func:`run_case` here,
:func:`toolkit.simulation.kernel_events.run_events`,
:func:`~toolkit.simulation.kernel_events.run_relay`,
:func:`toolkit.simulation.kernel_servo.run_servo`) are Python functions that call the
compiled loop (:func:`case_loop` and the like): compiled themselves, numba built and
optimised the whole loop a second time inside each of them. Measured with an empty
cache on the benchmark machine, a dithered ``track``'s first run took 23.9 s to compile
with a compiled entry point and 13.9 s without; the Python call costs some tens of
microseconds per run.

Status codes written to ``info[0]`` (an int64 array of :data:`NINFO`): 0 finished; 1 a
state left ``[-bound, bound]`` or became NaN, at step ``info[1]`` (the state at
t_{info[1] + 1}), state index ``info[2]``. ``info[3]`` counts the stuck steps in the
statistics window, ``info[4]`` is the longest run of consecutive stuck steps in it and
``info[5]`` the number of changes of the stuck flag over the whole run (the chatter
test of :func:`toolkit.simulation.discrete.check_stick_events`).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit, types
from numba.core import cgutils
from numba.extending import intrinsic

# installs the toolkit's cache locator before the @njit below (the cache folder)
from toolkit.core.numba_cache import LOOP_OPTIONS
from toolkit.core.signature import keywords

__all__ = ["SLIDING", "STUCK", "BREAKAWAY", "IN_ARRAY", "IN_CONSTANT", "IN_SINE",
           "IN_TRIANGLE", "IN_SQUARE", "IN_GAUSSIAN", "NPAR", "NINFO", "INPUT_BLOCK",
           "friction_step", "input_envelope", "cyclic_wave", "input_value", "input_step",
           "input_block", "block_inputs", "input_table", "window_reset", "window_update",
           "stacked_product", "free_velocity", "loop_start", "step_outputs", "store_sample",
           "RECORD_BLOCK", "record_width", "record_sample", "keep_sample", "flush_records",
           "advance", "run_case", "case_loop", "run_linear"]

SLIDING = 0
STUCK = 1
BREAKAWAY = 2

#: input kinds of an input program (``kinds[j]``)
IN_ARRAY = 0  #: samples ``U[par[j, 6], i // par[j, 7]]`` (held over par[j, 7] steps)
IN_CONSTANT = 1  #: ``par[j, 0]``
IN_SINE = 2
IN_TRIANGLE = 3
IN_SQUARE = 4
IN_GAUSSIAN = 5  #: ``par[j, 0] G[par[j, 6], k]``, k the hold interval
#: columns of ``par``: amplitude (or constant), 2 pi f, f, phase / (2 pi), phase, ramp
#: (s), row of U or G, steps per sample of U
NPAR = 8
#: entries of ``info``
NINFO = 6
#: steps of the exogenous inputs generated at a time by the loops (:func:`input_block`):
#: a block's kind dispatch and waveform loops cost a fraction of one call per step
INPUT_BLOCK = 256
#: samples of a stored trace a loop gathers before it writes them to the output arrays
#: (:func:`record_sample`, :func:`flush_records`)
RECORD_BLOCK = 64


@njit(cache=True, nogil=True, fastmath=False)
def friction_step(v, v0, g, Tc, Ts, vc, Tb):
    """One step of the law (paper eq. 1a, 5-7). Returns (T, Td, v_next, mode).

    ``v`` is the velocity at t_i, ``v0`` the velocity at t_{i+1} with zero friction over
    the step, ``g`` the velocity gained at t_{i+1} per unit friction torque held over
    the step (Cd Bdf, > 0). The applied torque of eq. 7 is ``Td = v0 / g``: the friction
    ``-Td`` makes v(t_{i+1}) = 0.
    """
    Td = v0 / g
    if abs(v) > vc:
        s = 1.0 if v > 0.0 else -1.0
        T = -Tc * s
        vs = v0 + g * T
        if vs * s > 0.0:
            return T, Td, vs, SLIDING
        # The sliding motion reaches zero within the step: it has entered the band.
    if abs(Td) <= Ts:
        return -Td, Td, 0.0, STUCK
    T = -Tb if Td > 0.0 else Tb
    return T, Td, v0 + g * T, BREAKAWAY


@njit(cache=True, nogil=True, fastmath=False, inline="always")
def input_envelope(par, t):
    """The raised-cosine envelope of a waveform at ``t`` (s): 0 before t = 0, ``0.5 (1 -
    cos(pi t / ramp))`` for ``0 <= t < ramp`` (``par[5]``), 1 after."""
    env = 1.0 if t >= 0.0 else 0.0
    ramp = par[5]
    if ramp > 0.0 and t >= 0.0 and t < ramp:
        env = 0.5 * (1.0 - math.cos(math.pi * (t / ramp)))
    return env


@njit(cache=True, nogil=True, fastmath=False, inline="always")
def cyclic_wave(kind, par, G, t):
    """The triangle, square or Gaussian wave (before amplitude and envelope) at ``t``."""
    cycles = par[2] * t + par[3]
    if kind == IN_GAUSSIAN:
        k = int(math.floor(cycles))
        return G[int(par[6]), k if k > 0 else 0]
    s = cycles - math.floor(cycles)
    if kind == IN_SQUARE:
        return 1.0 if s < 0.5 else -1.0
    if s < 0.25:
        return 4.0 * s
    if s < 0.75:
        return 2.0 - 4.0 * s
    return 4.0 * s - 4.0


@njit(cache=True, nogil=True, fastmath=False)
def input_value(kind, par, U, G, i, t):
    """Value of one exogenous input at step ``i`` (time ``t = i dt``, s).

    The waveforms are those of :meth:`toolkit.friction.dither.Dither.__call__`, evaluated with
    the same operations in the same order (so the values are bitwise the same):
    ``s = frac(f t + phase / 2 pi)``, the raised-cosine envelope ``0.5 (1 - cos(pi t /
    ramp))`` for ``0 <= t < ramp``, and ``(amplitude * wave) * envelope``.
    """
    if kind == IN_ARRAY:
        return U[int(par[6]), i // int(par[7])]
    if kind == IN_CONSTANT:
        return par[0]
    if kind == IN_SINE:
        wave = math.sin(par[1] * t + par[4])
    else:
        wave = cyclic_wave(kind, par, G, t)
    return par[0] * wave * input_envelope(par, t)


@njit(cache=True, nogil=True, fastmath=False)
def input_step(kinds, par, U, G, i, dt, u):
    """u = the exogenous inputs at step ``i`` (t = i dt)."""
    t = i * dt
    for j in range(kinds.shape[0]):
        u[j] = input_value(kinds[j], par[j], U, G, i, t)


@njit(cache=True, nogil=True, fastmath=False)
def input_block(kinds, par, U, G, dt, first, count, out):
    """``out[:, c]`` = the inputs at step ``first + c``, ``c < count``: a block of the input
    program, each input's kind looked at once per block (the values are those of
    :func:`input_value`, bitwise: the same operations in the same order)."""
    for j in range(kinds.shape[0]):
        kind = kinds[j]
        pj = par[j]
        a = pj[0]
        if kind == IN_CONSTANT:
            for c in range(count):
                out[j, c] = a
        elif kind == IN_ARRAY:
            row = int(pj[6])
            hold = int(pj[7])
            for c in range(count):
                out[j, c] = U[row, (first + c) // hold]
        elif kind == IN_SINE:
            w = pj[1]
            ph = pj[4]
            for c in range(count):
                t = (first + c) * dt
                out[j, c] = a * math.sin(w * t + ph) * input_envelope(pj, t)
        else:
            for c in range(count):
                t = (first + c) * dt
                out[j, c] = a * cyclic_wave(kind, pj, G, t) * input_envelope(pj, t)


@njit(cache=True, nogil=True, fastmath=False, inline="always")
def block_inputs(kinds, par, U, G, dt, i, last, ib, start, u):
    """``u`` = the inputs at step ``i`` read from the block ``ib`` (steps ``start`` ..
    ``start + INPUT_BLOCK - 1``), the block refilled from step ``i`` (up to step
    ``last``) when ``i`` is past its end; returns the block's first step. Inlined into
    the loops (no call per step)."""
    c = i - start
    if c >= ib.shape[1]:
        count = last + 1 - i
        input_block(kinds, par, U, G, dt, i, count if count < ib.shape[1] else ib.shape[1],
                    ib)
        start = i
        c = 0
    for j in range(u.shape[0]):
        u[j] = ib[j, c]
    return start


@njit(cache=True, nogil=True, fastmath=False)
def input_table(kinds, par, U, G, dt, first, out):
    """``out[:, c]`` = the inputs at step ``first + c``: the samples of an input program
    (for results and for callers that need the arrays)."""
    u = np.empty(kinds.shape[0])
    for c in range(out.shape[1]):
        input_step(kinds, par, U, G, first + c, dt, u)
        for j in range(kinds.shape[0]):
            out[j, c] = u[j]


@njit(cache=True, nogil=True, fastmath=False)
def window_reset(stats, info):
    """Start the window statistics: extremes at +-inf, counters and status at zero."""
    for q in range(stats.shape[0]):
        stats[q, 0] = np.inf
        stats[q, 1] = -np.inf
    for q in range(info.shape[0]):
        info[q] = 0
    info[1] = -1
    info[2] = -1


@njit(cache=True, nogil=True, fastmath=False)
def window_update(stats, info, y, p, Ti, Tdi, stuck, run):
    """One step of the window statistics; returns the length of the current stuck run.

    Running minimum (column 0) and maximum (column 1) of the outputs ``y[:p]`` (rows 0
    .. p-1), the friction ``Ti`` (row p) and the applied torque ``Tdi`` (row p + 1);
    ``info[3]`` counts the stuck steps, ``info[4]`` holds the longest run of consecutive
    stuck steps (``run`` is the current one, 0 after a step that did not stick)."""
    for k in range(p):
        if y[k] < stats[k, 0]:
            stats[k, 0] = y[k]
        if y[k] > stats[k, 1]:
            stats[k, 1] = y[k]
    if Ti < stats[p, 0]:
        stats[p, 0] = Ti
    if Ti > stats[p, 1]:
        stats[p, 1] = Ti
    if Tdi < stats[p + 1, 0]:
        stats[p + 1, 0] = Tdi
    if Tdi > stats[p + 1, 1]:
        stats[p + 1, 1] = Tdi
    if not stuck:
        return 0
    info[3] += 1
    run += 1
    if run > info[4]:
        info[4] = run
    return run


@njit(cache=True, nogil=True, fastmath=False, inline="always")
def stacked_product(MT, NT, x, u, z):
    """z = M x + N u, column by column in the order j = 0 .. n-1, then the inputs.

    Eight columns are fused per pass (then four, then one at a time for the last ones,
    and the inputs two at a time): each element keeps its running sum in a register
    across the fused columns. The additions are the same, in the same order, as one
    axpy per column, so the result is bitwise that of the plain loop; the fewer passes
    write ``z`` fewer times per step. Inlined into the loops (called instead, the
    located loop storing nothing took 1.13 x as long on the built-in model at its
    dithered step).
    """
    n = MT.shape[0]
    R = MT.shape[1]
    m = NT.shape[0]
    n8 = n - n % 8
    n4 = n - n % 4
    for k in range(R):
        z[k] = 0.0
    for j in range(0, n8, 8):
        x0 = x[j]
        x1 = x[j + 1]
        x2 = x[j + 2]
        x3 = x[j + 3]
        x4 = x[j + 4]
        x5 = x[j + 5]
        x6 = x[j + 6]
        x7 = x[j + 7]
        for k in range(R):
            acc = z[k] + MT[j, k] * x0
            acc = acc + MT[j + 1, k] * x1
            acc = acc + MT[j + 2, k] * x2
            acc = acc + MT[j + 3, k] * x3
            acc = acc + MT[j + 4, k] * x4
            acc = acc + MT[j + 5, k] * x5
            acc = acc + MT[j + 6, k] * x6
            z[k] = acc + MT[j + 7, k] * x7
    for j in range(n8, n4, 4):
        x0 = x[j]
        x1 = x[j + 1]
        x2 = x[j + 2]
        x3 = x[j + 3]
        for k in range(R):
            acc = z[k] + MT[j, k] * x0
            acc = acc + MT[j + 1, k] * x1
            acc = acc + MT[j + 2, k] * x2
            z[k] = acc + MT[j + 3, k] * x3
    for j in range(n4, n):
        xj = x[j]
        for k in range(R):
            z[k] += MT[j, k] * xj
    m2 = m - m % 2
    for j in range(0, m2, 2):
        u0 = u[j]
        u1 = u[j + 1]
        for k in range(R):
            acc = z[k] + NT[j, k] * u0
            z[k] = acc + NT[j + 1, k] * u1
    for j in range(m2, m):
        uj = u[j]
        for k in range(R):
            z[k] += NT[j, k] * uj


@njit(cache=True, nogil=True, fastmath=False, inline="always")
def free_velocity(z, n, dv, ub):
    """v0, the velocity at t_{i+1} if the friction over step i is zero: the stacked
    product's velocity row ``z[n]`` plus the feedthrough of the inputs ``ub`` at
    t_{i+1}."""
    v0 = z[n]
    for j in range(ub.shape[0]):
        v0 += dv[j] * ub[j]
    return v0


@njit(cache=True, nogil=True, fastmath=False, inline="always")
def loop_start(kinds, par, U, G, dt, x0, R, p, stats, info):
    """The work arrays of a loop: the state ``x`` (a copy of ``x0``), the stacked
    product ``z`` (R,), the outputs ``y`` (p,) and the inputs at t_i (filled for t_0)
    and t_{i+1}; the window statistics are reset."""
    m = kinds.shape[0]
    ua = np.empty(m)
    input_step(kinds, par, U, G, 0, dt, ua)
    window_reset(stats, info)
    return x0.copy(), np.empty(R), np.empty(p), ua, np.empty(m)


@njit(cache=True, nogil=True, fastmath=False, inline="always")
def step_outputs(z, n, dyf, iv, v, Ti, y):
    """``y`` = the plant outputs at t_i: the stacked product's output rows ``z[n + 1:]``
    plus the friction ``Ti`` through its feedthrough, the velocity (row ``iv``) being the
    law's exact ``v``. Inlined into the loops of every law (no call per step)."""
    for k in range(dyf.shape[0]):
        y[k] = z[n + 1 + k] + dyf[k] * Ti
    if iv >= 0:
        y[iv] = v


@njit(cache=True, nogil=True, fastmath=False, inline="always")
def store_sample(c, store, y, v, Ti, Tdi, stuck, ua, x, Y, V, T, TD, STUCK_OUT, X, UO):
    """Write sample ``c`` of a stored trace and return ``c + 1``: the outputs ``y`` at t_i,
    the velocity ``v``, the friction ``Ti`` held over the step, the applied torque
    ``Tdi``, the stuck flag, the inputs ``ua`` and, with ``store`` 2, the state ``x``.
    Inlined into the loops of every law (no call per step)."""
    for k in range(y.shape[0]):
        Y[k, c] = y[k]
    V[c] = v
    T[c] = Ti
    TD[c] = Tdi
    STUCK_OUT[c] = stuck
    for j in range(ua.shape[0]):
        UO[j, c] = ua[j]
    if store > 1:
        for k in range(x.shape[0]):
            X[c, k] = x[k]
    return c + 1


@intrinsic
def _stream_store(typingctx, arr, index, value):
    """``arr[index] = value`` for a float64 array, written with a non-temporal store
    (past the cache: the line is not read first). ``index`` is an integer for a 1-d
    array, a tuple of integers otherwise; no bounds check, no negative indices.

    The value stored is the same bits; only the way to memory differs (on x86-64 a
    ``movnti``, elsewhere what the target does with LLVM's ``nontemporal`` hint, an
    ordinary store at worst). The stores are weakly ordered: a loop that makes them
    ends with :func:`_store_fence`. Copying blocks of 64 samples into 12 rows of
    393 718 so took 1.0 ms against 3.9 ms with ordinary stores on the benchmark
    machine (the output arrays of a long run do not fit in the cache, and an ordinary
    store first reads its line).
    """
    if not (isinstance(arr, types.Array) and arr.dtype == types.float64):
        return None
    if isinstance(index, types.Integer):
        count = 1
    elif isinstance(index, types.UniTuple) and isinstance(index.dtype, types.Integer):
        count = index.count
    else:
        return None
    if count != arr.ndim:
        return None
    sig = types.void(arr, index, types.float64)

    def codegen(context, builder, signature, args):
        aryty, idxty, valty = signature.args
        ary = context.make_array(aryty)(context, builder, args[0])
        if count == 1:
            idx = [context.cast(builder, args[1], idxty, types.intp)]
        else:
            idx = [context.cast(builder, i, idxty.dtype, types.intp)
                   for i in cgutils.unpack_tuple(builder, args[1], count)]
        ptr = cgutils.get_item_pointer(context, builder, aryty, ary, idx, wraparound=False)
        val = context.cast(builder, args[2], valty, types.float64)
        i64 = context.get_value_type(types.int64)
        st = builder.store(builder.bitcast(val, i64), builder.bitcast(ptr, i64.as_pointer()))
        st.set_metadata("nontemporal",
                        builder.module.add_metadata([context.get_constant(types.int32, 1)]))
        return context.get_dummy_value()

    return sig, codegen


@intrinsic
def _store_fence(typingctx):
    """A full memory fence (``mfence`` on x86-64): the stores of :func:`_stream_store`
    before it are visible before any later memory access."""
    sig = types.void()

    def codegen(context, builder, signature, args):
        builder.fence("seq_cst")
        return context.get_dummy_value()

    return sig, codegen


@njit(cache=True, nogil=True, fastmath=False, inline="always")
def record_width(R, m):
    """Columns of a record of :func:`record_sample`: the ``R`` rows of the stacked
    product, the velocity, the friction at the step's start and over the step, the
    applied torque and the ``m`` inputs."""
    return R + 4 + m


@njit(cache=True, nogil=True, fastmath=False, inline="always")
def record_sample(rec, sb, cb, z, v, T1, Ti, Tdi, stuck, ua):
    """Write what a stored sample is made of into row ``cb`` of the block ``rec``
    (:data:`RECORD_BLOCK` rows, :func:`record_width` columns) and the stuck flag into
    ``sb[cb]``; returns ``cb + 1``.

    The row holds the stacked product ``z`` whole (its output rows give the outputs),
    the velocity ``v``, the friction ``T1`` that acts on the outputs at t_i (through
    their feedthrough), the friction ``Ti`` held over the step, the applied torque
    ``Tdi`` and the inputs ``ua``: a few wide copies into one row kept in the cache
    (writing each value into its own output row instead, the located loop took 1.1 x
    as long on the built-in model at its dithered step). :func:`flush_records` makes the
    samples from a full block. Inlined into the loops (no call per step).
    """
    R = z.shape[0]
    for k in range(R):
        rec[cb, k] = z[k]
    rec[cb, R] = v
    rec[cb, R + 1] = T1
    rec[cb, R + 2] = Ti
    rec[cb, R + 3] = Tdi
    for j in range(ua.shape[0]):
        rec[cb, R + 4 + j] = ua[j]
    sb[cb] = stuck
    return cb + 1


@njit(cache=True, nogil=True, fastmath=False, inline="always")
def keep_sample(store, x, X, rec, sb, cb, cs, z, v, T1, Ti, Tdi, stuck, ua, n, dyf, iv, Y, V,
                T, TD, STUCK_OUT, UO):
    """A stored sample of a loop that gathers its trace in blocks: with ``store`` 2 the
    state ``x`` into row ``cs + cb`` of ``X``, the rest into row ``cb`` of the block
    (:func:`record_sample`, arguments as there), and a full block written to the outputs
    (:func:`flush_records`). Returns ``(cb, cs)``: the samples in the block and those
    written. Inlined into the loops (no call per step)."""
    if store > 1:
        for k in range(n):
            X[cs + cb, k] = x[k]
    cb = record_sample(rec, sb, cb, z, v, T1, Ti, Tdi, stuck, ua)
    if cb == RECORD_BLOCK:
        flush_records(rec, sb, cb, cs, n, dyf, iv, Y, V, T, TD, STUCK_OUT, UO)
        cs += cb
        cb = 0
    return cb, cs


@njit(cache=True, nogil=True, fastmath=False)
def flush_records(rec, sb, count, first, n, dyf, iv, Y, V, T, TD, STUCK_OUT, UO):
    """Samples ``first`` .. ``first + count - 1`` of the stored trace from the first
    ``count`` rows of the block ``rec`` (and flags ``sb``) of :func:`record_sample`.

    The outputs ``Y`` are those of :func:`step_outputs` (the product's output rows plus
    the friction feedthrough ``dyf`` times the friction at t_i, the same operations:
    bitwise the same values), the velocity's row ``iv`` the law's velocity; then the
    velocity ``V`` (which may be that row of ``Y``), the friction ``T`` held over each
    step, the applied torque ``TD``, the stuck flags and the inputs ``UO``. ``n`` is the
    number of states (the product's output rows start at ``n + 1``). The values go to
    memory with :func:`_stream_store` (the output arrays of a long run do not fit in the
    cache): the loop calls :func:`_store_fence` after its last block (a fence after each
    block of 64 samples doubled the copy's time).
    """
    R = rec.shape[1] - 4 - UO.shape[0]
    for k in range(dyf.shape[0]):
        fk = dyf[k]
        if k == iv:
            for c in range(count):
                _stream_store(Y, (k, first + c), rec[c, R])
        else:
            for c in range(count):
                _stream_store(Y, (k, first + c), rec[c, n + 1 + k] + fk * rec[c, R + 1])
    for c in range(count):
        _stream_store(V, first + c, rec[c, R])
    for c in range(count):
        _stream_store(T, first + c, rec[c, R + 2])
    for c in range(count):
        _stream_store(TD, first + c, rec[c, R + 3])
    for j in range(UO.shape[0]):
        for c in range(count):
            _stream_store(UO, (j, first + c), rec[c, R + 4 + j])
    for c in range(count):
        STUCK_OUT[first + c] = sb[c]


@njit(cache=True, nogil=True, fastmath=False, inline="always")
def advance(z, bdf, Ti, x, bound):
    """``x`` = the state at t_{i+1}, ``z[:n] + Bdf Ti``; returns the index of the first
    state beyond ``bound`` in magnitude (or NaN), -1 if none is. Inlined into the loops
    of every law (no call per step)."""
    bad = False
    for k in range(x.shape[0]):
        xk = z[k] + bdf[k] * Ti
        x[k] = xk
        if not abs(xk) <= bound:
            bad = True
    if bad:
        for k in range(x.shape[0]):
            if not abs(x[k]) <= bound:
                return k
    return -1


@keywords
def run_case(MT, NT, bdf, dv, dyf, iv, kinds, par, U, G, dt, N, x0, params, bound,
             Y, V, T, TD, STUCK_OUT, X, UO, store, every, lo, hi, stats, info):
    """Integrate ``N`` steps of one case.

    ``store`` 1 writes the samples of steps 0, every, 2 every, ... (sample c = step c
    every) into Y (p, .), V, T, TD, STUCK_OUT and the inputs UO (m, .); 2 also X (., n);
    0 stores nothing. ``stats`` (p + 2, 2) receives min and max over the steps lo <= i <
    hi of every output (velocity being the exact carried one), of T and of Td, and
    ``info`` the counters of the module docstring. The work arrays are made here (in
    Python: module docstring) and the steps run in :func:`case_loop`.
    """
    x, z, y, ua, ub = loop_start(kinds, par, U, G, dt, x0, MT.shape[1], dyf.shape[0], stats,
                                 info)
    case_loop(MT, NT, bdf, dv, dyf, iv, kinds, par, U, G, dt, N, params, bound, Y, V, T, TD,
              STUCK_OUT, X, UO, store, every, lo, hi, stats, info, x, z, y, ua, ub,
              np.empty((NT.shape[0], INPUT_BLOCK)),
              np.empty((RECORD_BLOCK, record_width(MT.shape[1], NT.shape[0]))),
              np.empty(RECORD_BLOCK, dtype=np.bool_))


@njit(cache=True, nogil=True, fastmath=False, **LOOP_OPTIONS)
def case_loop(MT, NT, bdf, dv, dyf, iv, kinds, par, U, G, dt, N, params, bound, Y, V, T, TD,
              STUCK_OUT, X, UO, store, every, lo, hi, stats, info, x, z, y, ua, ub, ib, rec,
              sb):
    """The steps of :func:`run_case`, given its work arrays (:func:`loop_start`'s, the
    inputs' block ``ib`` and the block of stored samples ``rec``, ``sb`` of
    :func:`record_sample`).

    Compiled without numba's reference counts (``_nrt=False``), as
    :func:`toolkit.simulation.kernel_events.events_loop` is: the loop allocates nothing,
    and every array it is handed is owned by its caller for the length of the call.
    """
    n = MT.shape[0]
    m = NT.shape[0]
    p = dyf.shape[0]
    Tc = params[0]
    Ts = params[1]
    vc = params[2]
    Tb = params[3]
    g = params[4]  # Cv Bdf
    start = -INPUT_BLOCK
    run = 0
    last = False  # the stuck flag of the previous step
    flips = 0
    c = 0  # samples written to the outputs
    cb = 0  # samples in the block rec
    due = 0  # step of the next stored sample
    v = params[5]  # velocity at t_0
    for i in range(N):
        start = block_inputs(kinds, par, U, G, dt, i + 1, N, ib, start, ub)
        stacked_product(MT, NT, x, ua, z)
        v0 = free_velocity(z, n, dv, ub)
        Ti, Tdi, vn, mode = friction_step(v, v0, g, Tc, Ts, vc, Tb)
        stuck = mode == STUCK
        if stuck != last and i > 0:
            flips += 1
        last = stuck
        if store > 0 and i == due:
            cb, c = keep_sample(store, x, X, rec, sb, cb, c, z, v, Ti, Ti, Tdi, stuck, ua, n,
                                dyf, iv, Y, V, T, TD, STUCK_OUT, UO)
            due += every
        if i >= lo and i < hi:
            step_outputs(z, n, dyf, iv, v, Ti, y)
            run = window_update(stats, info, y, p, Ti, Tdi, stuck, run)
        bad = advance(z, bdf, Ti, x, bound)  # the state at t_{i+1}
        if bad >= 0:
            info[0] = 1
            info[1] = i
            info[2] = bad
            break
        v = vn
        for j in range(m):
            ua[j] = ub[j]
    flush_records(rec, sb, cb, c, n, dyf, iv, Y, V, T, TD, STUCK_OUT, UO)
    _store_fence()
    info[5] = flips


@njit(cache=True, nogil=True, fastmath=False)
def run_linear(MT, NT, kinds, par, U, G, dt, N, x0, Y):
    """Linear simulation of the same plant with the friction input held at zero.

    The floor the friction branch is measured against in the benchmark: the same input
    program and stacked product as :func:`run_case` (states, velocity prediction,
    outputs), no law.
    """
    n = MT.shape[0]
    R = MT.shape[1]
    p = Y.shape[0]
    x = x0.copy()
    z = np.empty(R)
    u = np.empty(NT.shape[0])
    for i in range(N):
        input_step(kinds, par, U, G, i, dt, u)
        stacked_product(MT, NT, x, u, z)
        for k in range(p):
            Y[k, i] = z[n + 1 + k]
        for k in range(n):
            x[k] = z[k]
    return x
