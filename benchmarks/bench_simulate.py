"""Speed of the reference simulator on a GBT-sized plant (15 states), 40 s at dt = 1 ms.

The plant is built here (the benchmark must not depend on the telescope model): a
motor, a gearbox spring, the wheel (where the friction acts and the law reads the
rate), a truck spring, the structure's rigid body and three flexible modes (2, 3.5 and
6 Hz), a PI rate loop on the motor tachometer and a PI position loop on the structure
angle with rate feed-forward: 15 states, exogenous inputs ``rate`` and ``dither`` (30 Hz
sine, 1 s ramp), six outputs. At the benchmark rate the wheel sticks and slips (about
90 % of the steps stuck without dither, 80 % with it: the drive filters a dither at the
rate command), so both branches of the law are exercised. If ``toolkit.models.telescope.gbt``
is importable, its plant is timed too.

Figures, all measured in the same run:

- ``median_ms``: median wall time of a warm ``simulate()`` call (validation, exact
  discretisation, input sampling, compiled loop, result arrays), 40 s at 1 ms.
- ``kernel_ms`` and ``linear_ms``: the compiled loop alone, and a compiled linear
  simulation of the same plant with the same arithmetic but no friction branch (the
  practical floor); ``kernel_vs_linear`` is their ratio. ``linear_call_ms`` is the
  linear loop with the same pipeline around it as ``simulate()`` (input sampling, output
  arrays), and ``vs_linear`` = median_ms / linear_call_ms.
- ``python_control_s_per_40s``: ``control.nlsys`` with the same law (continuous
  Karnopp: ``-Tc sgn v`` outside the band, the stick torque clipped to Ts inside) and
  ``control.input_output_response`` with ``solve_ivp_kwargs={"max_step": dt}``, timed on
  2 s and scaled by 20 (it is linear in the span at a fixed max_step); ``speedup_vs_python
  _control`` = that / median.
- ``median_cpu_ms``, ``kernel_cpu_ms``, ``linear_cpu_ms``: CPU time of the same calls
  (single-threaded, so the compute cost whatever else runs on the machine); the load
  average at the start and the end is recorded beside them, since the wall-time
  figures, the batch speed-up most of all, need two idle cores.
- ``batch_per_set_ms`` vs ``sequential_per_set_ms``: 64 parameter sets (8 dither
  amplitudes x 8 friction levels) by ``simulate_batch(..., workers=2)`` against 64
  ``simulate()`` calls whose 64 results are kept, as the batch keeps them (so both pay
  for 64 sets of fresh output memory); ``batch_speedup`` is their ratio, the median
  over five interleaved rounds of the ratio within each round (target >= 1.6; the
  rounds' extremes are recorded beside it). Both sides pay the same per-set work: the
  check that the given step resolves each set's dither (the averaged system, a
  sizeable part of a short set's time), its validation and the compiled loop; the
  batch runs the check on its threads, beside the loops. The summary mode (window
  statistics only) is timed as well.
- ``window_4e7_peak_rss_mb``: peak resident memory (``VmHWM``) of a fresh process
  that runs 4e7 steps (4000 s at 0.1 ms, rate and dither generated inside the loop) of
  the same plant with ``record="window"``; the plant reaches it as checked matrices
  (``toolkit.linear.plant.PlantMatrices``, pickled), so the process imports the simulator and
  numba but not python-control (``window_heavy_imports`` counts the modules of
  python-control, matplotlib, sympy, scipy.signal, scipy.stats and scipy.optimize it
  imported: target 0). ``window_base_peak_rss_mb`` is the same process running 4e4
  steps; ``window_4e7_added_mb``, their difference, is what the long run itself costs
  (the target: < 200 MB). The absolute peak is recorded beside its floor, measured the
  same way: ``window_floor_peak_rss_mb``, a process that imports numpy and the
  compiled loops and loads one of them from numba's cache (the interpreter with numpy
  alone: ``window_numpy_peak_rss_mb``; numba itself imports ``scipy.linalg`` for its
  LAPACK bindings when it loads a compiled loop, so the floor includes it). The rest of
  the absolute peak, ``window_above_floor_mb``, is the toolkit's own modules and what
  the check that the step resolves the dither imports (the averaged system, and
  ``scipy.special`` for the generated friction formulas). The absolute peak
  ``window_4e7_peak_rss_mb`` has the target < 200 MB with the compiled loops in the
  numba cache (``make bench`` runs after the kernels are cached): most of it is the
  floor (numba maps its LLVM library, about 100 MB resident); a process that has to
  compile the loops first needs more, the compiler's working memory.
  ``trace_4e7_mb`` is what the stored trace would need
  (:func:`toolkit.simulation.simulator.run_memory`), for scale.
- ``events_vs_boundary_kernel``: the compiled loop that locates the stick, slip and
  reversal events inside their steps (:func:`toolkit.simulation.kernel_events.run_events`,
  the default) over the loop that takes them at the step boundaries
  (:func:`toolkit.simulation.kernel.run_case`, ``events=False``), CPU time, the median
  over nine interleaved rounds of the ratio within each round: as
  ``events_vs_boundary_kernel_gbt`` on the built-in model (16 states, 40 s at 0.1 ms,
  0.3 mdeg/s with a 0.283 deg/s, 30.7 Hz dither: a reversal at every half period;
  target <= 1.5), and on the benchmark plant (40 s at 1 ms, the stick-slip above, 83 %
  of the steps stuck, each of them paying the breakaway test; recorded, no target).
  ``events_stuck_fraction`` is the stuck fraction of the located run.
"""

