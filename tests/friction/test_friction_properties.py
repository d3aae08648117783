"""Invariants of the friction numerics over random parameters (hypothesis)."""

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from toolkit import friction

pos = st.floats(min_value=1e-3, max_value=1e3, allow_nan=False, allow_infinity=False)
ratio = st.floats(min_value=-30.0, max_value=30.0, allow_nan=False, allow_infinity=False)
wave = st.sampled_from(friction.WAVEFORMS)
FAST = settings(max_examples=60, deadline=None)


@FAST
@given(Tc=pos, d0=pos, x=st.lists(ratio, min_size=2, max_size=8), wf=wave)
def test_smooth_image_is_bounded_odd_and_nonincreasing(Tc, d0, x, wf):
    v = np.sort(np.array(x)) * d0
    T = friction.smooth_image(v, Tc, d0, waveform=wf)
    assert np.all(np.abs(T) <= Tc * (1 + 1e-15))  # never more than Coulomb friction
    np.testing.assert_allclose(friction.smooth_image(-v, Tc, d0, waveform=wf), -T, rtol=1e-15,
                               atol=1e-300)
    assert np.all(np.diff(T) <= 1e-15 * Tc)  # friction opposes motion: T_hat decreasing
    assert np.all(T * v <= 0)  # and never pushes: dissipative


@FAST
@given(Tc=pos, d0=pos, a=st.lists(st.floats(min_value=0.0, max_value=50.0), min_size=1,
                                   max_size=8), wf=wave)
def test_dithered_df_lies_between_zero_peak_and_relay(Tc, d0, a, wf):
    A = np.array(a) * d0
    N = friction.dithered_describing_function(A, Tc, d0, waveform=wf)
    assert np.all(np.isfinite(N)) and np.all(N >= 0)
    _, peak = friction.describing_function_peak(Tc, d0, waveform=wf)
    assert np.all(N <= peak * (1 + 1e-12))
    # averaging can only lower the relay's first harmonic: N <= 4 Tc/(pi A)
    with np.errstate(divide="ignore"):
        relay = friction.coulomb_describing_function(A, Tc)
    assert np.all(N <= relay * (1 + 1e-12))


@FAST
@given(Tc=pos, A=st.floats(min_value=1e-3, max_value=1e3),
       b=st.floats(min_value=-5.0, max_value=5.0))
def test_bias_df_bounds(Tc, A, b):
    n_a, n_b = friction.bias_describing_function(A, b * A, Tc)
    assert 0 <= n_a <= 4 * Tc / (np.pi * A) * (1 + 1e-15)
    # the bias gain of a relay: mean output / bias, between Tc/|B| and 2 Tc/(pi A)
    assert n_b > 0
    if b * A != 0:  # b * A underflows to 0 for subnormal b
        assert n_b <= Tc / abs(b * A) * (1 + 1e-12)
