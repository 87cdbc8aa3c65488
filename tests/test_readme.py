"""Every runnable snippet of README.md and of the manual's pages (tests/snippets.py says which are
runnable and how a block is marked as not run), extracted and run as printed.

- Python blocks run in one namespace (in order: the README's, then the pages' in the order of
  ``PYTHON_PAGES``, as a reader pastes them) with the working directory in tmp_path.
- The C block (in docs/embedding.md) is compiled strictly against the installed runtime and model
  library (paths from ``pycoop info --json``) with cbuild/examples/params_file.c beside it, and run
  on the seed's and on dual-ur5's parameter file.
- The shell and console blocks of a page run in order as one bash script in tmp_path, with the
  session's model cache: shell blocks must succeed; each ``$`` command of a console block runs and
  its printed output must appear in what it prints, in order, numbers aside (tests/snippets.py). A
  block introduced by a line `` `NAME`: `` is written to the file NAME first, as the reader is told.
"""
import contextlib
import io
import json
import os
import re
import shlex
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

import snippets

ROOT = Path(__file__).resolve().parents[1]
#: the pages whose Python blocks run, in reading order
PYTHON_PAGES = ("README.md", "docs/python-api.md", "docs/sweeps.md")
#: the page whose C program is compiled and run
C_PAGES = ("docs/embedding.md",)
#: the pages whose shell and console blocks run, and the folder each starts in (None: tmp_path)
SHELL_PAGES = {"README.md": None, "docs/embedding.md": None, "docs/sweeps.md": None,
               "docs/delay.md": None, "docs/motion-loop.md": ROOT, "docs/your-arms.md": None}
#: pages whose Python blocks need the session's spatial model, each run on its own (below)
SPATIAL_PYTHON_PAGES = ("docs/identify.md",)
RUNS = {"python": PYTHON_PAGES + SPATIAL_PYTHON_PAGES, "c": C_PAGES, "shell": tuple(SHELL_PAGES), "console": tuple(SHELL_PAGES)}


def blocks(language, pages=PYTHON_PAGES):
    """The code of the run blocks of ``language`` in ``pages``, in order."""
    return [b.code for page in pages for b in snippets.runnable(language, page)]


def test_every_runnable_block_is_run_or_marked():
    unrun, unexplained, strays = [], [], []
    for page in snippets.pages():
        found = snippets.blocks(page)
        for block in found:
            if block.language not in RUNS:
                continue
            if block.not_run and not block.not_run[1]:
                unexplained.append(str(block))
            whole = block.not_run and block.not_run[0] is None
            if not whole and page not in RUNS[block.language]:
                unrun.append(str(block))
        markers = len(re.findall(r"^<!-- not run", (ROOT / page).read_text(encoding="utf-8"), re.M))
        if markers != sum(1 for b in found if b.not_run):
            strays.append(page)
    assert unrun == [], "run these blocks (RUNS) or mark them <!-- not run: why -->"
    assert unexplained == [] and strays == []


def test_pages_have_the_snippets_this_file_runs():
    assert len(blocks("python", ["README.md"])) == 1
    assert len(blocks("python", ["docs/python-api.md"])) == 1 and len(blocks("python", ["docs/sweeps.md"])) == 1
    assert len(blocks("c", snippets.pages())) == 1 and len(blocks("c", C_PAGES)) == 1
    assert len(blocks("shell", ["docs/embedding.md"])) == 2 and len(blocks("console", ["docs/delay.md"])) == 1