from __future__ import annotations

import math
import os
import statistics
import time

import numpy as np

TARGETS = {
    "speedup_vs_python_control": (">=", 500.0),
    "vs_linear": ("<=", 1.5),
    "kernel_vs_linear": ("<=", 1.5),
    "batch_speedup": (">=", 1.6),
    "window_4e7_added_mb": ("<", 200.0),
    "window_4e7_peak_rss_mb": ("<", 200.0),
    "window_heavy_imports": ("<=", 0),
    "servo_on_vs_off": ("<=", 1.5),
    "events_vs_boundary_kernel_gbt": ("<=", 1.5),
}

#: modules a window-mode run has no need of (python-control, plotting, symbolic algebra,
#: the heavier parts of scipy)
_HEAVY = ("control", "matplotlib", "sympy", "scipy.signal", "scipy.stats", "scipy.optimize")

#: the window-mode run measured in a fresh process (argv: plant pickle, steps); prints JSON
_RSS_SCRIPT = """
import json, pickle, resource, sys, time, warnings
from toolkit.friction.dither import Dither
from toolkit.friction.karnopp import Karnopp
from toolkit.simulation.simulator import simulate
with open(sys.argv[1], "rb") as fh:
    plant = pickle.load(fh)
n, dt = int(sys.argv[2]), 1e-4
warnings.simplefilter("ignore")
t0 = time.perf_counter()
s = simulate(plant, Karnopp(Tc=2.0, Ts=2.5, vc=1e-6), n * dt, dt=dt, record="window",
             inputs={"rate": 1e-3, "dither": Dither(0.3, 30.0, ramp=1.0)},
             window=(0.9 * n * dt, None))
with open("/proc/self/status") as fh:  # VmHWM: this process's own peak (ru_maxrss
    hwm = [ln for ln in fh if ln.startswith("VmHWM:")]  # keeps the parent's at exec)
peak = int(hwm[0].split()[1]) if hwm else resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
heavy = [m for m in sys.modules if m.startswith(tuple(sys.argv[3].split(",")))]
print(json.dumps({"wall_s": time.perf_counter() - t0, "stuck_fraction": s.stuck_fraction,
                  "peak_rss_mb": peak / 1024, "heavy": heavy}))
"""

#: the floor of that process: numpy and the compiled loops, one of them loaded from
#: numba's cache (argv[1]: "numpy" stops after importing numpy); prints JSON
_FLOOR_SCRIPT = """
import json, sys
import numpy as np
if sys.argv[1] != "numpy":
    from toolkit.simulation import kernel as _kernel
    out = np.empty((1, 1))
    _kernel.input_table(np.ones(1, dtype=np.int64), np.zeros((1, _kernel.NPAR)),
                        np.zeros((0, 1)), np.zeros((0, 1)), 1e-3, 0, out)
with open("/proc/self/status") as fh:
    hwm = [ln for ln in fh if ln.startswith("VmHWM:")]
print(json.dumps({"peak_rss_mb": int(hwm[0].split()[1]) / 1024}))
"""


def _fresh_process(script: str, *args: str) -> dict:
    """The JSON that ``script`` prints last, run in a new Python process."""
    import json
    import subprocess
    import sys
    from pathlib import Path

    out = subprocess.run([sys.executable, "-c", script, *args], check=True,
                         capture_output=True, text=True,
                         cwd=Path(__file__).resolve().parents[1])
    return json.loads(out.stdout.strip().splitlines()[-1])


