"""Bounds of the core checked before any work: local worker processes and the grammar of
a quantity's text (:func:`toolkit.core.units.split_quantity`)."""

from __future__ import annotations

import os

import pytest

from toolkit.core import resources
from toolkit.core.checks import ParameterError
from toolkit.core.units import MAX_QUANTITY_CHARS, MAX_UNIT_EXPONENT, split_quantity


def test_workers_are_bounded_by_four_per_cpu(monkeypatch):
    monkeypatch.setattr(os, "cpu_count", lambda: 3)
    assert resources.max_workers() == 12
    assert resources.check_workers(12) == 12
    with pytest.raises(ParameterError, match=r"workers must be <= 12 .*4 per CPU, 3 CPUs"
                                             r"\), got 13") as info:
        resources.check_workers(13)
    assert info.value.parameter == "workers"
    with pytest.raises(ParameterError, match="workers"):
        resources.check_workers(0)
    monkeypatch.setattr(os, "cpu_count", lambda: None)  # unknown: one CPU
    assert resources.max_workers() == 4


@pytest.mark.parametrize("text, number, unit", [
    ("2700 t", 2700.0, "t"), ("8e4 kN m/rad", 8e4, "kN m/rad"), ("-0.5", -0.5, ""),
    ("0.3mdeg/s", 0.3, "mdeg/s"), ("1E-3 kg*m**2", 1e-3, "kg*m**2"), ("5 %", 5.0, "%"),
    ("+.5 m^-4", 0.5, "m^-4"), ("1 (m/s)^2", 1.0, "(m/s)^2"), ("2 (kg m^2)^2", 2.0,
                                                              "(kg m^2)^2"),
])
def test_split_quantity_accepts_the_grammar(text, number, unit):
    assert split_quantity(text, name="k") == (number, unit)


@pytest.mark.parametrize("text", [
    "9**9**9 kg", "2**2**2**2**2 kg", "2 m^5", "2 (m^3)^2", "2 m^2^2", "2 m**0.5",
    "2 m^(2)", "2 kg + 1 kg", "2 kg, 3", "1" * (MAX_QUANTITY_CHARS + 1), "2 m 2",
    "0x10 kg", "1_000 kg", "2 'kg'", "",
])
def test_split_quantity_refuses_everything_else(text):
    with pytest.raises(ParameterError, match=r"^k = .*a quantity is a number"):
        split_quantity(text, name="k")


def test_the_exponent_limit_counts_enclosing_parentheses():
    assert MAX_UNIT_EXPONENT == 4
    split_quantity("1 ((m)^2)^2", name="k")
    with pytest.raises(ParameterError, match="above 4"):
        split_quantity("1 ((m)^2)^-3", name="k")
