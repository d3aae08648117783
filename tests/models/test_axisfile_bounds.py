"""Axis files: quantities are read by a grammar (no expression is evaluated) and the size
of a file (bytes, nesting, chain of bases, structural modes) is bounded before any work,
each refusal naming its limit."""

from __future__ import annotations

import os
import re
import subprocess
import sys
from pathlib import Path

import pytest

from toolkit.core import units
from toolkit.core.checks import ParameterError
from toolkit.core.units import split_quantity
from toolkit.models import axisfile
from toolkit.models.axisfile import (
    MAX_BASE_CHAIN,
    MAX_DEPTH,
    MAX_FILE_BYTES,
    MAX_MODES,
    load,
    quantity_in_si,
)
from toolkit.models.schema import FULL_SCHEMA, SCHEMA

ROOT = Path(__file__).resolve().parents[2]
DATA = ROOT / "toolkit" / "models" / "data"


def _write(path: Path, body: str) -> Path:
    path.write_text('name = "x"\nbase = "gbt"\n' + body)
    return path


# ------------------------------------------------------------- expressions are refused


@pytest.mark.parametrize("text", ["9**9**9 kg", "2**2**2**2**2 kg", "9^9^9 kg",
                                  "(9**9**9) kg", "1e5*1e5 kg"])
def test_an_expression_is_refused_in_under_a_second(text):
    """In a fresh process (a regression would hang or swamp the suite, not fail it):
    refused, naming the key and the text, well within a second."""
    code = ("import time, sys\n"
            "from toolkit.models.axisfile import quantity_in_si\n"
            "t = time.perf_counter()\n"
            "try:\n"
            f"    quantity_in_si('moving_mass', {text!r}, None, 'kg')\n"
            "except ValueError as exc:\n"
            "    print(time.perf_counter() - t); print(exc)\n"
            "else:\n"
            "    sys.exit('accepted')\n")
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                          cwd=ROOT, timeout=10, env={**os.environ, "PYTHONPATH": str(ROOT)})
    assert proc.returncode == 0, proc.stderr
    elapsed, message = proc.stdout.split("\n", 1)
    assert float(elapsed) < 1.0
    assert message.startswith(f"moving_mass = {text!r}: ") and "a quantity is" in message


@pytest.mark.parametrize("text, words", [
    ("1e400 kg", ["must be finite"]), ("nan kg", ["must be finite"]),
    ("-inf kg", ["must be finite"]), ("information kg", ["no number first"]),
    ("kg", ["no number first"]), ("2 m^5", ["above 4"]), ("2 (m^2)^3", ["above 4"]),
    ("2 m^x", ["not an integer"]), ("2 ((((m))))", ["deeper than 3"]),
    ("2 kg m m m m m m m m", ["more than 8 unit names"]), ("2 kg; x", ["';'"]),
    ("2 (kg", ["without its ')'"]), ("2 kg*", ["ends with an operator"]),
    ("2 m 3", ["'3'"]), ("1" * 101 + " kg", ["longer than 100 characters"]),
    ("2 m.s", ["'.'"]), ("2 __import__", ["unknown unit"]),
])
def test_text_outside_the_grammar_is_refused_naming_key_and_text(text, words):
    with pytest.raises(ParameterError) as info:
        quantity_in_si("moving_mass", text, None, "kg")
    msg = str(info.value)
    assert info.value.parameter == "moving_mass"
    assert msg.startswith(f"moving_mass = {text!r}: ")
    for w in words:
        assert w in msg


def test_a_unit_beside_a_plain_number_is_held_to_the_grammar():
    with pytest.raises(ParameterError, match=r"moving_mass = '9.0 \*\*9\*\*9 kg': '\*\*'"):
        quantity_in_si("moving_mass", 9.0, "**9**9 kg", "kg")
    assert quantity_in_si("moving_mass", 2.5, "t", "kg") == 2500.0


@pytest.mark.parametrize("text, si_unit, expected", [
    ("2700 t", "kg", 2.7e6), ("8e4 kN m/rad", "N m/rad", 8e7), ("150 %", "1", 1.5),
    ("2 kg*m**2", "kg m^2", 2.0), ("2 kg m^2", "kg m^2", 2.0), ("(2) kg", None, None),
    ("4 m^-1 m^2", "m", 4.0), ("3 (m/s)/s", "m/s^2", 3.0), ("-3 m", "m", -3.0),
    (".5 s^-1", "Hz", 0.5), ("0.0015", "1", 0.0015), ("1 (kg m^2)^2/(kg m^2)", "kg m^2", 1.0),
])
def test_accepted_forms(text, si_unit, expected):
    if si_unit is None:  # a number in parentheses is not a number
        with pytest.raises(ParameterError, match="no number first"):
            quantity_in_si("k", text, None, "kg")
        return
    assert quantity_in_si("k", text, None, si_unit) == pytest.approx(expected, rel=1e-15)


