"""Every C and Python snippet of README.md and of the manual's pages that carry them, extracted
and run as printed.

Python blocks run in one namespace (in order: the README's, then the pages' in the order of
``PAGES``, as a reader pastes them) with the working directory in tmp_path; the C block (in
docs/embedding.md) is compiled strictly against the installed runtime and model library (paths
from ``pycoop info --json``) with cbuild/examples/params_file.c beside it, and run on the seed's
parameter file."""
import json
import re
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parents[1]
#: the files whose snippets run, in reading order
PAGES = ("README.md", "docs/python-api.md", "docs/sweeps.md", "docs/embedding.md")


def blocks(language, pages=PAGES):
    """The fenced blocks of ``language`` in ``pages``, in order."""
    return [block for page in pages
            for block in re.findall(rf"^```{language}\n(.*?)^```", (ROOT / page).read_text(encoding="utf-8"),
                                    flags=re.S | re.M)]


def test_pages_have_the_snippets_this_file_runs():
    assert len(blocks("python", ["README.md"])) == 1
    assert len(blocks("python", ["docs/python-api.md"])) == 1 and len(blocks("python", ["docs/sweeps.md"])) == 1
    assert len(blocks("c")) == 1 and len(blocks("c", ["docs/embedding.md"])) == 1


def test_python_snippets_run(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    import matplotlib
    matplotlib.use("Agg")
    namespace = {}
    for page in PAGES:
        for code in blocks("python", [page]):
            exec(compile(code, page, "exec"), namespace)
    # the README's run (kp = 0.8), the API page's run and the sweep page's table
    assert namespace["run"].summary()["final_position_error_rad"] < 1e-3
    assert namespace["r"].summary()["final_position_error_rad"] < 1e-3
    res = namespace["res"]
    assert len(res.rows) == 5 * 11 and (tmp_path / "out" / "kp_delay_py" / "results.csv").exists()


@pytest.mark.skipif(shutil.which("cc") is None, reason="needs a C compiler")
def test_c_snippet_compiles_as_printed_and_runs(tmp_path):
    info = json.loads(subprocess.run([sys.executable, "-m", "pycoop.cli", "info", "--json"], check=True,
                                     capture_output=True, text=True, cwd=tmp_path).stdout)
    (tmp_path / "main.c").write_text(blocks("c")[0])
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
    (tmp_path / "main.c").write_text(blocks("c")[0])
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
