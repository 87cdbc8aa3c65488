"""Machine instructions per closed-loop tick, counted by valgrind's callgrind (``pycoop bench``).

Time on a shared machine is noisy; an instruction count is not. A child Python runs
``pycoop.simulate(scenario, duration=D)`` under ``valgrind --tool=callgrind`` collecting only inside
the three calls of a tick (``pycoop_controller_step_measured``: the controller step that
``pycoop_controller_step`` also runs, ``pycoop_plant_measure``, ``pycoop_plant_advance_from``: every
kernel and libm call inside them; not the loop's trace writes);
the total over ``D × rate`` ticks is the figure. A spatial model compiled with ``-march=native``
may use instructions valgrind cannot run (AVX-512): run it with ``PYCOOP_NATIVE=0`` in a separate
``PYCOOP_CACHE``. This machine's VM exposes no hardware counters (``perf stat``
says "not supported"), so this is the count we can report; it needs valgrind installed and skips
otherwise.
"""
import os
import re
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

from ..scenario import load_scenario

__all__ = ["instructions_per_tick", "available", "TICK_FUNCTIONS"]

#: The runtime's calls that make up one closed-loop tick of ``pycoop_simulate``.
TICK_FUNCTIONS = ("pycoop_controller_step_measured", "pycoop_plant_measure", "pycoop_plant_advance_from")

_TOTALS = re.compile(r"^(?:summary|totals):\s*(\d+)", re.M)


def available():
    """None if valgrind can count, else why not (a sentence)."""
    return None if shutil.which("valgrind") else "valgrind is not installed (apt install valgrind)"


def instructions_per_tick(scenario="seed", duration=1.0, timeout=600):
    """Instructions per tick of ``pycoop.simulate(scenario)`` over ``duration`` simulated seconds.

    Returns
    -------
    dict
        ``scenario``, ``ticks``, ``instructions_per_tick`` (float), ``tool`` ("callgrind").

    Raises
    ------
    RuntimeError
        where valgrind is missing or the child run fails (its stderr's tail in the message).
    """
    why = available()
    if why:
        raise RuntimeError(f"instructions_per_tick: {why}")
    if not (isinstance(duration, (int, float)) and 0 < duration <= 60):
        raise ValueError(f"duration: expected seconds in (0, 60], got {duration!r}")
    rate = load_scenario(scenario).sections["control"]["rate"]
    ticks = int(round(duration * rate))
    code = ("import sys, pycoop; pycoop.simulate(sys.argv[1], duration=float(sys.argv[2]))")
    with tempfile.TemporaryDirectory() as tmp:
        out = Path(tmp) / "callgrind.out"
        cmd = ["valgrind", "--tool=callgrind", *(f"--toggle-collect={name}" for name in TICK_FUNCTIONS),
               f"--callgrind-out-file={out}", sys.executable, "-c", code, str(scenario), repr(float(duration))]
        run = subprocess.run(cmd, capture_output=True, text=True, timeout=timeout,
                             env=dict(os.environ, OPENBLAS_NUM_THREADS="1"))
        if run.returncode != 0 or not out.exists():
            raise RuntimeError(f"instructions_per_tick: the callgrind run failed ({run.returncode}): "
                               f"{run.stderr.strip()[-400:]}")
        match = _TOTALS.search(out.read_text(errors="replace"))
    if not match:
        raise RuntimeError("instructions_per_tick: no totals in callgrind's output")
    return {"scenario": str(scenario), "ticks": ticks, "instructions_per_tick": int(match.group(1)) / ticks,
            "tool": "callgrind"}
