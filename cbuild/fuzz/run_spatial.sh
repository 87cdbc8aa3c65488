#!/bin/sh
# Build and run the spatial random driver (cbuild/fuzz/fuzz_spatial.c) with ASan + UBSan on the
# built-in dual-ur5 scenario's model library (generated into the cache on first use).
#
#   cbuild/fuzz/run_spatial.sh [CALLS] [SEED] [SKIP]     default 10000000 calls, seed 1, skip ""
#
# Needs a C compiler with the sanitizers (gcc or clang) and pycoop importable (`pycoop
# export-params dual-ur5` writes the parameters, and names the model library whose generated C
# is compiled in). SKIP: the fault classes left unjudged (fuzz_spatial.c); "" judges them all.
# KERNEL_CFLAGS (default -O1) builds the generated kernels; -O0 compiles in seconds, runs slower.
set -eu
root=$(cd "$(dirname "$0")/../.." && pwd)
out=$root/build/fuzz
mkdir -p "$out"
calls=${1:-10000000}
seed=${2:-1}
skip=${3-}
params=$out/dual-ur5.params
python3 -m pycoop.cli export-params dual-ur5 --out "$params" >/dev/null
library=$(sed -n 's/^# model library: //p' "$params")
prefix=$(sed -n 's/^model [^ ]* [^ ]* \([A-Za-z0-9_]*\)$/\1/p' "$params")
models=$(dirname "$library")
cc=${CC:-cc}
flags="-std=c99 -g -fsanitize=address,undefined -fno-sanitize-recover=all -I$root/cbuild/include -I$root/cbuild/examples -I$models"
$cc $flags ${KERNEL_CFLAGS:--O1} -c "$models/${prefix}kernels.c" -o "$out/spatial_kernels.o"
$cc $flags -O1 -Wall -Wextra -pedantic -Werror -DPYCOOP_FUZZ_MODEL="${prefix}model" "$root/cbuild/fuzz/fuzz_spatial.c" \
  "$root"/cbuild/src/*.c "$root/cbuild/examples/params_file.c" "$models/${prefix}model.c" "$out/spatial_kernels.o" \
  -o "$out/fuzz_spatial" -lm
exec nice "$out/fuzz_spatial" "$params" "$calls" "$seed" "$skip"
