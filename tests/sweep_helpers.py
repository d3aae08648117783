"""Helpers for the sweep tests: an executor that counts the cases it runs."""

from __future__ import annotations

from concurrent.futures import ThreadPoolExecutor


class CountingExecutor(ThreadPoolExecutor):
    """One thread; counts the cases it is given."""

    def __init__(self):
        super().__init__(max_workers=1)
        self.cases = 0

    def submit(self, fn, parcel, cases):
        self.cases += len(cases)
        return super().submit(fn, parcel, cases)
