"""Symbolic derivations (sympy): the single source of every closed-form formula.

Nothing here imports the numeric toolkit; ``toolkit`` imports from here, and only
lazily or through generated code, so that ``import toolkit`` does not load sympy.

Modules
-------
symbols
    The shared symbols, with their assumptions and units.
smooth_image
    Smooth images of Coulomb friction under sine, triangle, square and Gaussian dither
    (paper eq. 10-12); the sine derived twice.
linearisation
    Linear gain (eq. 13-14) and the relative error of the tangent.
describing
    Describing functions: relay, bias plus sinusoid, dithered laws, their peaks and
    zero-bias gains.
stick
    Torque that holds a stuck wheel (eq. 5-7).
averaged
    Averaged linear system (eq. 9, 14-15).
breakaway
    Torque that keeps an inertial wheel moving through every reversal (section III).
backlash
    Describing function of friction-dominated backlash (a gear's play).
special
    Stable special-function combinations (Carlson D, scaled Bessel I) for code generation.
codegen
    Writes ``toolkit/friction/generated.py`` from the expressions above.
"""