def test_python_snippets_run(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    import matplotlib
    matplotlib.use("Agg")
    namespace = {}
    for page in PYTHON_PAGES:
        for code in blocks("python", [page]):
            exec(compile(code, page, "exec"), namespace)
    # the README's run (kp = 0.8), the API page's run and the sweep page's table
    assert namespace["run"].summary()["final_position_error_rad"] < 1e-3
    assert namespace["r"].summary()["final_position_error_rad"] < 1e-3
    res = namespace["res"]
    assert len(res.rows) == 5 * 11 and (tmp_path / "out" / "kp_delay_py" / "results.csv").exists()


def test_identify_page_python_runs(spatial_cache, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    namespace = {}
    for code in blocks("python", SPATIAL_PYTHON_PAGES):
        exec(compile(code, "docs/identify.md", "exec"), namespace)
    # the page prints rank 72 for dual-ur5 (tests/test_identify.py derives it: twice a UR5's 36)
    base = namespace["base"]
    assert base.rank == 72 and len(namespace["beta"]) == 72


@pytest.mark.skipif(shutil.which("cc") is None, reason="needs a C compiler")
def test_c_snippet_compiles_as_printed_and_runs(tmp_path):
    info = json.loads(subprocess.run([sys.executable, "-m", "pycoop.cli", "info", "--json"], check=True,
                                     capture_output=True, text=True, cwd=tmp_path).stdout)
    (tmp_path / "main.c").write_text(blocks("c", C_PAGES)[0])
    for name in ("params_file.c", "params_file.h"):
        shutil.copy(ROOT / "cbuild" / "examples" / name, tmp_path / name)
    lib, model = Path(info["library"]).parent, Path(info["model_library"]).parent
    subprocess.run(["cc", "-std=c99", "-pedantic", "-Wall", "-Wextra", "-Werror", "main.c", "params_file.c",
                    f"-I{info['include_dir']}", f"-L{lib}", f"-L{model}", f"-Wl,-rpath,{lib}",
                    f"-Wl,-rpath,{model}", "-lpycoop", "-lpycoop_planar", "-lm", "-o", "my_loop"],
                   check=True, cwd=tmp_path)
    subprocess.run([sys.executable, "-m", "pycoop.cli", "export-params", "seed", "--out", "seed.params"],
                   check=True, cwd=tmp_path, capture_output=True)
    out = subprocess.run(["./my_loop", "seed.params"], cwd=tmp_path, capture_output=True, text=True)
    assert out.returncode == 0, out.stderr
    values = [float(v) for v in re.findall(r"[-+]?\d\.\d+e[-+]\d+", out.stdout)]
    assert len(values) == 4   # e_p, then f_x, f_y, m_z
    # after 1 s of the seed, the position error is below 1 mrad (docs/seed-experiment.md:
    # 0.34 mrad over the last second of 12 s) and the force error below 1 N per channel
    assert abs(values[0]) < 1e-3 and np.all(np.abs(values[1:]) < 1.0)
    usage = subprocess.run(["./my_loop"], cwd=tmp_path, capture_output=True, text=True)
    assert usage.returncode == 2 and "usage" in usage.stderr


@pytest.mark.skipif(shutil.which("cc") is None, reason="needs a C compiler")
def test_c_snippet_runs_a_spatial_model_as_printed(spatial_cache, tmp_path):
    """The same program, compiled as docs/embedding.md's second command line says, on dual-ur5's library:
    it runs its 1001 ticks (0.5 s at 2 kHz) and prints the errors simulate gives at the same tick
    (the same C controller and plant; printed to 4 digits)."""
    import pycoop
    from pycoop.params_file import write_params
    info = json.loads(subprocess.run([sys.executable, "-m", "pycoop.cli", "info", "--json"], check=True,
                                     capture_output=True, text=True, cwd=tmp_path).stdout)
    (tmp_path / "main.c").write_text(blocks("c", C_PAGES)[0])
    for name in ("params_file.c", "params_file.h"):
        shutil.copy(ROOT / "cbuild" / "examples" / name, tmp_path / name)
    params = write_params(pycoop.load_scenario("dual-ur5"), tmp_path / "dual.params").read_text()
    library = re.search(r"^# model library: (.+)$", params, re.M).group(1)
    prefix = re.search(r"^model \S+ \S+ (\S+)$", params, re.M).group(1)
    lib = Path(info["library"]).parent
    subprocess.run(["cc", "-std=c99", "-pedantic", "-Wall", "-Wextra", "-Werror", "main.c", "params_file.c",
                    f"-DMODEL={prefix}model", f"-I{info['include_dir']}", f"-L{lib}", f"-Wl,-rpath,{lib}",
                    f"-Wl,-rpath,{Path(library).parent}", library, "-lpycoop", "-lm", "-o", "my_spatial_loop"],
                   check=True, cwd=tmp_path)
    out = subprocess.run(["./my_spatial_loop", "dual.params"], cwd=tmp_path, capture_output=True, text=True)
    assert out.returncode == 0, out.stderr
    values = [float(v) for v in re.findall(r"[-+]?\d\.\d+e[-+]\d+", out.stdout)]
    assert len(values) == 7   # e_p, then f_x, f_y, f_z, m_x, m_y, m_z
    run = pycoop.simulate("dual-ur5", duration=0.5)
    want = [run.e_p[1000, 0], *run.e_f[1000]]
    np.testing.assert_allclose(values, want, rtol=2e-3, atol=1e-12)


def _script(page):
    """(the bash script of ``page``'s shell blocks and the files its blocks hold, its console
    steps [(block, command, printed output)]): the script runs first, the console commands after
    it in the folder where it ends (the pages run here put no shell block after a console block)."""
    lines, steps = ["set -euo pipefail"], []
    for block in snippets.blocks(page):
        if block.not_run and block.not_run[0] is None:
            continue
        name = snippets.file_name(block)
        if block.language == "shell":
            assert steps == [], f"{block}: a shell block after a console block"
            lines += snippets.commands(block)
        elif block.language == "console":
            steps += [(block, command, expected) for command, expected in snippets.transcript(block)]
        elif name and block.language not in RUNS:
            lines += [f"cat > {name} <<'PYCOOP_SNIPPET'", block.code.rstrip("\n"), "PYCOOP_SNIPPET"]
    return "\n".join(lines + ['pwd > "$PYCOOP_SNIPPET_CWD"']) + "\n", steps


def _page_files(page, folder):
    """What ``page`` tells the reader to put beside its commands first."""
    if page == "docs/embedding.md":
        (folder / "main.c").write_text(blocks("c", C_PAGES)[0])
        for name in ("params_file.c", "params_file.h"):
            shutil.copy(ROOT / "cbuild" / "examples" / name, folder / name)


def _console(command, folder, env):
    """What ``command`` prints (stdout and stderr): a plain ``pycoop`` command runs in this process
    (``pycoop.cli.main``, one import of the analysis libraries for every command), others in bash."""
    argv = shlex.split(command)
    if argv[0] != "pycoop" or any(c in command for c in "|;&<>$`"):
        run = subprocess.run(["bash", "-c", command], cwd=folder, env=env, capture_output=True, text=True)
        return run.stdout + run.stderr
    from pycoop.cli import main
    printed = io.StringIO()
    with contextlib.chdir(folder), contextlib.redirect_stdout(printed), contextlib.redirect_stderr(printed):
        main(argv[1:])
    return printed.getvalue()


@pytest.mark.parametrize("page", list(SHELL_PAGES))
def test_shell_and_console_blocks_run(page, spatial_cache, tmp_path):
    folder = SHELL_PAGES[page] or tmp_path
    _page_files(page, folder)
    script, steps = _script(page)
    env = dict(os.environ, PATH=f"{Path(sys.executable).parent}{os.pathsep}{os.environ['PATH']}",
               PYCOOP_SNIPPET_CWD=str(tmp_path / "cwd"))
    run = subprocess.run(["bash", "-c", script], cwd=folder, env=env, capture_output=True, text=True, timeout=600)
    assert run.returncode == 0, f"{page}:\n{script}\n{run.stdout[-3000:]}\n{run.stderr[-3000:]}"
    end = Path((tmp_path / "cwd").read_text().strip())
    for block, command, expected in steps:
        printed = _console(command, end, env)
        assert snippets.missing_output(expected, printed) == [], f"{block}: $ {command}\n{printed}"


def test_console_comparison_finds_a_changed_line():
    printed = "kp = 0.5, ki = 10 1/s\n  phase margin 120 deg\n  with delay 0.2 s    stable, growth rate -1.2 1/s\n"
    # numbers and spacing aside, in order; an elided line is not compared
    assert snippets.missing_output(["kp = 0.4, ki = 12 1/s", "phase margin  7 deg", "  ..."], printed) == []
    assert snippets.missing_output(["with delay 0.2 s    UNSTABLE, growth rate 0.47 1/s"], printed) == \
        ["with delay 0.2 s    UNSTABLE, growth rate 0.47 1/s"]
    assert snippets.missing_output(["phase margin 120 deg", "kp = 0.5, ki = 10 1/s"], printed) == \
        ["kp = 0.5, ki = 10 1/s"]