def _window_rss(plant, steps: int) -> dict:
    """Peak RSS (MB), wall time and heavy imports of a window-mode run of ``steps``
    steps of ``plant`` in a new Python process."""
    import pickle
    import tempfile
    from pathlib import Path

    from toolkit.linear.plant import check_plant

    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "plant.pkl"
        path.write_bytes(pickle.dumps(check_plant(plant)))
        return _fresh_process(_RSS_SCRIPT, str(path), str(steps), ",".join(_HEAVY))


DT = 1e-3
DURATION = 40.0
BATCH_ROUNDS = 5  #: interleaved rounds of the batch comparison


def bench_plant(kv=40.0, kiv=200.0, kp=0.7, kip=0.1):
    """15-state closed loop: drive, wheel with friction, structure with 3 modes, PI loops.

    Normalised units (inertias in kg m^2 of order 1, wheel coordinates): this is a test
    load of the right size and stiffness spread, not a model of a telescope.
    """
    import control as ct

    Jm, Jw, Jb = 1.0, 0.5, 20.0
    km = 0.4 * Jm * (2 * math.pi * 8) ** 2
    kt = Jw * (2 * math.pi * 12) ** 2
    cm, ctr = 0.02 * 2 * math.sqrt(km * Jm), 0.05 * 2 * math.sqrt(kt * Jw)
    modes = [(2.0, 2.0), (1.0, 3.5), (0.5, 6.0)]  # (modal mass, Hz)
    names = (["th_m", "w_m", "th_w", "w_w", "th_b", "w_b"]
             + [f"{s}{i}" for i in range(3) for s in ("q", "dq")] + ["int_w", "int_p", "th_ref"])
    n = len(names)
    ix = {s: i for i, s in enumerate(names)}
    A = np.zeros((n, n))
    B = np.zeros((n, 3))  # friction, rate, dither

    def add(row, col, val):
        A[ix[row], ix[col]] += val

    for a, b in (("th_m", "w_m"), ("th_w", "w_w"), ("th_b", "w_b")):
        add(a, b, 1.0)
    for pos, vel, k, c, pairs in (("th_m", "th_w", km, cm, (("w_m", Jm, 1), ("w_w", Jw, -1))),
                                  ("th_w", "th_b", kt, ctr, (("w_w", Jw, 1), ("w_b", Jb, -1)))):
        va, vb = "w" + pos[2:], "w" + vel[2:]
        for v, J, s in pairs:
            add(v, pos, -s * k / J)
            add(v, vel, s * k / J)
            add(v, va, -s * c / J)
            add(v, vb, s * c / J)
    for i, (mi, f) in enumerate(modes):
        k = mi * (2 * math.pi * f) ** 2
        c = 0.02 * 2 * math.sqrt(k * mi)
        add(f"q{i}", f"dq{i}", 1.0)
        add(f"dq{i}", f"q{i}", -k / mi)
        add(f"dq{i}", f"dq{i}", -c / mi)
        add("w_b", f"q{i}", k / Jb)
        add("w_b", f"dq{i}", c / Jb)
    B[ix["w_w"], 0] = 1 / Jw
    wref_x = np.zeros(n)
    wref_x[ix["th_ref"]] = kp
    wref_x[ix["th_b"]] = -kp
    wref_x[ix["int_p"]] = kip
    wref_u = np.array([0.0, 1.0, 1.0])
    add("int_p", "th_ref", 1.0)
    add("int_p", "th_b", -1.0)
    B[ix["th_ref"], 1] = 1.0
    A[ix["int_w"]] += wref_x
    add("int_w", "w_m", -1.0)
    B[ix["int_w"]] += wref_u
    tq_x = kv * wref_x
    tq_x[ix["w_m"]] -= kv
    tq_x[ix["int_w"]] += kiv
    A[ix["w_m"]] += tq_x / Jm
    B[ix["w_m"]] += kv * wref_u / Jm
    C = np.zeros((6, n))
    D = np.zeros((6, 3))
    C[0, ix["w_w"]] = 1.0
    C[1, ix["th_ref"]], C[1, ix["th_b"]] = 1.0, -1.0
    for i in range(3):
        C[2, ix[f"q{i}"]] = 0.3 * (i + 1)
        C[3, ix[f"q{i}"]] = 0.1
    C[2] += 0.5 * C[1]
    C[4], D[4] = tq_x, kv * wref_u
    C[5, ix["th_w"]] = 1.0
    return ct.ss(A, B, C, D, inputs=["friction", "rate", "dither"],
                 outputs=["velocity", "encoder_error", "cross_elevation_error",
                          "elevation_error", "motor_torque", "pinion_angle"],
                 states=names, name="bench15")


