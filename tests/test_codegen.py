"""Code generation and the C libraries: generated/planar is current and deterministic, the C
compiles cleanly as C99, a C program linked against the installed model library reproduces
the Python numbers, the exported symbols all carry their library's prefix, the generated
dimensions header matches the manifest, and the CLI's help works.

The C tests need gcc and nm (skipped without them); the generation tests need CasADi.
"""
import json
import re
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

import pycoop
from pycoop._library import model_library
from conftest import random_states, rel_err

PLANAR = model_library()

ROOT = Path(__file__).resolve().parents[1]
BIN = Path(sys.executable).parent
PYCOOP = str(BIN / "pycoop")
GCC = shutil.which("gcc")
NM = shutil.which("nm")
C_FLAGS = ["-std=c99", "-pedantic", "-Wall", "-Wextra", "-Werror"]
needs_gcc = pytest.mark.skipif(GCC is None, reason="gcc not found")


def _run(args, **kw):
    return subprocess.run(args, capture_output=True, text=True, timeout=300, **kw)


def _info():
    out = _run([PYCOOP, "info", "--json"])
    assert out.returncode == 0, out.stderr
    return json.loads(out.stdout)


# --------------------------------------------------------------------------- generation
def test_generate_check_passes_on_committed_tree():
    pytest.importorskip("casadi")
    out = _run([PYCOOP, "generate", "--check", "--root", str(ROOT)])
    assert out.returncode == 0, f"generated/ is stale:\n{out.stdout}\n{out.stderr}"
    assert "current" in out.stdout


_RENDER = """
import json, sys
from pathlib import Path
from pycoop.generate import symbolic_package
root = Path(sys.argv[1]).resolve()
codegen = symbolic_package(root).codegen
assert Path(codegen.__file__).resolve().parent == root / "symbolic", codegen.__file__
print(json.dumps([codegen.render(), codegen.render()]))
"""


def test_render_is_deterministic_and_equals_generated():
    # rendered from the source tree's symbolic/ (not the installed copy), in a subprocess
    pytest.importorskip("casadi")
    out = _run([sys.executable, "-c", _RENDER, str(ROOT)], cwd=str(ROOT))
    assert out.returncode == 0, out.stderr
    first, second = json.loads(out.stdout)
    assert first == second, "render() is not deterministic: " + ", ".join(
        n for n in first if first[n] != second.get(n))
    committed = {p.name: p.read_text() for p in (ROOT / "generated" / "planar").iterdir() if p.is_file()}
    assert sorted(first) == sorted(committed)
    differ = [n for n in first if first[n] != committed[n]]
    assert not differ, f"generated/ differs from render(): {differ}"


def test_changed_symbolic_source_is_reported_stale(tmp_path):
    pytest.importorskip("casadi")
    shutil.copytree(ROOT / "symbolic", tmp_path / "symbolic",
                    ignore=shutil.ignore_patterns("__pycache__"))
    shutil.copytree(ROOT / "generated", tmp_path / "generated")
    shutil.copytree(ROOT / "cbuild" / "include", tmp_path / "cbuild" / "include")   # the kernel contract
    shutil.copy(ROOT / "CMakeLists.txt", tmp_path / "CMakeLists.txt")
    # the unchanged copy is current (regenerated first so that work in progress in the
    # source tree's symbolic/ cannot make this precondition fail) ...
    out = _run([PYCOOP, "generate", "--root", str(tmp_path)], cwd=str(tmp_path))
    assert out.returncode == 0, out.stderr
    out = _run([PYCOOP, "generate", "--check", "--root", str(tmp_path)], cwd=str(tmp_path))
    assert out.returncode == 0, out.stderr
    # ... and a comment in a symbolic source changes the source hash
    with open(tmp_path / "symbolic" / "kernels.py", "a") as fh:
        fh.write("\n# a change to the symbolic sources\n")
    out = _run([PYCOOP, "generate", "--check", "--root", str(tmp_path)], cwd=str(tmp_path))
    assert out.returncode == 1, (out.returncode, out.stdout, out.stderr)
    # the hash lives in the manifest and in the model table (pycoop_planar_model.c); the
    # kernels themselves are unchanged by a comment
    for name in ("manifest.json", "pycoop_planar_model.c"):
        assert name in out.stderr, out.stderr
    assert "pycoop_planar_kernels.c" not in out.stderr
    assert "pip install ." in out.stderr


# --------------------------------------------------------------------------- C sources
def _c_sources():
    return sorted((ROOT / "generated" / "planar").glob("*.c")) + sorted((ROOT / "cbuild" / "src").glob("*.c"))


@needs_gcc
@pytest.mark.parametrize("source", _c_sources(), ids=lambda p: f"{p.parent.name}/{p.name}")
def test_c_compiles_pedantic_c99(source, tmp_path):
    out = _run([GCC, *C_FLAGS, f"-I{ROOT / 'cbuild' / 'include'}", f"-I{ROOT / 'generated' / 'planar'}",
                "-c", str(source), "-o", str(tmp_path / (source.stem + ".o"))])
    assert out.returncode == 0, f"{source.name}:\n{out.stderr}"


