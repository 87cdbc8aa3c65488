#!/bin/sh
# Build and run the libFuzzer target (clang, -fsanitize=fuzzer,address,undefined).
#
#   cbuild/fuzz/run.sh [SECONDS] [JOBS]      default 60 s, 1 job; corpus in build/fuzz/corpus
#
# Needs clang (apt-get install clang) and pycoop importable (for `pycoop export-params`, which
# writes the base parameters the target mutates). Crashes are written to build/fuzz/.
# PYCOOP_FUZZ_STANDALONE=1 instead builds the self-driving variant with cc and runs N=$1 inputs.
set -eu
root=$(cd "$(dirname "$0")/../.." && pwd)
out=$root/build/fuzz
mkdir -p "$out/corpus"
seconds=${1:-60}
jobs=${2:-1}
params=$out/seed.params
python3 -m pycoop.cli export-params seed --out "$params" >/dev/null 2>&1 || pycoop export-params seed --out "$params"
sources="$root/cbuild/fuzz/fuzz_pycoop.c $root/cbuild/src/*.c $root/generated/planar/pycoop_planar_kernels.c \
  $root/generated/planar/pycoop_planar_model.c $root/cbuild/examples/params_file.c"
includes="-I$root/cbuild/include -I$root/generated/planar -I$root/cbuild/examples"
if [ "${PYCOOP_FUZZ_STANDALONE:-0}" = 1 ]; then
  ${CC:-cc} -std=c99 -O1 -g -fsanitize=address,undefined -fno-sanitize-recover=all -DPYCOOP_FUZZ_STANDALONE \
    $includes $sources -o "$out/fuzz_standalone" -lm
  exec "$out/fuzz_standalone" "$params" "$seconds" 1
fi
clang -std=c99 -O1 -g -fsanitize=fuzzer,address,undefined -fno-sanitize-recover=all $includes $sources \
  -o "$out/fuzz_pycoop" -lm
cd "$out"
PYCOOP_FUZZ_PARAMS=$params ./fuzz_pycoop -max_total_time="$seconds" -timeout=10 -rss_limit_mb=2048 \
  -jobs="$jobs" -workers="$jobs" -print_final_stats=1 corpus