def _median_time(fn, repeats, cpu=None):
    """Median wall time of ``fn()``; with a list ``cpu``, its CPU times are appended."""
    times = []
    for _ in range(repeats):
        c0 = time.process_time()
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
        if cpu is not None:
            cpu.append(time.process_time() - c0)
    return statistics.median(times)


def _python_control_seconds(plant, law, inputs, span):
    """Wall time of control.input_output_response on the same loop over ``span`` s."""
    import control as ct

    A, B, C, D = (np.asarray(M, dtype=float) for M in (plant.A, plant.B, plant.C, plant.D))
    jf = plant.input_labels.index("friction")
    iv = plant.output_labels.index("velocity")
    exo = [k for k in range(B.shape[1]) if k != jf]
    Bf, Be, cv, dv = B[:, jf], B[:, exo], C[iv], D[iv, exo]
    g = cv @ Bf
    Tc, Ts, vc = law.Tc, law.Ts, law.vc

    def torque(x, u):
        v = cv @ x + dv @ u
        if abs(v) > vc:
            return -Tc * math.copysign(1.0, v)
        Td = (cv @ (A @ x + Be @ u)) / g  # torque the friction must balance: dv/dt = 0
        return -min(abs(Td), Ts) * math.copysign(1.0, Td)

    def upd(t, x, u, params):
        return A @ x + Be @ u + Bf * torque(x, u)

    def out(t, x, u, params):
        return C @ x + D[:, exo] @ u + D[:, jf] * torque(x, u)

    sys = ct.nlsys(upd, out, inputs=[plant.input_labels[k] for k in exo],
                   outputs=list(plant.output_labels), states=plant.nstates, name="nl")
    t = np.arange(0.0, span, DT)
    U = np.vstack([np.broadcast_to(np.asarray(inputs[plant.input_labels[k]](t)
                                              if callable(inputs[plant.input_labels[k]])
                                              else inputs[plant.input_labels[k]], float),
                                   t.shape) for k in exo])
    t0 = time.perf_counter()
    resp = ct.input_output_response(sys, t, U, np.zeros(plant.nstates),
                                    solve_ivp_kwargs={"max_step": DT})
    elapsed = time.perf_counter() - t0
    if not resp.success:
        raise RuntimeError(f"python-control run failed: {resp.message}")
    return elapsed


def run() -> dict:
    """The figures above. The dithered runs use the 1 ms step on purpose (the step of
    the speed figures); the check that a step resolves the dither still runs in each
    call and is timed, only its warning is not shown."""
    import warnings

    from toolkit.simulation.steps import StepWarning

    with warnings.catch_warnings():
        warnings.simplefilter("ignore", StepWarning)
        return _run()


