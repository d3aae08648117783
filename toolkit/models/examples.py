"""Small example plants following the plant convention (docs/conventions.md).

They are the exact cases of the limit-cycle tests and benchmarks, and small enough to
try the toolkit on: relay feedback of a third-order plant, a PID-positioned mass, and a
telescope-like two-mass axis tracking a constant rate. Each returns a continuous
``control.StateSpace`` with an input named ``friction`` and an output named
``velocity``. Their parameters are illustrative (SI units, no published source).
python-control is imported by the builders that return its systems, on first use, so
that importing this module (for :func:`gbt_with_modes`, say) does not load it.
"""

from __future__ import annotations

import numpy as np

from toolkit.core import checks as check
from toolkit.core.signature import keywords
from toolkit.models.telescope import gbt

__all__ = ["relay_plant", "pid_mass", "two_mass", "pulled_mass", "gbt_with_modes"]


@keywords
def relay_plant(*, p=1.0, wp=2.0, zp=0.1, wz=6.0, zz=0.3):
    """Third-order plant of relative degree one whose phase dips below -180 deg.

    H(s) = (s^2 + 2 zz wz s + wz^2) / ((s + p)(s^2 + 2 zp wp s + wp^2)), friction to
    velocity; under T = -Tc sgn v it is relay feedback. With the default values the
    Nyquist curve crosses the negative real axis twice (2.17 and 5.54 rad/s), so the
    describing function finds two cycles: a stable one and a small unstable one
    (amplitude 0.175 Tc at 0.881 Hz), both real (the exact method finds an unstable
    relay cycle of period 1.24 s beside the stable one of 2.90 s).

    Parameters
    ----------
    p : float
        The real pole, rad/s.
    wp : float
        Natural frequency of the complex poles, rad/s.
    zp : float
        Damping ratio of the complex poles.
    wz : float
        Natural frequency of the complex zeros, rad/s.
    zz : float
        Damping ratio of the complex zeros.
    """
    import control as ct  # on first use (see the module's docstring)

    num = [1.0, 2 * zz * wz, wz**2]
    den = np.polymul([1.0, p], [1.0, 2 * zp * wp, wp**2])
    s = ct.tf2ss(ct.tf(num, den))
    return ct.ss(s.A, s.B, s.C, s.D, inputs=["friction"], outputs=["velocity"],
                 name="relay plant")


@keywords
def pid_mass(*, m=1.0, kp=4.0, kd=2.0, ki=2.0):
    """Mass m (kg) positioned by a PID loop; states position, velocity, error integral.

    Parameters
    ----------
    m : float
        The mass, kg.
    kp : float
        Proportional gain, N/m.
    kd : float
        Derivative gain, N s/m.
    ki : float
        Integral gain, N/(m s).
    """
    import control as ct  # on first use (see the module's docstring)

    A = np.array([[0, 1, 0], [-kp / m, -kd / m, -ki / m], [1, 0, 0]], dtype=float)
    B = np.array([[0, 0], [1 / m, kp / m], [0, -1]], dtype=float)
    C = np.array([[0, 1, 0], [1, 0, 0], [-kp, -kd, -ki]], dtype=float)
    D = np.array([[0, 0], [0, 0], [0, kp]], dtype=float)
    return ct.ss(A, B, C, D, inputs=["friction", "setpoint"],
                 outputs=["velocity", "position", "control"], name="PID-positioned mass")