# --------------------------------------- every form of the docs and the built-in files


def _documented_quantities() -> list[tuple[str, str]]:
    """(parameter, text) of every quoted quantity given to a parameter in the docs and
    the built-in axis files (``key = "..."`` and ``key = { value = "..." }``)."""
    files = sorted(DATA.glob("*.toml")) + sorted((ROOT / "docs").glob("*.md")) \
        + sorted((ROOT / "docs" / "guide").glob("*.md"))
    found = set()
    for f in files:
        for m in re.finditer(r"^\s*(\w+)\s*=\s*(.+)$", f.read_text(), re.M):
            key, rest = m.groups()
            if key not in SCHEMA:
                continue
            if rest.lstrip().startswith("{"):
                rest = (re.search(r"value\s*=\s*(\[[^\]]*\]|\"[^\"]*\")", rest) or [""])[0]
            for q in re.findall(r'"([^"]*)"', rest):
                found.add((key, q))
    return sorted(found)


DOCUMENTED = _documented_quantities()


def _quoted_quantities() -> list[str]:
    """Every quoted "number unit" text of the docs, the built-in files and the example
    axis files of the tests (in prose, TOML or Python)."""
    files = sorted(DATA.glob("*.toml")) + sorted((ROOT / "docs").glob("*.md")) \
        + sorted((ROOT / "docs" / "guide").glob("*.md")) + [ROOT / "tests" / "example_axes.py"]
    pattern = r'"([-+]?[0-9][0-9.]*(?:e[-+]?[0-9]+)? ?[A-Za-z%][^"\n]{0,25})"'
    return sorted({q for f in files for q in re.findall(pattern, f.read_text())})


QUOTED = _quoted_quantities()


def test_the_docs_and_built_in_files_give_many_quantities():
    texts = {t for _, t in DOCUMENTED}
    assert len(DOCUMENTED) >= 15 and len(QUOTED) >= 25
    assert {"2700 t", "8e4 kN m/rad", "350 mm"} <= texts
    assert {"60 lbf ft/rad", "0.67 mdeg/s", "2 %", "1.1e9 kg m^2"} <= set(QUOTED)


#: texts the docs show being refused (pint alone would have read them)
REFUSED_IN_DOCS = {"1e5*1e5 kg", "2 kg + 1 kg", "2 m^5", "1e400 kg", "9**9**9 kg"}


@pytest.mark.parametrize("text", QUOTED)
def test_quoted_quantity_reads_as_pint_read_the_whole_text(text):
    """Split by the grammar and given to pint as number and unit: the same quantity (in
    base units, exactly) as pint's parser of the whole text, or refused where it was
    (or where the docs say it is)."""
    pint = pytest.importorskip("pint")
    ureg = units._registry()  # the loader's own registry (the same definitions)

    def whole():  # pint's expression parser: only on texts without powers of numbers
        q = ureg.Quantity(text)
        return (q if isinstance(q, ureg.Quantity) else ureg.Quantity(q)).to_base_units()

    try:
        number, unit = split_quantity(text, name="k")
        after = ureg.Quantity(number, unit or "dimensionless").to_base_units()
    except (ValueError, pint.errors.PintError):
        if text in REFUSED_IN_DOCS:
            return
        assert "**" not in text and "^" not in text  # safe to give pint whole
        with pytest.raises(Exception):  # noqa: B017 (pint raises assorted errors)
            whole()
        return
    before = whole()  # the grammar accepted it: no expression to evaluate
    assert after.units == before.units and after.magnitude == before.magnitude


@pytest.mark.parametrize("key, text", DOCUMENTED, ids=[f"{k}={t}" for k, t in DOCUMENTED])
def test_documented_quantity_reads_as_pint_read_the_whole_text(key, text):
    """The same value as pint's own parser of the whole text gives (for these texts,
    without expressions, it is safe), and refused where it refused."""
    pytest.importorskip("pint")
    ureg = units._registry()  # the loader's own registry (the same definitions)
    pint_unit, rad_exp, _ = axisfile._SI[SCHEMA[key][0]]
    if text in REFUSED_IN_DOCS:  # a file the docs show refused (docs-check markers)
        with pytest.raises(ParameterError, match="a quantity is"):
            quantity_in_si(key, text, None, SCHEMA[key][0])
        return
    split_quantity(text, name=key)  # in the grammar: pint may parse it whole, safely
    try:
        q = ureg.Quantity(text.strip())
        q = q if isinstance(q, ureg.Quantity) else ureg.Quantity(q)
        root = dict(ureg.get_root_units(q.units)[1]._units)
        before = float(q.to(pint_unit).magnitude) if root.get("radian", 0) in rad_exp \
            else None
    except Exception:
        before = None
    if before is None:
        with pytest.raises(ParameterError):
            quantity_in_si(key, text, None, SCHEMA[key][0])
    else:
        assert quantity_in_si(key, text, None, SCHEMA[key][0]) == before


