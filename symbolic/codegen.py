"""Write ``generated/`` from the symbolic functions: C source, header and manifest.

Deterministic: the same symbolic sources and CasADi version give byte-identical files.
"""
import hashlib
import json
import re
import tempfile
from pathlib import Path

import casadi as ca

from . import kernels, layout

CASADI_VERSION = "3.8.2"
BASENAME = "pycoop_model"
SOURCE_DIR = Path(__file__).resolve().parent


def source_hash():
    """SHA-256 over the symbolic sources (sorted by name) and the CasADi version."""
    digest = hashlib.sha256(CASADI_VERSION.encode())
    for path in sorted(SOURCE_DIR.glob("*.py")):
        digest.update(path.name.encode())
        digest.update(path.read_bytes())
    return digest.hexdigest()


def _signature(function):
    def port(names, sizes):
        return [{"name": nm, "shape": list(sz)} for nm, sz in zip(names, sizes)]
    return {
        "name": function.name(),
        "inputs": port(function.name_in(), [function.size_in(i) for i in range(function.n_in())]),
        "outputs": port(function.name_out(), [function.size_out(i) for i in range(function.n_out())]),
        "instructions": int(function.n_instructions()),
    }


_UNUSED = [
    # CasADi's entry points take arguments some functions never read; marking them
    # keeps -Wall -Wextra -Werror true without touching the compiler flags.
    (re.compile(r"(static int casadi_f\d+\(const casadi_real\*\* arg, casadi_real\*\* res, "
                r"casadi_int\* iw, casadi_real\* w, int mem\) \{\n)"),
     r"\1  (void)arg; (void)res; (void)iw; (void)w; (void)mem;\n"),
    (re.compile(r"(void \w+_release\(int mem\) \{\n)"), r"\1  (void)mem;\n"),
]


def _mark_unused(text):
    for pattern, replacement in _UNUSED:
        text = pattern.sub(replacement, text)
    return text


def render(functions=None):
    """Return {file name: text} of everything ``generated/`` holds."""
    if ca.__version__ != CASADI_VERSION:
        raise RuntimeError(f"casadi=={CASADI_VERSION} is pinned (its version is written into every "
                           f"generated file); this environment has {ca.__version__}")
    functions = kernels.build() if functions is None else functions
    gen = ca.CodeGenerator(BASENAME + ".c", {"with_header": True, "casadi_int": "int",
                                              "verbose": False, "mex": False})
    for function in functions:
        gen.add(function)
    files = {}
    # CasADi writes the files itself; render into a scratch directory and read them back.
    with tempfile.TemporaryDirectory() as tmp:
        gen.generate(tmp + "/")
        for name in (BASENAME + ".c", BASENAME + ".h"):
            files[name] = Path(tmp, name).read_text()
    files[BASENAME + ".c"] = _mark_unused(files[BASENAME + ".c"])
    digest = source_hash()
    manifest = {
        "generator": "pycoop generate",
        "casadi_version": CASADI_VERSION,
        "source_hash": digest,
        "prefix": kernels.PREFIX,
        "n": layout.N_JOINTS,
        "kin_names": list(layout.KIN_NAMES),
        "theta_names": list(layout.THETA_NAMES),
        "functions": [_signature(f) for f in functions],
    }
    files["manifest.json"] = json.dumps(manifest, indent=2) + "\n"
    files[BASENAME + "_info.c"] = (
        "/* Written by pycoop generate; do not edit. */\n"
        f'const char *pycoop_model_hash(void) {{ return "{digest}"; }}\n')
    return files


def write(out_dir):
    """Write the rendered files into ``out_dir``; return their names."""
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    files = render()
    for name, text in files.items():
        (out_dir / name).write_text(text)
    return sorted(files)


def check(out_dir):
    """Names of files in ``out_dir`` that differ from what ``render`` gives (empty: current)."""
    out_dir = Path(out_dir)
    stale = []
    for name, text in render().items():
        path = out_dir / name
        if not path.exists() or path.read_text() != text:
            stale.append(name)
    return stale
