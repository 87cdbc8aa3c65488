"""The model cache, sweeps, files and input under faults: a damaged library or manifest, builds
and kills at once, killed sweeps, huge grids and keys, oversized files. Each test checks a clear
refusal or a correct recovery where a crash, a traceback, a hang or a wrong result could be.

Most cache tests share one planar model generated at user time (``planar_model``: about 6 s) and
damage copies of it; the few that must build run the planar generator (about 1 s of CasADi, 5 s
of compiler), never a spatial one. The pycoop_rt_loop cases are in test_faults_rt.py.
"""
import hashlib
import json
import os
import re
import shutil
import signal
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import numpy as np
import pytest

import pycoop
from pycoop import build, generate, limits, model_cache
from pycoop._library import ModelLibrary
from pycoop.errors import LibraryMismatchError, ModelCacheError, ScenarioError

ROOT = Path(__file__).resolve().parents[1]
NAME, PREFIX = "cachetest", "pycoop_cachetest_"
LIBRARY = "lib" + PREFIX.rstrip("_") + (".dylib" if sys.platform == "darwin" else ".so")


def _planar_digest():
    from pycoop.generate import PLANAR_DESCRIPTION
    return generate.description_hash(PLANAR_DESCRIPTION)


@pytest.fixture(scope="module")
def planar_model(tmp_path_factory):
    """A complete model folder: the planar model generated and compiled at user time."""
    pytest.importorskip("casadi")
    from pycoop.generate import generate_model
    return generate_model(out=tmp_path_factory.mktemp("reference") / "model", name=NAME, prefix=PREFIX)


def _copy(planar_model, folder):
    folder = Path(folder)
    folder.parent.mkdir(parents=True, exist_ok=True)
    shutil.copytree(planar_model, folder)
    return folder


def _edit_manifest(folder, change):
    path = Path(folder) / "manifest.json"
    manifest = json.loads(path.read_text())
    change(manifest)
    path.write_text(json.dumps(manifest, indent=2))


# A script run in a fresh process: it loads (or builds) the model of a cache folder and prints
# one JSON line; a crash shows as a negative return code (the signal).
LOAD = textwrap.dedent("""
    import json, sys
    from pycoop import model_cache
    from pycoop.generate import PLANAR_DESCRIPTION, write_model
    from pycoop._library import ModelLibrary
    from pycoop.errors import LibraryMismatchError
    folder, mode = sys.argv[1], sys.argv[2]
    say = lambda text: print(text, file=sys.stderr, flush=True)
    try:
        if mode == "load":
            library = ModelLibrary(folder)
        else:
            library = model_cache.cached_library(
                folder, sys.argv[3], lambda tmp: write_model(tmp, "%s", "%s", PLANAR_DESCRIPTION, progress=say), say)
    except LibraryMismatchError as exc:
        print(json.dumps({"error": str(exc)}))
    else:
        print(json.dumps({"path": str(library.path), "hash": library.hash}))
""" % (NAME, PREFIX))


def _python(*args, env=None, **kwargs):
    """``python -c SCRIPT ARGS`` importing this checkout's pycoop, with ``env`` added."""
    env = dict(os.environ, PYTHONPATH=str(ROOT), **(env or {}))
    return subprocess.Popen([sys.executable, "-c", *args], env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                            text=True, **kwargs)


def _finish(proc, timeout=300):
    out, err = proc.communicate(timeout=timeout)
    assert proc.returncode == 0, f"return code {proc.returncode} (a negative one is a signal)\n{err[-2000:]}"
    return json.loads(out.strip().splitlines()[-1]), err


# --------------------------------------------------------------------------- a damaged library
def test_compiled_library_records_its_size_and_sha256(planar_model):
    manifest = json.loads((planar_model / "manifest.json").read_text())
    data = (planar_model / LIBRARY).read_bytes()
    # reference: hashlib over the file's bytes, read here independently of pycoop
    assert manifest["library_size"] == len(data) > 0
    assert manifest["library_sha256"] == hashlib.sha256(data).hexdigest()