def _run() -> dict:
    from toolkit.friction.dither import Dither
    from toolkit.friction.karnopp import Karnopp
    from toolkit.simulation import kernel as _kernel
    from toolkit.simulation.simulator import discretize, input_program, simulate, simulate_batch

    plant = bench_plant()
    rate = 1e-3  # rad/s at the wheel: stick-slip (about 90 % stuck) for this law
    law = Karnopp(Tc=2.0, Ts=2.5, vc=1e-6)
    dither = Dither(0.3, 30.0, ramp=1.0)
    inputs = {"rate": rate, "dither": dither}
    figures: dict = {"plant_states": plant.nstates, "steps": int(DURATION / DT),
                     "load_average_1min_at_start": round(os.getloadavg()[0], 2)}

    t0 = time.perf_counter()
    r = simulate(plant, law, DURATION, dt=DT, inputs=inputs)
    figures["first_call_s"] = round(time.perf_counter() - t0, 3)
    plain = simulate(plant, law, DURATION, dt=DT, inputs={"rate": rate})
    figures["stuck_fraction_no_dither"] = round(plain.stuck_fraction(35, 40), 4)
    figures["stuck_fraction_dither"] = round(r.stuck_fraction(35, 40), 4)

    dp = discretize(plant, DT)
    n = int(DURATION / DT)
    pr = input_program(dp, inputs, n)
    MT, NT, bdf, dv, dyf, iv = dp.kernel_arrays
    x0 = np.zeros(plant.nstates)
    p, m = dyf.shape[0], NT.shape[0]
    bufs = dict(Y=np.empty((p, n)), V=np.empty(n), T=np.empty(n), TD=np.empty(n),
                S=np.empty(n, dtype=np.bool_), X=np.empty((1, x0.size)), UO=np.empty((m, n)))
    params = np.array([law.Tc, law.Ts, law.vc, law.Tc, dp.g, 0.0])
    stats, info = np.empty((p + 2, 2)), np.zeros(_kernel.NINFO, dtype=np.int64)

    def kern():
        _kernel.run_case(MT, NT, bdf, dv, dyf, iv, pr.kinds, pr.par, pr.U, pr.G, pr.dt, n, x0,
                         params, 1e30, bufs["Y"], bufs["V"], bufs["T"], bufs["TD"], bufs["S"],
                         bufs["X"], bufs["UO"], 1, 1, 0, 0, stats, info)

    Ylin = np.empty((p, n))

    def lin():
        _kernel.run_linear(MT, NT, pr.kinds, pr.par, pr.U, pr.G, pr.dt, n, x0, Ylin)

    def lin_call():  # the same pipeline as simulate() without the law: inputs, loop, arrays
        pl = input_program(discretize(plant, DT), inputs, n)
        _kernel.run_linear(MT, NT, pl.kinds, pl.par, pl.U, pl.G, pl.dt, n, x0,
                           np.empty((p, n)))

    def call():
        simulate(plant, law, DURATION, dt=DT, inputs=inputs)

    kern()
    lin()
    lin_call()
    samples = {f: [] for f in ("kern", "lin", "lin_call", "call")}
    cpu = {f: [] for f in samples}
    fns = {"kern": kern, "lin": lin, "lin_call": lin_call, "call": call}
    for _ in range(9):  # interleaved, so that load on the machine hits all alike
        for name, fn in fns.items():
            samples[name].append(_median_time(fn, 3, cpu[name]))
    med = statistics.median(samples["call"])
    figures["median_ms"] = round(med * 1e3, 3)
    figures["kernel_ms"] = round(statistics.median(samples["kern"]) * 1e3, 3)
    figures["linear_ms"] = round(statistics.median(samples["lin"]) * 1e3, 3)
    figures["linear_call_ms"] = round(statistics.median(samples["lin_call"]) * 1e3, 3)
    figures["kernel_vs_linear"] = round(figures["kernel_ms"] / figures["linear_ms"], 3)
    figures["vs_linear"] = round(figures["median_ms"] / figures["linear_call_ms"], 3)
    # CPU time of the same single-threaded calls: what the run costs, whatever the load
    for name, key in (("call", "median_cpu_ms"), ("kern", "kernel_cpu_ms"),
                      ("lin", "linear_cpu_ms")):
        figures[key] = round(statistics.median(cpu[name]) * 1e3, 3)

    span = 2.0
    pc = _python_control_seconds(plant, law, inputs, span)
    figures["python_control_span_s"] = span
    figures["python_control_s_per_40s"] = round(pc * DURATION / span, 3)
    figures["speedup_vs_python_control"] = round(pc * DURATION / span / med, 1)

    amps = np.linspace(0.0, 0.3, 8)
    laws = [Karnopp(Tc=Tc, Ts=1.25 * Tc, vc=1e-6) for Tc in np.linspace(0.5, 4.0, 8)]
    cases = [{"friction": lw, "inputs": {"rate": rate, "dither": Dither(a, 30.0, ramp=1.0)}}
             for a in amps for lw in laws]
    simulate_batch(plant, cases[:2], DURATION, dt=DT, workers=2)

    def seq():  # keeps the 64 results, as the batch does, until the timing ends
        return [simulate(plant, c["friction"], DURATION, dt=DT, inputs=c["inputs"])
                for c in cases]

    def bat():
        simulate_batch(plant, cases, DURATION, dt=DT, workers=2)

    def summ():
        simulate_batch(plant, cases, DURATION, dt=DT, workers=2, summary=(35.0, 40.0))

    runs = {"seq": [], "bat": [], "sum": []}
    for _ in range(BATCH_ROUNDS):  # interleaved, so that load on the machine hits all alike
        for name, fn in (("seq", seq), ("bat", bat), ("sum", summ)):
            runs[name].append(_median_time(fn, 1))
    t_seq, t_bat, t_sum = (statistics.median(runs[k]) for k in ("seq", "bat", "sum"))
    figures["sequential_per_set_ms"] = round(t_seq / len(cases) * 1e3, 3)
    figures["batch_per_set_ms"] = round(t_bat / len(cases) * 1e3, 3)
    figures["batch_summary_per_set_ms"] = round(t_sum / len(cases) * 1e3, 3)
    # the ratio within each round (its runs seconds apart), the median over the rounds
    for key, name in (("batch_speedup", "bat"), ("batch_summary_speedup", "sum")):
        ratios = [a / b for a, b in zip(runs["seq"], runs[name], strict=True)]
        figures[key] = round(statistics.median(ratios), 3)
        figures[f"{key}_rounds_min"] = round(min(ratios), 3)
        figures[f"{key}_rounds_max"] = round(max(ratios), 3)

    try:
        from toolkit.models.telescope import gbt

        model = gbt()
    except Exception as exc:  # the model is optional here; say why it was not timed
        figures["gbt_median_ms"] = f"toolkit.models.telescope.gbt not available: {exc!r:.80}"
    else:
        g_in = {"rate": 0.3e-3 * math.pi / 180}
        simulate(model.plant, model.friction, DURATION, dt=DT, inputs=g_in)
        figures["gbt_states"] = model.plant.nstates
        figures["gbt_median_ms"] = round(_median_time(
            lambda: simulate(model.plant, model.friction, DURATION, dt=DT, inputs=g_in),
            11) * 1e3, 3)

    from toolkit.simulation.simulator import run_memory

    base, big = _window_rss(plant, 40_000), _window_rss(plant, 40_000_000)
    figures["window_base_peak_rss_mb"] = round(base["peak_rss_mb"], 1)
    figures["window_4e7_peak_rss_mb"] = round(big["peak_rss_mb"], 1)
    figures["window_4e7_added_mb"] = round(big["peak_rss_mb"] - base["peak_rss_mb"], 1)
    floor, bare = _fresh_process(_FLOOR_SCRIPT, "loops"), _fresh_process(_FLOOR_SCRIPT, "numpy")
    figures["window_numpy_peak_rss_mb"] = round(bare["peak_rss_mb"], 1)
    figures["window_floor_peak_rss_mb"] = round(floor["peak_rss_mb"], 1)
    figures["window_above_floor_mb"] = round(big["peak_rss_mb"] - floor["peak_rss_mb"], 1)
    figures["window_heavy_imports"] = len(big["heavy"])
    if big["heavy"]:
        figures["window_heavy_modules"] = ", ".join(sorted(big["heavy"])[:8])
    figures["window_4e7_wall_s"] = round(big["wall_s"], 2)
    figures["window_4e7_stuck_fraction"] = round(big["stuck_fraction"], 4)
    figures["trace_4e7_mb"] = round(run_memory(discretize(plant, 1e-4), 40_000_000) / 2**20, 1)

    figures.update(events_figures(plant, law, inputs))
    figures.update(servo_figures())
    figures["load_average_1min_at_end"] = round(os.getloadavg()[0], 2)
    for k, v in figures.items():
        print(f"  {k}: {v}")
    return figures