_PROGRAM = r"""
#include <stdio.h>
#include <stdlib.h>
#include "pycoop.h"
#include "pycoop_planar_kernels.h"

PYCOOP_EXPORT const pycoop_model *pycoop_planar_model(void);

/* inputs (from Python) and outputs, in the order of the manifest */
%(data)s

int main(void)
{
    const casadi_real *arg[64];
    casadi_real *res[64];
    casadi_int sz_arg, sz_res, sz_iw, sz_w;
    casadi_int *iw;
    casadi_real *w;
    int status, i, k;
    if (pycoop_planar_forward_dynamics_work(&sz_arg, &sz_res, &sz_iw, &sz_w)) return 10;
    if (sz_arg > 64 || sz_res > 64) return 11;
    if (pycoop_planar_forward_dynamics_n_in() != N_IN || pycoop_planar_forward_dynamics_n_out() != N_OUT) return 12;
    iw = malloc(sizeof(casadi_int) * (size_t)(sz_iw > 0 ? sz_iw : 1));
    w = malloc(sizeof(casadi_real) * (size_t)(sz_w > 0 ? sz_w : 1));
    if (!iw || !w) return 13;
    for (i = 0; i < N_IN; i++) arg[i] = inputs[i];
    for (i = 0; i < N_OUT; i++) res[i] = outputs[i];
    status = pycoop_planar_forward_dynamics(arg, res, iw, w, 0);
    if (status) return 20 + status;
    printf("hash %%s\n", pycoop_planar_model()->hash);
    printf("version %%s\n", pycoop_version());
    printf("check %%d\n", pycoop_model_check(pycoop_planar_model()));
    for (k = 0; k < N_OUT; k++) {
        printf("%%s", pycoop_planar_forward_dynamics_name_out(k));
        for (i = 0; i < out_size[k]; i++) printf(" %%.17g", outputs[k][i]);
        printf("\n");
    }
    free(iw); free(w);
    return 0;
}
"""


def _c_program(spec, values):
    """C declarations of ``spec``'s inputs (literal values, round-trip repr) and outputs."""
    lines, ins, outs, sizes = [], [], [], []
    for p in spec["inputs"]:
        v = np.asarray(values[p["name"]], float).ravel(order="F")
        assert v.size == p["shape"][0] * p["shape"][1], p
        lines.append(f"static const casadi_real in_{p['name']}[{v.size}] = {{"
                     + ", ".join(repr(float(x)) for x in v) + "};")
        ins.append(f"in_{p['name']}")
    for p in spec["outputs"]:
        size = p["shape"][0] * p["shape"][1]
        lines.append(f"static casadi_real out_{p['name']}[{size}];")
        outs.append(f"out_{p['name']}")
        sizes.append(str(size))
    lines += [f"#define N_IN {len(ins)}", f"#define N_OUT {len(outs)}",
              "static const casadi_real *inputs[N_IN] = {" + ", ".join(ins) + "};",
              "static casadi_real *outputs[N_OUT] = {" + ", ".join(outs) + "};",
              "static const int out_size[N_OUT] = {" + ", ".join(sizes) + "};"]
    return _PROGRAM % {"data": "\n".join(lines)}


@needs_gcc
def test_c_program_against_installed_library(tmp_path):
    """A C user's program: include pycoop.h, call pycoop_planar_forward_dynamics through the
    CasADi ABI at one state (random_states seed 4, gravity on, random τ, d_t, d_o), print
    %.17g. Its inputs and outputs are laid out from the installed manifest; it links the
    runtime and the planar model library."""
    info = _info()
    lib, include, model_lib = Path(info["library"]), Path(info["include_dir"]), Path(info["model_library"])
    for header in ("pycoop.h", "pycoop_model.h", "pycoop_planar_kernels.h", "pycoop_planar_dims.h"):
        assert (include / header).exists(), header
    model = pycoop.Model(pycoop.load_scenario("seed").with_overrides({"world.gravity": [0.0, -9.81]}))
    q, dq = random_states(model, 1, seed=4)[0]
    rng = np.random.default_rng(4)
    values = {"q": q, "qc": np.zeros(3), "dq": dq, "tau": rng.normal(0, 5, 6), "d_t": rng.normal(0, 1, 6),
              "d_o": rng.normal(0, 1, 3), "kin": model.kin, "theta": model.theta()}
    spec = PLANAR.functions["forward_dynamics"]
    src = tmp_path / "user.c"
    src.write_text(_c_program(spec, values))
    exe = tmp_path / "user"
    out = _run([GCC, *C_FLAGS, f"-I{include}", str(src), "-o", str(exe),
                f"-L{lib.parent}", f"-l:{lib.name}", f"-Wl,-rpath,{lib.parent}",
                f"-L{model_lib.parent}", f"-l:{model_lib.name}", f"-Wl,-rpath,{model_lib.parent}", "-lm"])
    assert out.returncode == 0, out.stderr
    run = _run([str(exe)])
    assert run.returncode == 0, f"exit {run.returncode}: {run.stderr}"
    printed = {}
    for line in run.stdout.splitlines():
        key, *vals = line.split()
        printed[key] = vals
    assert printed["hash"] == [PLANAR.hash]
    assert printed["version"] == [pycoop.__version__]
    assert printed["check"] == ["0"]
    want = model.forward_dynamics_full(q, dq, values["tau"], values["d_t"], values["d_o"])
    assert {"ddq", "f", "F", "qc"} <= set(want)
    compared = 0
    want["omega"] = want.pop("qc")
    for key, ref in want.items():
        if key not in printed:
            continue
        got = np.array([float(v) for v in printed[key]])
        # C prints outputs in CasADi's column-major order; F is a 6-vector whose (2, 3)
        # reshape in Python has rows arm a, arm b, so row-major ravel gives it back.
        ref = np.asarray(ref)
        ref = ref.ravel() if key == "F" else ref.ravel(order="F")
        assert rel_err(got, ref) <= 1e-13, f"{key}: C {got} vs Python {ref}"
        compared += 1
    assert compared >= 4, (sorted(printed), sorted(want))
    # the planar kernels compute q_c themselves: the printed omega is Ω(q) unwrapped