def _truncate(path):
    os.truncate(path, path.stat().st_size // 2)


def _empty(path):
    os.truncate(path, 0)


def _flip(path):
    data = bytearray(path.read_bytes())
    data[len(data) // 2] ^= 0x01   # one bit in the middle: same size, other SHA-256
    path.write_bytes(bytes(data))


@pytest.mark.parametrize("damage, message", [(_truncate, "bytes, its manifest records"),
                                             (_empty, "0 bytes, its manifest records"),
                                             (_flip, "SHA-256")])
def test_damaged_library_is_refused_before_it_is_loaded(planar_model, tmp_path, damage, message):
    # a truncated library killed the process with SIGBUS when mapped: load it in another process
    folder = _copy(planar_model, tmp_path / "model")
    damage(folder / LIBRARY)
    got, _ = _finish(_python(LOAD, str(folder), "load"))
    assert str(folder / LIBRARY) in got["error"] and message in got["error"], got


@pytest.mark.parametrize("damage", ["truncated", "missing", "no record"])
def test_damaged_cache_folder_is_rebuilt(planar_model, tmp_path, monkeypatch, damage):
    """A cached folder whose library is truncated, missing (a compilation killed by the code
    before this fix left the manifest without a library) or unrecorded is built again."""
    monkeypatch.setenv("PYCOOP_CACHE", str(tmp_path / "cache"))
    digest = _planar_digest()
    folder = _copy(planar_model, build.cache_folder(digest, PREFIX))
    if damage == "truncated":
        _truncate(folder / LIBRARY)
    elif damage == "missing":
        (folder / LIBRARY).unlink()
    else:
        _edit_manifest(folder, lambda m: (m.pop("library_size"), m.pop("library_sha256")))
    got, err = _finish(_python(LOAD, str(folder), "cache", digest))
    assert got["path"] == str(folder / LIBRARY) and got["hash"] == digest
    assert "building" in err and model_cache.problem(folder, digest) is None
    data = (folder / LIBRARY).read_bytes()
    assert json.loads((folder / "manifest.json").read_text())["library_sha256"] == hashlib.sha256(data).hexdigest()


def test_damaged_spatial_library_is_refused_by_model_without_casadi(spatial_model, dual_ur5_scenario, tmp_path,
                                                                     monkeypatch):
    """``pycoop.Model`` of a spatial scenario whose cached library is truncated: it would rebuild
    it; without CasADi it refuses with a message (it crashed with SIGBUS)."""
    folder = spatial_model.library.folder
    cache = tmp_path / "cache"
    copy = cache / "models" / folder.name
    shutil.copytree(folder, copy)
    _truncate(copy / spatial_model.library.path.name)
    script = textwrap.dedent(f"""
        import sys
        sys.modules["casadi"] = None          # CasADi not installed
        import pycoop
        try:
            pycoop.Model({str(dual_ur5_scenario[0])!r})
        except pycoop.ScenarioError as exc:
            print(exc)
    """)
    proc = _python(script, env={"PYCOOP_CACHE": str(cache)})
    out, err = proc.communicate(timeout=300)
    assert proc.returncode == 0, err[-2000:]
    assert "needs CasADi" in out and str(copy) in out
    assert "bytes, its manifest records" in err    # the reason given when the rebuild starts


# --------------------------------------------------------------------------- builds at once, and a killed build
def test_three_processes_use_a_new_model_at_once(tmp_path):
    """Three processes start on an empty cache together: one builds, the others wait and load."""
    pytest.importorskip("casadi")
    digest = _planar_digest()
    cache = tmp_path / "cache"
    env = {"PYCOOP_CACHE": str(cache)}
    folder = cache / "models" / f"{digest[:16]}-{PREFIX.rstrip('_')}"
    procs = [_python(LOAD, str(folder), "cache", digest, env=env) for _ in range(3)]
    results = [_finish(p) for p in procs]
    assert all(got["path"] == str(folder / LIBRARY) and got["hash"] == digest for got, _ in results)
    built = [err for _, err in results if "generating model" in err]
    assert len(built) == 1, [err for _, err in results]
    assert model_cache.problem(folder, digest) is None
    assert sorted(p.name for p in folder.parent.iterdir()) == sorted([folder.name, f".{folder.name}.lock"])


def _kill_points(tmp_path, digest):
    """Seconds after the start of a build at which it is generating, compiling, anywhere: from
    one uninterrupted build's progress messages, timed here."""
    folder = tmp_path / "timing" / "model"
    start = time.monotonic()
    proc = _python(LOAD, str(folder), "cache", digest)
    marks = {}
    for line in proc.stderr:
        for word in ("generating", "compiling"):
            if word in line:
                marks.setdefault(word, time.monotonic() - start)
    proc.communicate(timeout=300)
    end = time.monotonic() - start
    assert proc.returncode == 0 and set(marks) == {"generating", "compiling"}, marks
    rng = np.random.default_rng(20)
    print(f"build: generating at {marks['generating']:.2f} s, compiling at {marks['compiling']:.2f} s, "
          f"done at {end:.2f} s")
    return [rng.uniform(marks["generating"], marks["compiling"]), rng.uniform(marks["compiling"], end),
            rng.uniform(0.0, end)]


def test_kill_9_while_building_then_a_rerun_succeeds(tmp_path):
    """``kill -9`` during generation, during compilation and at a random moment: the folder is
    never seen half-built, and the next use builds it and loads it."""
    pytest.importorskip("casadi")
    digest = _planar_digest()
    for k, delay in enumerate(_kill_points(tmp_path, digest)):
        folder = tmp_path / f"run{k}" / "model"
        proc = _python(LOAD, str(folder), "cache", digest, start_new_session=True)
        time.sleep(delay)
        os.killpg(proc.pid, signal.SIGKILL)   # the process and its compiler
        proc.communicate()
        # absent, or complete (killed after it was placed): never a folder that does not load
        assert not folder.exists() or model_cache.problem(folder, digest) is None, (delay, os.listdir(folder))
        got, _ = _finish(_python(LOAD, str(folder), "cache", digest))
        assert got["path"] == str(folder / LIBRARY), delay
        assert sorted(p.name for p in folder.parent.iterdir()) == [".model.lock", "model"], delay


# --------------------------------------------------------------------------- an edited manifest
@pytest.mark.parametrize("port, change", [("outputs", lambda shape: [shape[0] + 27, shape[1]]),
                                          ("inputs", lambda shape: [shape[0], shape[1] + 1]),
                                          ("outputs", "renamed")])
def test_edited_manifest_ports_are_refused(planar_model, tmp_path, port, change):
    """A manifest shape sizes the buffers a kernel writes into: one that differs from the
    compiled kernel's own sparsity is refused (it gave wrong results, or SIGSEGV via ctypes)."""
    folder = _copy(planar_model, tmp_path / "model")

    def edit(manifest):
        spec = next(f for f in manifest["functions"] if f["name"] == PREFIX + "terms")
        if change == "renamed":
            spec[port][0]["name"] = "other"
        else:
            spec[port][0]["shape"] = change(spec[port][0]["shape"])
    _edit_manifest(folder, edit)
    with pytest.raises(LibraryMismatchError, match=f"manifest.json: {PREFIX}terms {port[:-1]} 0: .* in the manifest"):
        ModelLibrary(folder)


def test_edited_manifest_shape_is_rebuilt_in_the_cache(planar_model, tmp_path, monkeypatch):
    monkeypatch.setenv("PYCOOP_CACHE", str(tmp_path / "cache"))
    digest = _planar_digest()
    folder = _copy(planar_model, build.cache_folder(digest, PREFIX))
    _edit_manifest(folder, lambda m: m["functions"][1]["outputs"][0].update(shape=[30, 1]))
    got, err = _finish(_python(LOAD, str(folder), "cache", digest))
    assert got["path"] == str(folder / LIBRARY) and "of shape [30, 1] in the manifest" in err
    ModelLibrary(folder)   # the rebuilt manifest agrees with its kernels


# --------------------------------------------------------------------------- a malformed manifest, an unusable cache, a bad --set, an occupied folder
@pytest.mark.parametrize("text, message", [
    ("[1, 2]", "expected a JSON object (the model manifest), got a JSON list"),
    ("{bad json", "not valid JSON"),
    (None, "no key 'prefix'"),
])
def test_malformed_manifest_is_refused_naming_the_file(planar_model, tmp_path, text, message):
    folder = _copy(planar_model, tmp_path / "model")
    if text is None:
        _edit_manifest(folder, lambda m: m.pop("prefix"))
    else:
        (folder / "manifest.json").write_text(text)
    with pytest.raises(LibraryMismatchError, match="manifest.json: " + re.escape(message)):
        ModelLibrary(folder)
    with pytest.raises(LibraryMismatchError, match="manifest.json: " + re.escape(message)):
        build.compile_model(folder)


def test_manifest_library_is_named_by_the_prefix(planar_model, tmp_path):
    folder = _copy(planar_model, tmp_path / "model")
    _edit_manifest(folder, lambda m: m.update(library="../../elsewhere/libx"))
    with pytest.raises(LibraryMismatchError, match="key 'library': expected 'lib' and the prefix"):
        ModelLibrary(folder)


def test_empty_unrecorded_library_is_refused_naming_the_file(planar_model, tmp_path):
    folder = _copy(planar_model, tmp_path / "model")
    _edit_manifest(folder, lambda m: (m.pop("library_size"), m.pop("library_sha256")))
    _empty(folder / LIBRARY)
    with pytest.raises(LibraryMismatchError, match=f"{folder / LIBRARY}: not a loadable model library"):
        ModelLibrary(folder)


def _read_only_cache(tmp_path, monkeypatch):
    folder = tmp_path / "read-only"
    folder.mkdir()
    folder.chmod(0o555)
    if os.geteuid() == 0:   # root writes anyway: stand in for the permission check
        monkeypatch.setattr(model_cache.os, "access", lambda path, mode: Path(path) != folder / "models")
    return str(folder)


@pytest.mark.parametrize("cache", ["/dev/null", "a file", "read-only"])
def test_unusable_cache_is_refused_naming_it(tmp_path, monkeypatch, cache):
    if cache == "a file":
        cache = tmp_path / "file"
        cache.write_text("not a folder")
    elif cache == "read-only":
        cache = _read_only_cache(tmp_path, monkeypatch)
    monkeypatch.setenv("PYCOOP_CACHE", str(cache))
    from pycoop.generate import generate_model
    with pytest.raises(ModelCacheError, match=f"cannot write into {cache}/models .*set \\$PYCOOP_CACHE"):
        generate_model(name=NAME, prefix=PREFIX)


def test_unusable_cache_is_a_message_of_the_command_line(dual_ur5_scenario, tmp_path, monkeypatch, capsys):
    from pycoop.cli import main
    monkeypatch.setenv("PYCOOP_CACHE", "/dev/null")
    code = main(["simulate", str(dual_ur5_scenario[0]), "--out", str(tmp_path / "run")])
    assert code == 1
    assert "pycoop simulate: error: model folder /dev/null/models/" in capsys.readouterr().err


def test_set_of_an_unreadable_number_names_the_key(tmp_path, capsys):
    from pycoop.cli import main
    code = main(["simulate", "seed", "--out", str(tmp_path / "run"), "--set", "object.mass=" + "9" * 5000])
    err = capsys.readouterr().err
    assert code == 2 and "--set object.mass: the value '9999" in err and "cannot be read" in err
    assert len(err) < 600   # the value is cut, not echoed whole


def test_model_folder_is_not_replaced_over_other_files(planar_model, tmp_path):
    out = tmp_path / "mine"
    out.mkdir()
    (out / "notes.txt").write_text("keep me")
    from pycoop.generate import generate_model
    with pytest.raises(ModelCacheError, match="a folder of other files"):
        generate_model(out=out, name=NAME, prefix=PREFIX)
    assert (out / "notes.txt").read_text() == "keep me"


# --------------------------------------------------------------------------- a killed sweep, a forked child
SWEEP = textwrap.dedent("""
    import sys, time
    import pycoop.simulation
    pycoop.simulation.simulate = lambda *a, **k: time.sleep(600)   # points that never finish
    from pycoop.sweep import sweep
    sweep("seed", grid={"control.kp": [0.5, 0.6, 0.7, 0.8]}, out=sys.argv[1], workers=2, progress=False)
""")


def _children(pid):
    """Pids whose parent is ``pid`` (from /proc)."""
    out = []
    for entry in Path("/proc").iterdir():
        if entry.name.isdigit():
            try:
                fields = (entry / "stat").read_text().rsplit(")", 1)[1].split()
            except OSError:
                continue
            if int(fields[1]) == pid:
                out.append(int(entry.name))
    return out


def _running(pid):
    try:
        state = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[0]
    except OSError:
        return False
    return state not in ("Z", "X")


@pytest.mark.skipif(not Path("/proc/self/stat").exists(), reason="reads /proc")
def test_killed_sweep_leaves_no_worker_and_no_lock(tmp_path):
    from pycoop.sweep.lock import acquire
    out = tmp_path / "sweep"
    proc = _python(SWEEP, str(out))
    deadline = time.monotonic() + 120
    workers = []
    while len(workers) < 2 and time.monotonic() < deadline:
        time.sleep(0.2)
        workers = [w for w in _children(proc.pid) if _running(w)]
    assert len(workers) >= 2, f"no workers started: {proc.poll()}"
    time.sleep(1.0)   # the workers are in their points
    proc.kill()
    proc.communicate()
    deadline = time.monotonic() + 10
    while any(_running(w) for w in workers) and time.monotonic() < deadline:
        time.sleep(0.1)
    alive = [w for w in workers if _running(w)]
    for w in alive:   # leave nothing behind if the test fails
        os.kill(w, signal.SIGKILL)
    assert not alive, "workers outlived their sweep"
    acquire(out).release()   # the lock is free: a resume is not refused


def test_forked_child_does_not_keep_a_lock(tmp_path):
    from pycoop.filelock import LockFile
    lock = LockFile(tmp_path / "x.lock")
    assert lock.try_acquire()
    pid = os.fork()
    if pid == 0:   # the child outlives the parent's hold on the lock
        time.sleep(3)
        os._exit(0)
    try:
        lock.release()
        other = LockFile(tmp_path / "x.lock")
        assert other.try_acquire(), "the forked child kept the lock"
        other.release()
    finally:
        os.kill(pid, signal.SIGKILL)
        os.waitpid(pid, 0)


# --------------------------------------------------------------------------- a huge grid
def test_huge_grid_is_refused_before_any_work():
    from pycoop.sweep.axes import SweepAxisError, parse_axes
    scenario = pycoop.load_scenario("seed")
    start = time.perf_counter()
    with pytest.raises(SweepAxisError, match=f"10000 × 10000 = 100000000 points, more than the "
                                             f"{limits.MAX_SWEEP_POINTS}"):
        parse_axes(scenario, {"control.kp": "0.1:1:10000", "control.ki": "0.1:1:10000"})
    with pytest.raises(SweepAxisError, match="grid axis 'control.kp': 100000000 values"):
        parse_axes(scenario, {"control.kp": "0.1:1:100000000"})
    assert time.perf_counter() - start < 10


def test_points_are_made_as_they_run(monkeypatch):
    """With ``max_points`` 3 of a 400-point grid, only the points run are made (the whole
    to-do list was built first)."""
    import pycoop.simulation
    import pycoop.sweep.driver as driver
    from pycoop.sweep import sweep
    calls = []
    real = driver.point_values

    def counted(axes, samples, seed, index):
        calls.append(index)
        return real(axes, samples, seed, index)

    def failing(*args, **kwargs):
        raise RuntimeError("not simulated in this test")
    monkeypatch.setattr(driver, "point_values", counted)
    monkeypatch.setattr(pycoop.simulation, "simulate", failing)
    result = sweep("seed", grid={"control.kp": "0.4:0.8:20", "control.ki": "0.1:0.5:20"}, workers=1,
                   progress=False, max_points=3)
    assert result.computed == 3 and sorted(set(calls)) == [0, 1, 2]


# --------------------------------------------------------------------------- a long dotted key, an oversized file
def test_long_dotted_key_is_refused_before_parsing(tmp_path):
    path = tmp_path / "dotted.toml"
    path.write_text("[sim]\nduration = 1.0\n" + "a" + ".a" * 39999 + " = 1\n")
    start = time.perf_counter()
    with pytest.raises(ScenarioError, match=f"dotted.toml:3: a dotted key of 40000 parts, more than the "
                                            f"{limits.MAX_KEY_PARTS}"):
        pycoop.load_scenario(path)
    assert time.perf_counter() - start < 5   # 41 s and 9.4 GB in the TOML parser before


def test_dots_in_quoted_keys_and_numbers_are_not_key_parts(tmp_path):
    path = tmp_path / "quoted.toml"
    dots = ".".join("x" * 40)
    path.write_text(f'"{dots}".y = 1\nz = [{", ".join(["1.5"] * 100)}]\n')
    with pytest.raises(ScenarioError) as info:
        pycoop.load_scenario(path)
    assert "dotted key" not in str(info.value)   # refused for its unknown sections, not its dots


def test_oversized_urdf_is_refused_naming_the_file(tmp_path):
    from pycoop import urdf
    path = tmp_path / "big.urdf"
    with open(path, "wb") as fh:
        fh.write(b"<robot name='r'>")
        fh.write(b" " * limits.MAX_URDF_BYTES)
        fh.write(b"</robot>")
    start = time.perf_counter()
    with pytest.raises(ScenarioError, match=f"big.urdf: more than the {limits.MAX_URDF_BYTES} bytes"):
        urdf.read_chain(path, "base_link", "tool0", "test")
    assert time.perf_counter() - start < 5