@keywords
def two_mass(*, J1=1.0, J2=10.0, k=4000.0, cdamp=40.0, kv=50.0, ki_v=1000.0, kp=1.0,
             ki_p=0.2):
    """Telescope-like axis: drive inertia J1 (with the friction) on a spring k to the
    load J2; PI rate loop on the drive rate, PI position loop on the load angle with
    rate feedforward, tracking a constant rate r. States: reference angle, drive angle
    and rate, load angle and rate, rate-loop and position-loop integrals. The absolute
    angles ramp (one invariant direction); the error output is bounded.

    Parameters
    ----------
    J1 : float
        Drive inertia, kg m^2.
    J2 : float
        Load inertia, kg m^2.
    k : float
        Stiffness of the spring between them, N m/rad.
    cdamp : float
        Damping of the spring, N m s/rad.
    kv : float
        Proportional gain of the rate loop, N m s/rad.
    ki_v : float
        Integral gain of the rate loop, N m/rad.
    kp : float
        Proportional gain of the position loop, 1/s.
    ki_p : float
        Integral gain of the position loop, 1/s^2.
    """
    import control as ct  # on first use (see the module's docstring)

    n = 7
    I = np.eye(n)
    TR, T1, W1, T2, W2, ZV, ZP = range(n)
    A, B = np.zeros((n, n)), np.zeros((n, 2))
    B[TR, 1] = 1.0
    A[T1, W1] = A[T2, W2] = 1.0
    wc = kp * (I[TR] - I[T2]) + ki_p * I[ZP]  # rate command, plus r (feedforward)
    u = kv * (wc - I[W1]) + ki_v * I[ZV]
    spring = k * (I[T1] - I[T2]) + cdamp * (I[W1] - I[W2])
    A[W1] = (u - spring) / J1
    B[W1] = [1.0 / J1, kv / J1]
    A[W2] = spring / J2
    A[ZV] = wc - I[W1]
    B[ZV, 1] = 1.0
    A[ZP] = I[TR] - I[T2]
    C = np.vstack([I[W1], I[TR] - I[T2], I[T2]])
    return ct.ss(A, B, C, np.zeros((3, 2)), inputs=["friction", "rate"],
                 outputs=["velocity", "error", "angle"], name="two-mass rate loop")


@keywords
def pulled_mass(*, m=1.0, k=2.0):
    """Mass m (kg) on a spring k (N/m) whose far end moves at the input rate ``pull``.

    The stick-slip example of the LuGre paper (Canudas de Wit et al., IEEE TAC 40(3),
    1995, section IV: unit mass, k = 2 N/m, pulled at 0.1 m/s). States: spring
    extension e (m) and mass velocity v (m/s); outputs velocity and spring_force = k e.

    Parameters
    ----------
    m : float
        The mass, kg.
    k : float
        The spring's stiffness, N/m.
    """
    import control as ct  # on first use (see the module's docstring)

    A = np.array([[0.0, -1.0], [k / m, 0.0]])
    B = np.array([[0.0, 1.0], [1.0 / m, 0.0]])
    C = np.array([[0.0, 1.0], [k, 0.0]])
    return ct.ss(A, B, C, np.zeros((2, 2)), inputs=["friction", "pull"],
                 outputs=["velocity", "spring_force"], states=["extension", "velocity"],
                 name="spring-pulled mass")


@keywords
def gbt_with_modes(*, n_states: int = 64, f_hi: float = 9.5, damping: float = 0.02):
    """The built-in GBT-like model with extra lightly damped structural modes, so that it
    has ``n_states`` states: the scale of a finite-element reduction of a large antenna.

    The model's own four modes are kept; ``(n_states - 16) / 2`` more are spread
    geometrically from just above its highest mode up to ``f_hi`` (Hz) with damping
    ratio ``damping`` and a participation of ``0.02 / k`` each (k extra modes), so that
    together they add 2 % to the structure's modal participation and the linear loop
    stays stable; their output gains repeat those of the model's modes in turn. The
    extra modes are illustrative, not a model of any telescope. Returns a
    :class:`toolkit.models.telescope.TelescopeModel`.

    Parameters
    ----------
    n_states : int
        The states of the model: at least the built-in model's, more by an even
        number.
    f_hi : float
        Frequency of the highest extra mode, Hz.
    damping : float
        Damping ratio of the extra modes.
    """
    base = gbt()
    n_base = base.plant.nstates
    n_states = check.integer("n_states", n_states, minimum=n_base)
    if (n_states - n_base) % 2:
        raise check.ParameterError("n_states", f"n_states must be an integer >= {n_base} "
                                               f"with n_states - {n_base} even, got {n_states!r}")
    k = (n_states - n_base) // 2
    if k == 0:
        return base
    f0 = np.asarray(base.value("mode_frequency"), dtype=float)
    over = {"mode_frequency": list(f0) + list(np.geomspace(f0[-1] * 1.05, f_hi, k)),
            "mode_damping": list(base.value("mode_damping")) + [damping] * k,
            "mode_participation": list(base.value("mode_participation")) + [0.02 / k] * k}
    for name in ("mode_encoder_gain", "mode_cross_elevation_gain", "mode_elevation_gain"):
        g = list(np.atleast_1d(base.value(name)))
        over[name] = g + list(np.resize(g, k))
    return gbt(**over)