def _kernel_pair(plant, law, inputs, dt, duration):
    """The two compiled Karnopp loops on one case, with their arguments bound: (boundary,
    located, the located run's stuck flags)."""
    from toolkit.simulation import kernel as _kernel
    from toolkit.simulation import kernel_events as _events
    from toolkit.simulation.simulator import discretize, input_program

    dp = discretize(plant, dt)
    n = int(round(duration / dt))
    pr = input_program(dp, inputs, n)
    MT, NT, bdf, dv, dyf, iv = dp.kernel_arrays
    x0 = np.zeros(dp.nstates)
    p, m = dyf.shape[0], NT.shape[0]
    b = dict(Y=np.empty((p, n)), V=np.empty(n), T=np.empty(n), TD=np.empty(n),
             S=np.empty(n, dtype=np.bool_), X=np.empty((1, x0.size)), UO=np.empty((m, n)))
    params = np.array([law.Tc, law.Ts, law.vc, law.Tc, dp.g, 0.0])
    stats, info = np.empty((p + 2, 2)), np.zeros(_kernel.NINFO, dtype=np.int64)
    ser = dp.substep
    common = (MT, NT, bdf, dv, dyf, iv, pr.kinds, pr.par, pr.U, pr.G, dt, n, x0, params,
              1e30, b["Y"], b["V"], b["T"], b["TD"], b["S"], b["X"], b["UO"], 1, 1, 0, 0,
              stats, info)

    def boundary():
        _kernel.run_case(*common)

    def located():
        _events.run_events(*common, ser.vx, ser.vu, ser.w, ser.g, ser.gd, ser.dvx, ser.dvu,
                           ser.dg)

    return boundary, located, b


