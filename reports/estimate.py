"""The wall time of a design document, estimated before its runs start.

A document is its analyses (the design and its chart, the limit cycle, exact and by the
describing function) and its runs of the reference simulator: the undithered run, the
settled limit cycle, the chosen and the paper's dither, the error budget, the validation's
amplitude sweep, the checks under Stribeck and LuGre friction and the robustness study
(:func:`document_runs`). Their cost is counted in units of the probe of
:func:`toolkit.models.size.probe_seconds` (the eigenvalues of a dense 256-state matrix,
timed here and now), which carries the speed and the present load of this machine into
the figure, as for the single commands (:data:`toolkit.models.size.COMMAND_COST`):

- each run's steps at its own step size, at :data:`STEP_COST` per step;
- the analyses at the size-dependent parts of the ``select`` (twice: the design and its
  chart) and ``limit-cycle`` costs of :data:`~toolkit.models.size.COMMAND_COST`;
- :data:`BUILD_COST` for the rest (the imports, the derivations, twelve figures, the
  typesetting).

The figure is an upper one: the robustness cases are counted at the finest step any of
them takes (the slowest rate of the study). Results the cache of an earlier build holds
for this document (:func:`served_runs`, read from the entries' headers) are not counted;
when it holds them all the build is counted at :data:`WARM_BUILD_COST`, and the line
printed says how many of the runs the cache serves. ``--max-time`` bounds it as it
bounds a single command, by default at
:data:`DOCUMENT_MAX_TIME` (a document is hundreds of runs: the built-in model's first
full build is estimated at about a quarter of an hour on a loaded 2-core machine, where
a single command's default bound is 10 minutes): a longer document is refused before its
first run.
"""

from __future__ import annotations

from reports.context import plant_of
from toolkit.core.resources import format_seconds
from toolkit.errors import ResourceLimitError
from toolkit.models.size import COMMAND_COST, PROBE_STATES, probe_seconds

__all__ = ["DOCUMENT_MAX_TIME", "STEP_COST", "BUILD_COST", "WARM_BUILD_COST", "SETTLED_DURATION",
           "BUDGET_RUNS", "LAW_RUNS", "document_runs", "served_runs", "document_time",
           "check_document_time"]

#: the wall time a document may take unless ``--max-time`` says otherwise, s
DOCUMENT_MAX_TIME = 3600.0

#: cost of one step of the reference simulator, probe units, ``(floor, per x^2)`` with
#: ``x = n / PROBE_STATES``. The floor: the built-in 16-state model's quick document
#: (``--quick --no-cache``, its first build: numba's compilation included) ran 3.81e7
#: steps in 59.7 s with the probe at 0.119 s, 1.3e-5 probes per step (a single 40-s run
#: alone took 3.2e-5 to 4.0e-5; the document runs its studies two at a time), at a load of
#: 9 to 11 on this project's 2-core machine; set at twice that, as the coefficients of
#: ``COMMAND_COST``. The n^2 part is ``simulate``'s of ``COMMAND_COST``, per step
STEP_COST = (2.6e-5, COMMAND_COST["simulate"][0] / 40_000.0)

#: the part of a build that is neither a run nor a size-dependent analysis, probe units:
#: the imports, the sympy derivations (13 s of it), the figures and the typesetting. The
#: quick build above took 118.4 s, of which 59.7 s were runs and 2.1 s the analyses:
#: 56.6 s, 476 probes, raised to 1.5 times
BUILD_COST = 700.0

#: the fixed part of a build whose runs the cache serves, probe units: reading the
#: entries, the figures' SVG from their records, the sections' text and the typesetting.
#: The built-in model's second build with nothing changed, the whole process, took 4.37 s
#: with the probe at about 0.128 s (34 probes; load 8.5 on the 2-core machine) and 3.78 to
#: 4.07 s with it at about 0.034 s (111 to 120 probes; load 4.7 to 4.9), the probes
#: inferred from the estimates the builds printed: the larger, raised to 1.5 times. A
#: warm build is mostly reading files and typesetting, which a loaded machine slows less
#: than it slows the probe, so on a loaded machine the figure is well above the time
WARM_BUILD_COST = 180.0

