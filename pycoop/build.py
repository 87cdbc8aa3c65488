"""Compile a generated model folder into its shared library at user time, and where models live.

The flags are the strict ones the CMake build uses for the built-in model (C99, -Wall -Wextra
-pedantic -Werror, -O3, and -fno-math-errno -fno-semantic-interposition, which change code
generation, not results: sqrt inlined, CasADi's non-static helpers inlined in the shared library) and, for a spatial model (compiled on the machine that runs it),
``-march=native -ffp-contract=fast``: the CPU's own instructions (the two-UR5 closed loop about a
fifth faster) and fused multiply-adds, a · b + c rounded once (about a tenth faster again). Both
move results in the last bits only (the 12 s dual-ur5 run with and without fused multiply-adds:
q 7e-15, τ 2e-14 relative); the C controller still equals ``simulate`` bit for bit, one library
serving both. A planar model
generated at user time keeps the portable flags and equals the built-in one bit for bit. Set
``PYCOOP_NATIVE=0`` for a spatial library that runs on any CPU of its architecture (a cache
shared by different machines); the built-in planar library (CMake) is always portable. The compiler is $CC or ``cc``. The library
needs only the headers installed with pycoop (``pycoop_model.h``) and libm.

Models generated at user time go to a cache folder keyed by the content hash of what they were
generated from: ``$PYCOOP_CACHE`` if set, else ``$XDG_CACHE_HOME/pycoop`` or ``~/.cache/pycoop``,
then ``models/<hash[:16]>-<prefix>`` (built whole under a lock and checked before it loads:
``pycoop.model_cache``).
"""
import json
import os
import shutil
import subprocess
import sys
from pathlib import Path

from ._library import check_prefix, library_digest, package_folder, read_manifest

__all__ = ["cache_root", "cache_folder", "compile_model", "check_prefix", "STRICT_FLAGS",
           "NATIVE_FLAGS", "compile_flags"]

STRICT_FLAGS = ("-std=c99", "-O3", "-DNDEBUG", "-fPIC", "-Wall", "-Wextra", "-pedantic", "-Werror",
                "-fno-math-errno", "-fno-semantic-interposition")
#: Added to STRICT_FLAGS for a spatial model unless $PYCOOP_NATIVE is "0" (module docstring).
NATIVE_FLAGS = ("-march=native", "-ffp-contract=fast")


def cache_root():
    """Where user-time models are cached (see the module docstring)."""
    env = os.environ.get("PYCOOP_CACHE")
    if env:
        return Path(env)
    base = os.environ.get("XDG_CACHE_HOME") or Path.home() / ".cache"
    return Path(base) / "pycoop"


def cache_folder(digest, prefix):
    return cache_root() / "models" / f"{digest[:16]}-{prefix.rstrip('_')}"


def compile_flags(spatial=True):
    """The compiler flags of a user-time model: STRICT_FLAGS, then for a spatial model NATIVE_FLAGS
    unless $PYCOOP_NATIVE is "0" (any other value than "0" or "1" is refused, naming the variable)."""
    native = os.environ.get("PYCOOP_NATIVE", "1")
    if native not in ("0", "1"):
        raise ValueError(f"PYCOOP_NATIVE: expected 0 (portable) or 1 (this machine's CPU), got {native!r}")
    return STRICT_FLAGS + (NATIVE_FLAGS if native == "1" and spatial else ())


def compile_model(folder):
    """Compile ``folder``'s ``<prefix>kernels.c`` and ``<prefix>model.c`` into its library and
    record the library's size and SHA-256 in its manifest (``library_size``, ``library_sha256``,
    checked before every load); return the library's path. Raises RuntimeError with the
    compiler's output on failure."""
    folder = Path(folder)
    manifest_path = folder / "manifest.json"
    manifest = read_manifest(manifest_path)
    prefix = manifest["prefix"]
    suffix = ".dylib" if sys.platform == "darwin" else ".so"
    target = folder / (manifest["library"] + suffix)
    compiler = os.environ.get("CC") or shutil.which("cc") or shutil.which("gcc")
    if not compiler:
        raise RuntimeError("compiling a model needs a C compiler: none found (set $CC)")
    include = package_folder() / "include"
    spatial = bool(manifest.get("closure_iterative"))
    command = [compiler, *compile_flags(spatial), "-shared", "-I", str(include), "-I", str(folder),
               str(folder / f"{prefix}kernels.c"), str(folder / f"{prefix}model.c"), "-o", str(target) + ".tmp", "-lm"]
    proc = subprocess.run(command, capture_output=True, text=True)
    if proc.returncode:
        raise RuntimeError(f"compiling {folder} failed ({' '.join(command)}):\n{proc.stderr.strip()}")
    os.replace(str(target) + ".tmp", target)
    manifest["library_size"], manifest["library_sha256"] = library_digest(target)
    scratch = manifest_path.with_name(manifest_path.name + ".tmp")
    scratch.write_text(json.dumps(manifest, indent=2) + "\n")
    os.replace(scratch, manifest_path)
    return target
