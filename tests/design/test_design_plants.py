"""A small telescope-like plant for the design tests, and checks of its construction.

The plant is a two-mass azimuth drive in azimuth coordinates (wheel ratio 1, so that the
friction torque and the wheel rate are azimuth quantities): the drive/wheel inertia
``Jw`` on a local compliance ``kw`` to the structure inertia ``Js``, one flexible dish
mode driven by the structure's acceleration, a PI rate loop on the wheel (motor
tachometer) rate and a PI position loop on the encoder error with rate feedforward. It
follows docs/conventions.md: input ``friction`` (torque at the wheel, N m), output
``velocity`` (wheel rate, rad/s), exogenous inputs ``rate`` and ``dither`` (rad/s).

All values are assumed (round numbers of the size of a 100-m class antenna), chosen so
that the loop is stable and the axis stick-slips at 0.3 mdeg/s; they are not GBT data.
"""

from __future__ import annotations

import math

import numpy as np

from tests.lazy import ct

TWO_PI = 2.0 * math.pi


def two_mass_plant(*, Js=5e9, Jw=2.5e8, f_local=12.0, zeta_local=0.05, f_mode=2.0,
                   zeta_mode=0.02, mode_gain=0.05, f_rate=2.0, f_pos=0.2, el_coupling=0.3):
    """Build the two-mass telescope-like plant.

    Parameters
    ----------
    Js, Jw : float
        Structure and drive/wheel inertia about azimuth, kg m^2.
    f_local, zeta_local : float
        Frequency (Hz) and damping ratio of the wheel-against-structure mode.
    f_mode, zeta_mode : float
        Frequency (Hz) and damping of the dish mode driven by the structure acceleration.
    mode_gain : float
        Cross-elevation pointing per unit rigid-body angle excitation of the dish mode.
    f_rate, f_pos : float
        Rate- and position-loop crossover frequencies, Hz.
    el_coupling : float
        Elevation pointing per unit dish-mode coordinate.
    """
    wl = TWO_PI * f_local
    Jr = 1.0 / (1.0 / Jw + 1.0 / Js)  # reduced inertia of the local mode
    kw = wl ** 2 * Jr
    cw = 2.0 * zeta_local * wl * Jr
    wm = TWO_PI * f_mode
    Kpr = (Js + Jw) * TWO_PI * f_rate
    Kir = Kpr * TWO_PI * f_rate / 4.0
    Kpp = TWO_PI * f_pos
    Kip = Kpp * TWO_PI * f_pos / 4.0
    # states: e (encoder error), ws, delta = thw - ths, ww, zr, zp, q, qd
    n = 8
    A = np.zeros((n, n))
    B = np.zeros((n, 3))  # friction, rate, dither
    e, ws, de, ww, zr, zp, q, qd = range(n)
    # e' = r - ws
    A[e, ws] = -1.0
    B[e, 1] = 1.0
    # structure: Js ws' = kw de + cw (ww - ws)
    A[ws, de] = kw / Js
    A[ws, ww] = cw / Js
    A[ws, ws] = -cw / Js
    A[de, ww] = 1.0
    A[de, ws] = -1.0
    # command u = r + d + Kpp e + zp ; torque tau = Kpr (u - ww) + zr
    # wheel: Jw ww' = tau - kw de - cw (ww - ws) + T
    tau = np.zeros(n)
    tau[e] = Kpr * Kpp
    tau[zp] = Kpr
    tau[ww] = -Kpr
    tau[zr] = 1.0
    tau_b = np.array([0.0, Kpr, Kpr])
    A[ww] = tau / Jw
    A[ww, de] += -kw / Jw
    A[ww, ww] += -cw / Jw
    A[ww, ws] += cw / Jw
    B[ww] = tau_b / Jw
    B[ww, 0] = 1.0 / Jw
    # zr' = Kir (u - ww)
    A[zr, e] = Kir * Kpp
    A[zr, zp] = Kir
    A[zr, ww] = -Kir
    B[zr] = [0.0, Kir, Kir]
    # zp' = Kip e
    A[zp, e] = Kip
    # dish mode: q'' + 2 z wm q' + wm^2 q = ws' (structure acceleration)
    A[q, qd] = 1.0
    A[qd, q] = -wm ** 2
    A[qd, qd] = -2.0 * zeta_mode * wm
    A[qd] += A[ws]
    # outputs
    C = np.zeros((6, n))
    C[0, ww] = 1.0  # velocity
    C[1, e] = 1.0
    C[1, q] = mode_gain * wm ** 2 / 1.0  # cross-elevation error = e + g wm^2 q
    C[2, q] = el_coupling * mode_gain * wm ** 2  # elevation error
    C[3, e] = 1.0  # encoder error
    C[4] = tau  # pinion torque
    C[5, ww] = 1.0  # pinion rate
    D = np.zeros((6, 3))
    D[4] = tau_b
    return ct.ss(A, B, C, D, inputs=["friction", "rate", "dither"],
                 outputs=["velocity", "cross_elevation_error", "elevation_error",
                          "encoder_error", "pinion_torque", "pinion_rate"])


def test_plant_is_stable_and_follows_convention():
    p = two_mass_plant()
    assert "friction" in p.input_labels and "velocity" in p.output_labels
    assert np.all(np.linalg.eigvals(p.A).real < 0.0)
    # tracking: at constant rate the wheel turns at the rate and the errors vanish
    dc = p.dcgain()
    i_r = p.input_labels.index("rate")
    assert np.isclose(dc[p.output_labels.index("velocity"), i_r], 1.0, rtol=1e-9)
    assert abs(dc[p.output_labels.index("cross_elevation_error"), i_r]) < 1e-9