#: the settled limit cycle's run, s: at least 200 s (and five periods:
#: :func:`toolkit.analysis.limitcycle.compare_with_simulation`), at the undithered step
SETTLED_DURATION = 200.0

#: runs of the error budget (:func:`toolkit.models.budget.error_budget`): the ideal loop,
#: one per source (quantisation, sensor noise, wind), the dither's linear leak, and one
#: of the sampled servo
BUDGET_RUNS = 6

#: runs of the checks under other friction laws (``check_laws``: 14) and of the design
#: for the most compliant LuGre variant when the chosen dither does not slide it (2)
LAW_RUNS = 16


def document_runs(ctx) -> list[tuple[str, int, int]]:
    """The runs a document makes, each kind with its count and the steps of each.

    Parameters
    ----------
    ctx : reports.context.Context
        The build's context; its design is made (the dithered runs' step follows from it).
        A document whose design finds no cycle to remove is counted without dithered
        runs (as the document is written unless its undithered run finds one; then it
        adds them, beyond this count).

    Returns
    -------
    list of (str, int, int)
        ``(what, runs, steps of each run)``.
    """
    # lazy: the simulator's step rules only when a build is estimated
    from toolkit.simulation import steps
    from toolkit.simulation.simulator import n_steps_for
    from toolkit.studies.uncertainty import RATE_RANGE

    m, quick = ctx.model, ctx.opts.quick
    undithered = n_steps_for(ctx.duration, ctx.dt)
    runs = [("undithered", 1, undithered),
            ("settled limit cycle", 1, n_steps_for(SETTLED_DURATION, ctx.dt))]
    # the design's verdict, not the document's (which runs the undithered axis first
    # when the analysis finds no cycle): estimated before any run
    if not (ctx.feasible and ctx.design.needed is not False):
        return [*runs, ("error budget", BUDGET_RUNS, undithered)]
    d = ctx.chosen_dither
    on = n_steps_for(ctx.duration, ctx.dither_dt(d))
    slowest = steps.resolving_step(plant_of(m), m.friction,
                                   inputs={"rate": min(RATE_RANGE[0], ctx.rate), "dither": d})[0]
    n_cases = 8 if quick else 48  # as Context.robustness
    return [*runs,
            ("chosen dither, and at 1 ms", 1, on), ("chosen dither at 1 ms", 1, undithered),
            ("paper's dither", 1, n_steps_for(ctx.duration, ctx.dither_dt(ctx.run_paper_dither))),
            ("error budget", BUDGET_RUNS, on),
            ("validation sweep", 8 if quick else 18, on),
            ("other friction laws", LAW_RUNS, on),
            ("robustness", 2 * n_cases, n_steps_for(ctx.duration, slowest))]


def served_runs(ctx) -> set[str]:
    """The kinds of :func:`document_runs` whose results the cache of an earlier build
    holds for this document (the runs, the validation sweep, the robustness study).

    Parameters
    ----------
    ctx : reports.context.Context
        The build's context (its model built, its design made).

    Returns
    -------
    set of str
        The ``what`` of each kind served (none without the cache, ``--no-cache``).
    """
    cache = ctx.cache
    if not cache.enabled:
        return set()
    wanted = {"undithered": ("track", ctx.track_key(None, ctx.dt))}
    if ctx.feasible and ctx.design.needed is not False:
        d, paper = ctx.chosen_dither, ctx.run_paper_dither
        wanted.update({
            "chosen dither, and at 1 ms": ("track", ctx.track_key(d, ctx.dither_dt(d))),
            "chosen dither at 1 ms": ("track", ctx.track_key(d, ctx.dt)),
            "paper's dither": ("track", ctx.track_key(paper, ctx.dither_dt(paper))),
            "validation sweep": ("validation", ctx.validation_key()[1]),
            "robustness": ("robustness", ctx.robustness_key()[2])})
        from reports.friction_model import law_key  # lazy: the sections' modules

        wanted["other friction laws"] = ("friction_model", law_key(ctx)[1])
    try:  # the budget's key reads the undithered run's verdict when the design needs none
        wanted["error budget"] = ("error_budget", ctx.error_budget_key()[3])
    except Exception:  # noqa: S110 - counted as not served
        pass
    return {what for what, (name, parts) in wanted.items() if cache.holds(name, parts)}