def _exported(lib):
    out = _run([NM, "-D", "--defined-only", str(lib)])
    assert out.returncode == 0, out.stderr
    functions = [line.split()[-1] for line in out.stdout.splitlines()
                 if len(line.split()) >= 3 and line.split()[1] in ("T", "W", "i")]
    assert functions, out.stdout
    return functions


@pytest.mark.skipif(NM is None, reason="nm not found")
def test_exported_symbols_are_prefixed():
    # the runtime: every symbol pycoop_; the model library: every symbol its own prefix
    runtime = _exported(_info()["library"])
    offenders = sorted(s for s in runtime if not s.startswith("pycoop_"))
    assert not offenders, f"runtime symbols without the pycoop_ prefix: {offenders}"
    for name in ("pycoop_version", "pycoop_status_message", "pycoop_statuses", "pycoop_layout",
                 "pycoop_model_check", "pycoop_simulate"):
        assert name in runtime
    model = _exported(PLANAR.path)
    offenders = sorted(s for s in model if not s.startswith(PLANAR.prefix))
    assert not offenders, f"model library symbols without {PLANAR.prefix}: {offenders}"
    for fn in PLANAR.manifest["functions"]:
        assert fn["name"] in model and fn["name"] + "_work" in model
    assert PLANAR.prefix + "model" in model
    # no kernel inside the runtime: it reaches them through a model's table only
    assert not [s for s in runtime if s.startswith(PLANAR.prefix)]


@pytest.mark.parametrize("where", ["source tree", "installed"])
def test_dimensions_header_matches_manifest(where):
    # the generated dims header against its manifest, in the source tree and as installed
    if where == "source tree":
        header = (ROOT / "generated" / "planar" / "pycoop_planar_dims.h").read_text()
        m = json.loads((ROOT / "generated" / "planar" / "manifest.json").read_text())
    else:
        header = (Path(_info()["include_dir"]) / "pycoop_planar_dims.h").read_text()
        m = PLANAR.manifest
    defines = {k: int(v) for k, v in re.findall(r"^\s*#\s*define\s+(PYCOOP_PLANAR_N\w*)\s+(\d+)", header, re.M)}
    want = {"PYCOOP_PLANAR_N_JOINTS": m["n_joints"], "PYCOOP_PLANAR_N_TASK": m["n_task"],
                "PYCOOP_PLANAR_N_COORDINATES": m["n_coordinates"], "PYCOOP_PLANAR_N_CARRIED": m["n_carried"],
                "PYCOOP_PLANAR_N_ARMS": m["n_arms"], "PYCOOP_PLANAR_N_FORCE": m["n_force"],
            "PYCOOP_PLANAR_N_KIN": len(m["kin_names"]), "PYCOOP_PLANAR_N_THETA": len(m["theta_names"]),
            "PYCOOP_PLANAR_N_POSE": m["n_pose"]}
    assert defines == want, f"{where} dims header vs manifest"


def test_runtime_header_has_no_model_dimension():
    # the runtime is generic: no dimension of a model is #defined in its headers
    for name in ("pycoop.h", "pycoop_model.h"):
        header = (ROOT / "cbuild" / "include" / name).read_text()
        defines = re.findall(r"^\s*#\s*define\s+(\w+)", header, re.M)
        assert not [d for d in defines if re.fullmatch(r"PYCOOP_N(_\w+)?", d)], (name, defines)


@pytest.mark.parametrize("args", [["--help"], ["generate", "--help"], ["info", "--help"]],
                         ids=" ".join)
def test_cli_help(args):
    out = _run([PYCOOP, *args])
    assert out.returncode == 0, out.stderr
    assert "usage: pycoop" in out.stdout