@pytest.mark.parametrize("name", sorted(p.name for p in DATA.glob("*.toml")))
def test_built_in_files_load(name):
    from toolkit.models import elevation

    if elevation.axis_kind(DATA / name) == "elevation":  # its own schema, no servo keys
        assert set(elevation.from_toml(DATA / name).params) == set(elevation.ELEVATION_SCHEMA)
        return
    _, params, _ = load(DATA / name)
    assert set(params) == set(FULL_SCHEMA)  # the servo's parameters too, at their defaults


# ----------------------------------------------------------------------- size bounds


def test_deep_nesting_is_refused_naming_the_limit(tmp_path):
    for body in ("[parameters]\nmoving_mass = " + "[" * 3000 + "]" * 3000 + "\n",
                 "[parameters]\nmoving_mass = " + "{a=" * 3000 + "1" + "}" * 3000 + "\n",
                 "[parameters]\nmoving_mass" + ".a" * 3000 + " = 1\n",
                 "name" + ".a" * 100 + " = 1\n"):
        path = tmp_path / "deep.toml"
        path.write_text(body)
        axisfile._read_toml.cache_clear()
        with pytest.raises(ParameterError, match=f"MAX_DEPTH = {MAX_DEPTH} levels"):
            load(path)


def test_nesting_within_the_limit_and_brackets_in_strings_pass(tmp_path):
    # brackets inside strings and comments do not count
    body = ('description = "' + "[" * 40 + '"\n# ' + "{" * 40 + "\n[parameters]\n"
            'moving_mass = { value = "2700 t", source = "' + "]" * 40 + '" }\n'
            "mode_frequency = [1.2, 1.9, 2.5, 3.1]\n")
    _, params, _ = load(_write(tmp_path / "ok.toml", body))
    assert params["moving_mass"].value == 2.7e6


def test_a_large_file_is_refused_before_it_is_read(tmp_path, monkeypatch):
    path = _write(tmp_path / "big.toml", "# " + "x" * MAX_FILE_BYTES + "\n")
    monkeypatch.setattr(axisfile.tomllib, "loads", lambda *a: pytest.fail("parsed"))
    with pytest.raises(ParameterError, match=f"MAX_FILE_BYTES = {MAX_FILE_BYTES} bytes"):
        load(path)


def test_a_long_chain_of_bases_is_refused_naming_the_limit(tmp_path):
    (tmp_path / "c0.toml").write_text('name = "x"\nbase = "gbt"\n')
    for i in range(1, 1500):
        (tmp_path / f"c{i}.toml").write_text(f'name = "x"\nbase = "c{i - 1}.toml"\n')
    with pytest.raises(ParameterError, match=f"MAX_BASE_CHAIN = {MAX_BASE_CHAIN} files") as info:
        load(tmp_path / "c1499.toml")
    assert info.value.parameter == "base"
    # a chain at the limit loads
    load(tmp_path / f"c{MAX_BASE_CHAIN - 2}.toml")  # + the built-in base = the limit


@pytest.mark.parametrize("n", [MAX_MODES + 1, 100_000])
def test_too_many_modes_are_refused_before_any_entry_is_read(n, tmp_path, monkeypatch):
    path = _write(tmp_path / "modes.toml",
                  "[parameters]\nmode_frequency = [" + ", ".join(["1.0"] * n) + "]\n")
    def read(key, *args, **kwargs):
        # the built-in base's four modes are read; none of the file's list
        assert not re.fullmatch(r"mode_frequency\[\d{2,}\]", key), "an entry was read"
        return quantity_in_si(key, *args, **kwargs)

    monkeypatch.setattr(axisfile, "quantity_in_si", read)
    with pytest.raises(ParameterError, match=f"{n} structural modes, more than the limit "
                                             f"of MAX_MODES = {MAX_MODES}") as info:
        load(path)
    assert info.value.parameter == "mode_frequency"


def test_the_mode_limit_is_one_the_memory_check_still_decides():
    from toolkit.core.resources import analysis_memory
    from toolkit.models.schema import state_names

    n = len(state_names(MAX_MODES))
    assert n == 2008
    assert analysis_memory(n) < 2**30 and analysis_memory(n, samples=40_000) < 3 * 2**30
