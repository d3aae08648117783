"""A flow's modal form asked for by two phases at once (the transitions of a large
loop's Jacobian run on two threads) is the same form for both: the second caller must
not find a half-made form and take another propagator (a different rounding in a Newton
step's Jacobian, so a run's fixed point and multipliers could depend on the threads'
timing)."""

from __future__ import annotations

import threading
import time

import numpy as np

from tests.linear.test_freqresp import _modal_chain
from toolkit.analysis import orbit


def test_modal_form_asked_on_two_threads_is_one_form(monkeypatch):
    A, B, _ = _modal_chain(40, seed=11)  # 80 states: above the modal propagator's floor
    fl = orbit.Flow(A, B[:, 0], np.r_[np.zeros(A.shape[0]), 1.0][None, :], 0.01)
    slow = orbit.eigenbasis

    def eigenbasis(M):  # the first caller still at work when the second one asks
        time.sleep(0.3)
        return slow(M)

    monkeypatch.setattr(orbit, "eigenbasis", eigenbasis)
    got = {}

    def ask(name):
        got[name] = fl.propagator(0.7)

    first = threading.Thread(target=ask, args=("first",))
    first.start()
    time.sleep(0.1)
    ask("second")
    first.join()
    assert fl._modal() is not None  # a well-conditioned basis: the modal propagator
    assert np.array_equal(got["first"], got["second"])
