"""The command line's answers that must come at once, as whole processes (interpreter
start included), measured in the same run as the interpreter's own start:

- ``import_argparse_s``: a fresh ``python -c "import argparse"``, the floor of any
  command line written in Python;
- ``help_s`` and ``sweep_help_s``: ``dither --help`` and ``dither sweep --help`` (the
  longest help, with its Monte Carlo defaults); ``help_over_target`` is ``help_s`` over
  ``1.2 x import_argparse_s + 0.05 s``, the bound the help must meet (it imports neither
  numpy nor the sweep: ``tests/cli/test_cli_start.py`` asserts that without timing);
- ``unit_bomb_s``: ``dither config check --config FILE`` on a file whose moving mass is
  ``"9**9**9 kg"``, refused (status 2) once the file is read, before the analyses'
  imports; ``unit_bomb_over_import_argparse`` the same as a ratio. Its target, under one
  second, is the one absolute bound of this module (the wall time a user waits for the
  refusal of bad input);
- ``unit_bomb_over_import_numpy``: that refusal against a fresh ``import numpy``, which
  it does not need (the axis files' reader imports numpy only for numpy's own values).

Each figure is the median of interleaved rounds, so that a drift of the machine's speed
affects all alike. The processes run with the bytecode of the toolkit's modules cached
in a temporary folder (``PYTHONPYCACHEPREFIX``; ``PYTHONDONTWRITEBYTECODE`` unset), as
an installed package's are, after one warm-up round; nothing is written in the package.
"""

from __future__ import annotations

import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

TARGETS = {"help_over_target": ("<", 1.0), "sweep_help_over_target": ("<", 1.0),
           "unit_bomb_s": ("<", 1.0)}  # the last: absolute, the wait for a refusal

ROUNDS = 9

_BOMB = 'base = "gbt"\n\n[parameters]\nmoving_mass = "9**9**9 kg"\n'


def _wall(cmd, env, status=0) -> float:
    t0 = time.perf_counter()
    res = subprocess.run(cmd, capture_output=True, env=env, timeout=120)
    wall = time.perf_counter() - t0
    if res.returncode != status:
        raise RuntimeError(f"{cmd}: exit {res.returncode}, expected {status}: "
                           f"{res.stderr.decode(errors='replace')[-300:]}")
    return wall


def run() -> dict:
    exe = Path(sys.executable)
    dither = str(exe.with_name("dither"))
    figures: dict = {"load_average_1min_at_start": round(os.getloadavg()[0], 2)}
    with tempfile.TemporaryDirectory() as tmp:
        bomb = Path(tmp) / "bomb.toml"
        bomb.write_text(_BOMB)
        env = {k: v for k, v in os.environ.items() if k != "PYTHONDONTWRITEBYTECODE"}
        env["PYTHONPYCACHEPREFIX"] = str(Path(tmp) / "pycache")
        cmds = {"import_argparse_s": ([sys.executable, "-c", "import argparse"], 0),
                "import_numpy_s": ([sys.executable, "-c", "import numpy"], 0),
                "help_s": ([dither, "--help"], 0),
                "sweep_help_s": ([dither, "sweep", "--help"], 0),
                "unit_bomb_s": ([dither, "config", "check", "--config", str(bomb)], 2)}
        for cmd, status in cmds.values():  # warm-up: the bytecode cached
            _wall(cmd, env, status)
        times: dict[str, list[float]] = {k: [] for k in cmds}
        for _ in range(ROUNDS):
            for key, (cmd, status) in cmds.items():
                times[key].append(_wall(cmd, env, status))
    for key, ts in times.items():
        figures[key] = statistics.median(ts)
    target = 1.2 * figures["import_argparse_s"] + 0.05
    figures["help_target_s"] = target
    figures["help_over_target"] = figures["help_s"] / target
    figures["sweep_help_over_target"] = figures["sweep_help_s"] / target
    figures["unit_bomb_over_import_argparse"] = (figures["unit_bomb_s"]
                                                 / figures["import_argparse_s"])
    figures["unit_bomb_over_import_numpy"] = figures["unit_bomb_s"] / figures["import_numpy_s"]
    figures["load_average_1min_at_end"] = round(os.getloadavg()[0], 2)
    print(f"python -c 'import argparse' {figures['import_argparse_s']:.3f} s; dither --help "
          f"{figures['help_s']:.3f} s, dither sweep --help {figures['sweep_help_s']:.3f} s "
          f"(bound 1.2 x + 0.05 s = {target:.3f} s: {figures['help_over_target']:.2f} and "
          f"{figures['sweep_help_over_target']:.2f} of it)")
    print(f"config check of a '9**9**9 kg' file refused in {figures['unit_bomb_s']:.3f} s "
          f"({figures['unit_bomb_over_import_argparse']:.2f} x import argparse, "
          f"{figures['unit_bomb_over_import_numpy']:.2f} x import numpy)")
    return figures
