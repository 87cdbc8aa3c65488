"""Python started in the repository root imports the source tree's pycoop/, which holds no
compiled library: it must use the installed copy's library (same generated/), not fail."""
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def test_import_from_source_tree_uses_installed_library():
    code = ("import pycoop, pycoop._library as L; m = pycoop.Model('seed'); "
            "print(pycoop.__file__); print(L.runtime_path()); print(m.dependent(m.desired([0, .5, 0], [0]*3, [0]*3)[0]))")
    run = subprocess.run([sys.executable, "-c", code], cwd=ROOT, capture_output=True, text=True)
    assert run.returncode == 0, run.stderr
    module, library, _ = run.stdout.splitlines()
    assert Path(module).resolve().parent == ROOT / "pycoop"        # the source tree's package ...
    assert Path(library).resolve().parent != ROOT / "pycoop"       # ... with the installed library
