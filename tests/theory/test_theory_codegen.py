"""The generated numeric module is exactly what the derivations print, and evaluates them."""

import itertools
from pathlib import Path

import numpy as np
import pytest

from tests.lazy import LazyModule
from toolkit.friction import generated as gen

# sympy and the derivations: imported when a test first uses them, not at collection
sp = LazyModule("sympy")
codegen = LazyModule("theory.codegen")

GENERATED = Path(__file__).resolve().parents[2] / "toolkit" / "friction" / "generated.py"

# sample values per argument name, away from branch boundaries (at a boundary, a float
# comparison and the exact one may take different branches, which tests nothing)
SAMPLES = {
    "v": [-2.3, -0.9, -0.31, 0.0, 0.17, 0.55, 0.93, 1.6],
    "T_c": [1.0, 2.75],
    "d_0": [0.8, 1.45],
    "x": [0.05, 0.4, 0.77, 0.98, 1.3, 2.2],
    "A": [1e-3, 0.3, 0.79, 0.81, 1.5, 6.0, 40.0],
    "B": [-2.0, -0.4, 0.0, 0.25, 0.9, 3.5],
    "T_s": [1.1, 3.0, 7.5],
    "b": [0.05, 0.9, 2.5],  # backlash play, rad (A <= b/2 and A > b/2 among the A)
    "v_s": [0.07, 0.6, 2.4],  # Stribeck speed: A and v on both sides of it
    "omega": [0.3, 12.0],
    "sigma_0": [1e3, 4e6],
    "sigma_1": [0.0, 25.0],
    "sigma_2": [0.2],
}


@pytest.mark.slow
def test_regenerating_gives_identical_bytes():
    # the committed numerics cannot drift from the sympy derivations
    assert codegen.generate() == GENERATED.read_text()


# The cases are named from the generated module (a cheap read at collection); the sympy
# expressions are derived once, when the first case runs, not while the suite collects.
NAMES = sorted(n for n in vars(gen) if not n.startswith("_") and callable(getattr(gen, n))
               and getattr(getattr(gen, n), "__module__", "") == gen.__name__)


@pytest.fixture(scope="module")
def derived() -> dict:
    """Every generated function's arguments and expression, derived once for the module
    (the whole theory: several seconds of sympy, charged to the module's set-up)."""
    return {name: (args, expr) for name, args, expr, _doc in codegen.registry()}


def test_every_derivation_has_a_generated_function(derived):
    assert sorted(derived) == NAMES


@pytest.mark.parametrize("name", NAMES)
def test_generated_numerics_equal_sympy_evaluation(name, derived):
    args, expr = derived[name]
    fn = getattr(gen, name)
    names = [str(a) for a in args]
    grid = list(itertools.product(*[SAMPLES[n] for n in names]))
    cols = [np.array([g[i] for g in grid]) for i in range(len(names))]
    got = np.asarray(fn(*cols), dtype=float) * np.ones(len(grid))
    checked = 0
    for k, point in enumerate(grid):
        subs = {a: sp.Float(p, 30) for a, p in zip(args, point, strict=True)}
        exact = expr.subs(subs)
        exact = exact.rewrite(sp.Piecewise) if exact.has(sp.Piecewise) else exact
        ref = complex(sp.N(exact, 30))
        if not np.isfinite(ref.real):
            assert not np.isfinite(got[k]) or got[k] == ref.real, (name, point)
            continue
        # 1e-12 relative: the generated code is the same formula in double precision;
        # the absolute floor covers values that are exactly zero
        assert abs(ref.imag) < 1e-25, (name, point)
        assert abs(got[k] - ref.real) <= 1e-12 * abs(ref.real) + 1e-15, (name, point, got[k],
                                                                         ref.real)
        checked += 1
    assert checked >= len(grid) // 2


def test_generated_functions_broadcast_and_accept_scalars():
    out = gen.smooth_image_sine(np.array([[0.1], [0.2]]), 1.0, np.array([0.5, 1.0, 2.0]))
    assert out.shape == (2, 3)
    assert np.ndim(gen.linear_gain_square(1.0, 2.0)) == 0