def _ratio_rounds(a, b, rounds=9, repeats=3):
    """Median over interleaved rounds of the ratio of the CPU times of ``b`` and ``a``
    within each round, and the rounds' extremes."""
    ratios = []
    for _ in range(rounds):
        ca, cb = [], []
        _median_time(a, repeats, ca)
        _median_time(b, repeats, cb)
        ratios.append(statistics.median(cb) / statistics.median(ca))
    return statistics.median(ratios), min(ratios), max(ratios)


def events_figures(plant, law, inputs) -> dict:
    """The located events' loop against the boundary loop (module docstring).

    Parameters
    ----------
    plant : control.StateSpace
        The benchmark plant.
    law : Karnopp
        Its law.
    inputs : dict
        Its inputs.

    Returns
    -------
    dict
        The figures.
    """
    out = {}
    cases = [("", plant, law, inputs, DT)]
    try:
        from toolkit.core.units import DEG, MDEG
        from toolkit.friction.dither import Dither
        from toolkit.models.telescope import gbt

        model = gbt()
        cases.append(("_gbt", model.plant, model.friction,
                      {"rate": 0.3 * MDEG, "dither": Dither(0.283 * DEG, 30.7)}, 1e-4))
    except Exception as exc:  # the model is optional here; say why it was not timed
        out["events_vs_boundary_kernel_gbt"] = f"not measured: {exc!r:.80}"
    for tag, pl, lw, ins, dt in cases:
        boundary, located, arrays = _kernel_pair(pl, lw, ins, dt, DURATION)
        boundary()
        located()
        s = arrays["S"]
        out[f"events_stuck_fraction{tag}"] = round(float(s.mean()), 4)
        out[f"boundary_kernel_cpu_ms{tag}"] = round(_median_time(boundary, 3, []) * 1e3, 3)
        out[f"events_kernel_cpu_ms{tag}"] = round(_median_time(located, 3, []) * 1e3, 3)
        med, lo, hi = _ratio_rounds(boundary, located)
        out[f"events_vs_boundary_kernel{tag}"] = round(med, 3)
        out[f"events_vs_boundary_kernel{tag}_rounds_min"] = round(lo, 3)
        out[f"events_vs_boundary_kernel{tag}_rounds_max"] = round(hi, 3)
    return out


