"""pycoop_rt_loop and the params reader under hostile arguments and files; --duration is simulated
seconds whatever --rate is; the params file's model library checked before it is loaded."""
import shutil
import subprocess
from pathlib import Path

import pytest

from pycoop import _abi
from pycoop.params_file import write_params

ROOT = Path(__file__).resolve().parents[1]


@pytest.fixture(scope="module")
def rt_loop(tmp_path_factory):
    cmake = shutil.which("cmake")
    if cmake is None:
        pytest.skip("cmake not found")
    build = tmp_path_factory.mktemp("rt_build")
    for cmd in ([cmake, "-S", ROOT, "-B", build, "-DCMAKE_BUILD_TYPE=Release"],
                [cmake, "--build", build, "--target", "pycoop_rt_loop"]):
        proc = subprocess.run([str(c) for c in cmd], capture_output=True, text=True)
        assert proc.returncode == 0, proc.stderr[-3000:]
    return build / "cbuild" / "examples" / "pycoop_rt_loop"


@pytest.fixture(scope="module")
def params(tmp_path_factory):
    return write_params("seed", tmp_path_factory.mktemp("rt_params") / "seed.params")


def _run(*args):
    return subprocess.run([str(a) for a in args], capture_output=True, text=True, timeout=120)


@pytest.mark.parametrize("args, message", [
    (["--duration", "1e11", "--rate", "1e11"], "bad --rate"),
    (["--rate", "1e-11"], "bad --rate"),
    (["--duration", "1e11"], "more than 10000000"),
])
def test_hostile_arguments_exit_2_before_any_cast(rt_loop, params, args, message):
    proc = _run(rt_loop, params, "--no-sleep", *args)
    assert proc.returncode == 2 and message in proc.stderr, proc.stderr


def test_duration_is_simulated_seconds_whatever_the_rate(rt_loop, params):
    # h = 1 ms in the seed's params: 0.2 simulated seconds are 201 ticks at any loop rate
    for rate in ("1000", "4000"):
        proc = _run(rt_loop, params, "--no-sleep", "--no-rt", "--rate", rate, "--duration", "0.2")
        assert proc.returncode == 0, proc.stdout + proc.stderr
        assert "running 201 ticks" in proc.stdout and "(0.2 s simulated)" in proc.stdout


def test_init_error_names_the_field(rt_loop, params, tmp_path):
    bad = tmp_path / "bad.params"
    bad.write_text("".join(("controller.gamma -5\n" if line.startswith("controller.gamma ") else line)
                           for line in params.read_text().splitlines(keepends=True)))
    proc = _run(rt_loop, bad, "--no-sleep", "--duration", "0.01")
    assert proc.returncode == 1 and "controller.gamma: expected >= 0, got -5" in proc.stdout, proc.stdout


def test_reader_accepts_a_4095_character_line_and_names_a_nul_byte(rt_loop, params, tmp_path):
    text = params.read_text()
    long_comment = "#" + "x" * 4094 + "\n"                 # exactly the documented 4095 characters
    ok = tmp_path / "long.params"
    ok.write_text(long_comment + text)
    proc = _run(rt_loop, ok, "--no-sleep", "--duration", "0.01")
    assert proc.returncode == 0, proc.stdout + proc.stderr
    too_long = tmp_path / "too_long.params"
    too_long.write_text("#" + long_comment + text)
    proc = _run(rt_loop, too_long, "--no-sleep", "--duration", "0.01")
    assert proc.returncode == 2 and "longer than 4095 characters" in proc.stderr
    nul = tmp_path / "nul.params"
    nul.write_bytes(b"# a\x00b\n" + text.encode())
    proc = _run(rt_loop, nul, "--no-sleep", "--duration", "0.01")
    assert proc.returncode == 2 and "NUL byte" in proc.stderr, proc.stderr


# --------------------------------------------------------------------------- the model library a params file names
def _library_of(params):
    """The model library a params file was written for (its '# model library:' comment)."""
    line = next(t for t in params.read_text().splitlines() if t.startswith("# model library: "))
    return Path(line.split(": ", 1)[1])


def test_params_file_records_the_library_size_and_sha256(params):
    import hashlib
    data = _library_of(params).read_bytes()
    line = next(t for t in params.read_text().splitlines() if t.startswith("library "))
    # reference: hashlib over the file's bytes, read here
    assert line.split() == ["library", str(len(data)), hashlib.sha256(data).hexdigest()]


