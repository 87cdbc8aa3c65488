"""Randomised tests of every public entry point, CI-sized (the long runs: docs/faults.md, "Faults and
limits"; cbuild/fuzz/run.sh for libFuzzer).

* C: cbuild/fuzz/fuzz_pycoop.c built with its own driver (-DPYCOOP_FUZZ_STANDALONE) and
  ASan/UBSan where the compiler has them; its oracles (atomic refusals, finite and limited
  torques, finite plant outputs) abort on a violation.
* Python: seeded random hostile values (NaN, inf, 1e308, huge ints, strings, wrong lengths) into
  Controller.step, every Model method, Scenario.with_overrides and simulate; each call answers
  finitely or raises a documented error. $PYCOOP_FUZZ_EXAMPLES scales the number of examples
  (default 400 per test).
"""
import os
import re
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

import pycoop
from pycoop.controller import Controller, ControllerError
from pycoop.errors import NumericalOverflowError, ScenarioError, SingularConfigurationError

ROOT = Path(__file__).resolve().parents[1]
EXAMPLES = int(os.environ.get("PYCOOP_FUZZ_EXAMPLES", "400"))
DOCUMENTED = (ValueError, ControllerError, NumericalOverflowError)   # ScenarioError, Singular… are ValueErrors
CALLS = {"n": 0}
SPECIAL = np.array([np.nan, np.inf, -np.inf, 0.0, 1e300, -1e306, 1e-300, 5e-324, 1e308, 2.0 ** 31])


def hostile(rng, base):
    """``base`` (an array) with some entries kept, scaled, or replaced by raw or special values."""
    out = np.array(base, dtype=float)
    for i in range(out.size):
        k = rng.integers(8)
        if k == 0:
            out.flat[i] = SPECIAL[rng.integers(SPECIAL.size)]
        elif k == 1:
            out.flat[i] = rng.standard_normal() * 10.0 ** rng.integers(-3, 308)
        elif k == 2:
            out.flat[i] *= rng.uniform(-3, 3)
        elif k == 3:
            out.flat[i] += rng.normal(0, 2)
    return out


def _sources():
    return [ROOT / "cbuild" / "fuzz" / "fuzz_pycoop.c", *sorted((ROOT / "cbuild" / "src").glob("*.c")),
            ROOT / "generated" / "planar" / "pycoop_planar_kernels.c",
            ROOT / "generated" / "planar" / "pycoop_planar_model.c", ROOT / "cbuild" / "examples" / "params_file.c"]


def test_c_fuzz_target_ci_run(tmp_path):
    cc = shutil.which(os.environ.get("CC", "cc")) or shutil.which("clang")
    if cc is None:
        pytest.skip("no C compiler")
    from pycoop.params_file import write_params
    params = write_params("seed", tmp_path / "seed.params")
    exe = tmp_path / "fuzz_standalone"
    inc = [f"-I{ROOT / d}" for d in ("cbuild/include", "generated/planar", "cbuild/examples")]
    base = [cc, "-std=c99", "-O0", "-DPYCOOP_FUZZ_STANDALONE", *inc, *map(str, _sources()), "-o", str(exe), "-lm"]
    build = subprocess.run(base[:1] + ["-fsanitize=address,undefined", "-fno-sanitize-recover=all"] + base[1:],
                           capture_output=True, text=True)
    if build.returncode:   # no sanitizer runtime: the oracles still run
        build = subprocess.run(base, capture_output=True, text=True)
    assert build.returncode == 0, build.stderr[-3000:]
    run = subprocess.run([str(exe), str(params), "3000", "7"], capture_output=True, text=True, timeout=300)
    assert run.returncode == 0, run.stderr[-3000:]
    assert "failures 0" in run.stdout
    counts = dict(zip(run.stdout.split()[::2], run.stdout.split()[1::2]))
    assert int(counts["calls"]) > 10000       # about 5.6 calls per input
    assert "steps ok 0" not in run.stdout     # the valid path is reached, not only refusals


def test_c_spatial_fuzz_driver_ci_run(tmp_path, spatial_cache):
    """cbuild/fuzz/fuzz_spatial.c on the dual-ur5 model, ASan + UBSan where the compiler has them:
    100,000 runtime calls (about 20 s of CPU with the build) under its oracles (refusals change
    nothing; accepted steps finite and limited; a fuzzed controller equal to a fresh one until it
    accepts a hostile input, and back on its branch after; the plant's closure on its branch or
    refused). Every fault class is judged (none skipped: the joint-position checks and the half-turn
    refusal closed the classes q and r)."""
    cc = shutil.which(os.environ.get("CC", "cc")) or shutil.which("clang")
    if cc is None:
        pytest.skip("no C compiler")
    from pycoop.params_file import read_params, write_params
    params = write_params("dual-ur5", tmp_path / "dual-ur5.params")
    prefix = read_params(params)["model"][2]
    library = next(line.split(": ", 1)[1] for line in params.read_text().splitlines()
                   if line.startswith("# model library: "))
    models = Path(library).parent
    exe = tmp_path / "fuzz_spatial"
    inc = [f"-I{ROOT / 'cbuild/include'}", f"-I{ROOT / 'cbuild/examples'}", f"-I{models}"]
    sources = [ROOT / "cbuild" / "fuzz" / "fuzz_spatial.c", *sorted((ROOT / "cbuild" / "src").glob("*.c")),
               ROOT / "cbuild" / "examples" / "params_file.c", models / f"{prefix}model.c",
               models / f"{prefix}kernels.c"]       # -O0: the generated kernels compile in seconds
    base = [cc, "-std=c99", "-O0", f"-DPYCOOP_FUZZ_MODEL={prefix}model", *inc, *map(str, sources), "-o", str(exe),
            "-lm"]
    build = subprocess.run(base[:1] + ["-fsanitize=address,undefined", "-fno-sanitize-recover=all"] + base[1:],
                           capture_output=True, text=True)
    if build.returncode:   # no sanitizer runtime: the oracles still run
        build = subprocess.run(base, capture_output=True, text=True)
    assert build.returncode == 0, build.stderr[-3000:]
    run = subprocess.run([str(exe), str(params), "100000", "3", ""], capture_output=True, text=True, timeout=300)
    assert run.returncode == 0, run.stderr[-3000:]
    assert "failures 0" in run.stdout, run.stdout
    number = lambda label: int(re.search(label + r" (\d+)", run.stdout).group(1))
    assert number("calls") >= 100000
    # every part is reached: accepted and refused steps, judged recoveries, branch refusals, advances
    for label in ("steps ok", "steps ok \\d+, refused", "recovered", "branch", "advances ok", "params refused"):
        assert number(label) > 0, (label, run.stdout)