def servo_figures() -> dict:
    """The sampled servo's loop against the loop of today's continuous one, on the
    built-in model, 40 s at 0.1 ms with the paper's 30.7 Hz dither, and the error
    budget's linear prediction against simulation.

    - ``servo_off_kernel_cpu_ms``: the compiled loop that a run with every source off
      and the continuous controller calls today, with the arguments ``track`` gives it
      (captured: :func:`toolkit.simulation.kernel_events.run_events`, the events
      located inside the steps, the simulator's default);
    - ``servo_on_kernel_cpu_ms``: :func:`toolkit.simulation.kernel_servo.run_servo` with
      every source on: the controller sampled at 1 kHz with a sample of delay, a
      0.01 arcsec encoder, rate noise and wind, its events located as well;
      ``servo_on_vs_off`` their ratio (target <= 1.5), the median over nine interleaved
      rounds of the ratio of their CPU times within each round (the rounds' extremes
      beside it);
    - ``servo_boundary_vs_boundary``: the same two loops with the events taken at the
      step boundaries (``run_servo(..., located=False)`` over
      :func:`toolkit.simulation.kernel.run_case`): the servo's own cost without the
      event location's; ``servo_on_vs_boundary``: the located servo loop over the
      boundary loop (the comparison recorded before the simulator located its events);
    - ``budget_wind_rms_ratio``, ``budget_noise_rms_ratio``: simulated rms of the wind's
      and the rate noise's cross-elevation error over 1000 s of a sliding 34-m class
      axis (sampled at 100 Hz) over its linear prediction
      (:func:`toolkit.models.servo_predict.predicted_rms`; ideal: 1).

    Returns
    -------
    dict
        The figures (or a note saying why they were not measured).
    """
    try:
        from toolkit.core.units import ARCSEC, DEG, MDEG
        from toolkit.models import servo_predict
        from toolkit.models.telescope import gbt
        from toolkit.simulation import kernel_servo as ks
    except Exception as exc:  # the model is optional here; say why it was not timed
        return {"servo_on_vs_off": f"not measured: {exc!r:.80}"}
    from toolkit.friction.dither import Dither
    from toolkit.simulation import kernel as _kernel
    from toolkit.simulation import kernel_events as _events

    rate, dt, dur = 0.3 * MDEG, 1e-4, 40.0
    dither = Dither(0.283 * DEG, 30.7)
    off = gbt()
    on = gbt(controller="sampled", computation_delay=1e-3, encoder_resolution=0.01 * ARCSEC,
             rate_noise_density=1e-4 * DEG, wind_torque_rms=1e4)
    # each loop with its arguments as the simulator builds them (captured once)
    off_args = _captured(_events, "run_events",
                         lambda: off.track(rate, dither=dither, duration=dur, dt=dt))
    on_args = _captured(ks, "run_servo",
                        lambda: on.track(rate, dither=dither, duration=dur, dt=dt, seed=1))
    if off_args is None or on_args is None:
        return {"servo_on_vs_off": "not measured: the simulator called another loop"}
    boundary_args = off_args[:28]  # run_case takes run_events' arguments up to info
    on_boundary = (*on_args[:-1], False)
    loops = {"off": lambda: _events.run_events(*off_args),
             "on": lambda: ks.run_servo(*on_args),
             "boundary": lambda: _kernel.run_case(*boundary_args),
             "on_boundary": lambda: ks.run_servo(*on_boundary)}
    for fn in loops.values():
        fn()
    cpu = {name: [] for name in loops}
    for _ in range(9):  # interleaved, so that load on the machine hits all alike
        for name, fn in loops.items():
            c = []
            _median_time(fn, 3, c)
            cpu[name].append(statistics.median(c))
    # CPU time (single-threaded loops): the compute cost, whatever else runs

    def ratio(a, b):
        r = [x / y for x, y in zip(cpu[a], cpu[b], strict=True)]
        return round(statistics.median(r), 3), round(min(r), 3), round(max(r), 3)

    med, lo, hi = ratio("on", "off")
    figures = {"servo_off_kernel_cpu_ms": round(statistics.median(cpu["off"]) * 1e3, 3),
               "servo_on_kernel_cpu_ms": round(statistics.median(cpu["on"]) * 1e3, 3),
               "servo_on_vs_off": med, "servo_on_vs_off_rounds_min": lo,
               "servo_on_vs_off_rounds_max": hi,
               "servo_boundary_vs_boundary": ratio("on_boundary", "boundary")[0],
               "servo_on_vs_boundary": ratio("on", "boundary")[0]}
    figures.update(_budget_ratios(servo_predict))
    return figures


def _captured(module, name, run):
    """The arguments of the first call of ``module.name`` during ``run()`` (None when
    it was not called)."""
    real = getattr(module, name)
    seen = []

    def capture(*args):
        seen.append(args)
        return real(*args)

    setattr(module, name, capture)
    try:
        run()
    finally:
        setattr(module, name, real)
    return seen[0] if seen else None


def _budget_ratios(servo_predict) -> dict:
    """Simulated over predicted rms of the wind's and the noise's error (1000 s)."""
    from toolkit.core.units import DEG, MDEG
    from toolkit.models.telescope import gbt

    axis = dict(moving_mass=3.0e5, track_radius=7.6, gear_stiffness=2e7,
                controller="sampled", sample_rate=100.0)
    out = {}
    for key, source in (("budget_wind_rms_ratio", {"wind_torque_rms": 300.0,
                                                   "wind_corner_frequency": 0.5}),
                        ("budget_noise_rms_ratio", {"rate_noise_density": 0.05 * DEG,
                                                    "rate_noise_bandwidth": 50.0})):
        model = gbt(**axis, **source)
        kw = {"duration": 1000.0, "dt": 1e-3, "start": "steady"}
        run = model.track(0.9 * MDEG, seed=11, **kw)["cross_elevation_error"]
        base = gbt(**axis).track(0.9 * MDEG, **kw)["cross_elevation_error"]
        part = (run - base)[20_000:]
        pred = servo_predict.predicted_rms(model, dt=1e-3)
        src = next(iter(pred))
        out[key] = round(float(np.sqrt(np.mean(part**2))) / pred[src]["cross_elevation_error"],
                         4)
    return out