@pytest.mark.parametrize("damage", ["none", "truncated", "emptied", "one bit"])
def test_model_library_is_checked_before_it_is_loaded(rt_loop, params, tmp_path, damage):
    """--model with a truncated library killed the loop with SIGBUS: its size and SHA-256 are
    checked against the params file's 'library' line first (and an intact copy runs)."""
    library = tmp_path / _library_of(params).name
    shutil.copyfile(_library_of(params), library)
    data = library.read_bytes()
    if damage == "truncated":
        library.write_bytes(data[:len(data) // 2])
    elif damage == "emptied":
        library.write_bytes(b"")
    elif damage == "one bit":
        library.write_bytes(data[:100] + bytes([data[100] ^ 1]) + data[101:])
    proc = _run(rt_loop, params, "--model", library, "--no-sleep", "--duration", "0.01")
    if damage == "none":
        assert proc.returncode == 0, proc.stdout + proc.stderr
        return
    assert proc.returncode == 2, (proc.returncode, proc.stderr)
    assert f"--model {library}: {len(library.read_bytes())} bytes, SHA-256" in proc.stderr, proc.stderr
    assert f"was written for a library of {len(data)} bytes" in proc.stderr


@pytest.mark.parametrize("line, message", [
    ("library 12 abc", "expected 'library BYTES SHA256'"),
    ("library 12 " + "0" * 64 + " extra", "expected 'library BYTES SHA256'"),
    (None, "field 'library' is missing"),
])
def test_malformed_library_line_is_refused(rt_loop, params, tmp_path, line, message):
    bad = tmp_path / "bad.params"
    lines = [t for t in params.read_text().splitlines() if not t.startswith("library ")]
    bad.write_text("\n".join(lines + ([line] if line else [])) + "\n")
    proc = _run(rt_loop, bad, "--no-sleep", "--duration", "0.01")
    assert proc.returncode == 2 and message in proc.stderr, proc.stderr


@pytest.mark.parametrize("field, extra", [("controller.period", "0.0005 0.25 garbage"),
                                          ("controller.kp", " ".join(["1.0"] * (_abi.MAX_FORCE + 1))),
                                          ("x0", " ".join(["0.1"] * 7))])
def test_extra_values_on_a_line_are_refused(rt_loop, params, tmp_path, field, extra):
    """A field with more values than it has elements was read up to its count and ran."""
    bad = tmp_path / "extra.params"
    bad.write_text("".join((f"{field} {extra}\n" if t.split(" ", 1)[0] == field else t)
                           for t in params.read_text().splitlines(keepends=True)))
    proc = _run(rt_loop, bad, "--no-sleep", "--duration", "0.01")
    assert proc.returncode == 2, proc.stdout + proc.stderr
    assert f"field '{field}' needs" in proc.stderr and "got more than" in proc.stderr, proc.stderr


SHA256_MAIN = r"""
#include <stdio.h>
#include "sha256.h"
int main(int argc, char **argv)
{
    long n;
    char hex[65];
    int i;
    for (i = 1; i < argc; ++i) {
        if (pycoop_sha256_file(argv[i], &n, hex)) return 1;
        printf("%s %ld\n", hex, n);
    }
    return 0;
}
"""


def test_c_sha256_equals_hashlib_at_every_padding_case(tmp_path):
    """cbuild/examples/sha256.c against Python's hashlib (the reference) on sizes around the
    64-byte block and its 56-byte padding boundary, compiled with the strict flags."""
    import hashlib
    import numpy as np
    cc = shutil.which("cc") or shutil.which("gcc")
    if cc is None:
        pytest.skip("no C compiler")
    (tmp_path / "main.c").write_text(SHA256_MAIN)
    exe = tmp_path / "sha256"
    examples = ROOT / "cbuild" / "examples"
    proc = _run(cc, "-std=c99", "-Wall", "-Wextra", "-pedantic", "-Werror", f"-I{examples}", tmp_path / "main.c",
                examples / "sha256.c", "-o", exe)
    assert proc.returncode == 0, proc.stderr
    rng = np.random.default_rng(5)
    files = []
    for size in (0, 1, 55, 56, 57, 63, 64, 65, 119, 120, 128, 100_000):
        path = tmp_path / f"data{size}"
        path.write_bytes(rng.integers(0, 256, size, dtype=np.uint8).tobytes())
        files.append(path)
    proc = _run(exe, *files)
    assert proc.returncode == 0, proc.stderr
    got = [line.split() for line in proc.stdout.splitlines()]
    assert got == [[hashlib.sha256(p.read_bytes()).hexdigest(), str(p.stat().st_size)] for p in files]