def _served_sets(runs, served) -> tuple[list, bool]:
    """The runs not served, and whether every run the cache can hold is served."""
    left = [r for r in runs if r[0] not in served]
    return left, bool(served) and all(w in served for w, _, _ in runs
                                      if w != "settled limit cycle")


def document_time(n: int, runs, *, probe: float | None = None, served=()) -> float:
    """The estimated wall time, s, of a document of a model of ``n`` states.

    Parameters
    ----------
    n : int
        States of the model.
    runs : list of (str, int, int)
        Its runs (:func:`document_runs`).
    probe : float, optional
        :func:`toolkit.models.size.probe_seconds` measured already, s (default: now).
    served : collection of str
        The kinds of runs the cache serves (:func:`served_runs`): not counted; when every
        kind the cache holds is served, the fixed part is :data:`WARM_BUILD_COST` and the
        analyses (cached with them) are not counted either.

    Returns
    -------
    float
        The estimate, s.
    """
    p = probe_seconds() if probe is None else probe
    runs, warm = _served_sets(runs, served)
    if warm:
        per_step = STEP_COST[0] + STEP_COST[1] * (n / PROBE_STATES) ** 2
        return p * (WARM_BUILD_COST + sum(c * e for _, c, e in runs) * per_step)
    x = n / PROBE_STATES
    analyses = sum(k * (a * x * x + b * x ** 3) for k, (a, b, _) in
                   ((2, COMMAND_COST["select"]), (1, COMMAND_COST["limit-cycle"])))
    per_step = STEP_COST[0] + STEP_COST[1] * x * x
    steps = sum(count * each for _, count, each in runs)
    return p * (BUILD_COST + analyses + steps * per_step)


def check_document_time(ctx, *, max_time: float | None) -> tuple[float, str]:
    """Refuse a document whose estimated wall time exceeds ``max_time`` (default
    :data:`DOCUMENT_MAX_TIME`), before its first run.

    Parameters
    ----------
    ctx : reports.context.Context
        The build's context (its model built, its design made).
    max_time : float or None
        The bound the user gave, s (``--max-time``; None: the default bound).

    Returns
    -------
    estimate : float
        The estimate, s.
    line : str
        It as the build prints it, with its unit and what it counts.

    Raises
    ------
    toolkit.errors.ResourceLimitError
        Over the bound; ``.parameter`` is ``"max_time"`` when the user gave the bound,
        else ``"config"`` (a model that size).
    """
    runs = document_runs(ctx)
    served = served_runs(ctx)
    n = plant_of(ctx.model).n
    estimate = document_time(n, runs, served=served)
    count = sum(c for _, c, _ in runs)
    steps = sum(c * s for _, c, s in runs)
    what = (f"the design document of a model of {n} states ({count} runs, {steps:.3g} "
            f"simulator steps, and its analyses)")
    given = max_time is not None
    bound = max_time if given else DOCUMENT_MAX_TIME
    if estimate > bound:
        limit = (f"--max-time {format_seconds(bound)}" if given else
                 f"the default bound of {format_seconds(bound)} (--max-time)")
        raise ResourceLimitError(
            "max_time" if given else "config",
            f"{what} would take about {format_seconds(estimate)} here (estimated now), more "
            f"than {limit}; give fewer structural modes, build a --quick draft, or give a "
            f"larger --max-time to build it anyway")
    if served:
        cached = sum(c for w, c, _ in runs if w in served)
        return estimate, (f"estimated here now: about {format_seconds(estimate)} for {what}; "
                          f"the cache of an earlier build serves {cached} of the {count} runs")
    return estimate, (f"estimated here now: at most about {format_seconds(estimate)} for "
                      f"{what}; results cached by an earlier build take less")