@pytest.fixture(scope="module")
def sample():
    r = pycoop.simulate("seed", duration=0.01)
    return r.q[0].copy(), np.concatenate([r.dq[0], np.zeros(3)]), r.f[0].copy()


def _answers_finitely(fn, *args):
    CALLS["n"] += 1
    try:
        out = fn(*args)
    except DOCUMENTED:
        return None
    parts = out.values() if isinstance(out, dict) else out if isinstance(out, tuple) else (out,)
    flat = np.concatenate([np.ravel(np.asarray(o, float)) for o in parts])
    assert np.all(np.isfinite(flat)), (fn, args)
    return out


def test_controller_step_answers_finitely_or_refuses_and_keeps_working(sample):
    rng = np.random.default_rng(14)
    c = Controller("seed")
    expected = Controller("seed").step(0.0, *sample)
    limit = np.array(c.limits["max_torque"])
    for _ in range(EXAMPLES):
        c.reset()
        q, dq, f = (hostile(rng, a) if rng.integers(2) else a for a in sample)
        t = float(hostile(rng, [rng.uniform(0, 20)])[0])
        tau = _answers_finitely(c.step, t, q, dq, f)
        if tau is not None:
            assert np.all(np.abs(tau) <= limit)
        if tau is None:       # refused: the controller is as before, so the next step is a first step
            np.testing.assert_array_equal(_answers_finitely(c.step, 0.0, *sample), expected)


def test_model_methods_answer_finitely_or_refuse(seed_model, sample):
    rng = np.random.default_rng(12)
    q0, dq0 = sample[0][:3], sample[1][:3]
    for _ in range(EXAMPLES):
        q, dq, v = hostile(rng, q0), hostile(rng, dq0), hostile(rng, np.ones(6) * 3)
        for method, args in (("dependent", (q,)), ("closure_residual", (q,)), ("terms", (q, dq)),
                             ("forward_dynamics", (q, dq, v)), ("regressor", (q, dq, v[:3], v[3:])),
                             ("object_state", (q, dq)), ("energy", (q, dq)), ("desired", (v[:3], dq, v[3:]))):
            _answers_finitely(getattr(seed_model, method), *args)
    with pytest.raises(ValueError, match="expected shape"):
        seed_model.terms(np.zeros(4), np.zeros(3))


KEYS = ["sim.duration", "sim.substeps", "control.rate", "control.force_delay", "control.gamma", "control.kp",
        "world.gravity", "object.mass", "limits.torque", "limits.speed", "trajectory.radius", "control.adapt",
        "sim.max_speed", "desired_force.offset"]


def _value(rng):
    k = rng.integers(7)
    if k == 0:
        return float(SPECIAL[rng.integers(SPECIAL.size)])
    if k == 1:
        return int(rng.integers(-2 ** 62, 2 ** 62)) * 10 ** int(rng.integers(0, 400))
    if k == 2:
        return ["x", None, True, "auto", {}][rng.integers(5)]
    if k == 3:
        return [float(x) for x in rng.normal(0, 5, rng.integers(0, 5))]
    return float(rng.normal(0, 1) * 10.0 ** rng.integers(-3, 4))


def test_scenario_overrides_are_validated_or_refused():
    rng = np.random.default_rng(6)
    base = pycoop.load_scenario("seed")
    for _ in range(max(EXAMPLES // 4, 1)):
        overrides = {KEYS[i]: _value(rng) for i in rng.choice(len(KEYS), rng.integers(1, 4), replace=False)}
        CALLS["n"] += 1
        try:
            scenario = base.with_overrides(overrides)
            if scenario.sections["sim"]["duration"] * scenario.sections["control"]["rate"] > 200:
                scenario = scenario.with_overrides({"sim.duration": 200 / scenario.sections["control"]["rate"]})
            result = pycoop.simulate(scenario, on_diverge="flag")
        except (ScenarioError, SingularConfigurationError):
            continue
        summary = result.summary()
        assert isinstance(summary["diverged"], bool)
        assert result.diverged or np.all(np.isfinite(result.tau))


def test_report_python_calls():
    """Prints the Python calls the randomised tests above made (for docs/faults.md's figures)."""
    print(f"python calls: {CALLS['n']}", file=sys.stderr)
    assert CALLS["n"] > 0
