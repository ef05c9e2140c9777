#!/usr/bin/env bash
# Runs the clshade benchmarks (full mode) and draws the plots. Builds nothing:
#   cmake -S . -B build-bench -DCMAKE_BUILD_TYPE=Release -DCLSHADE_BUILD_TESTS=OFF -DCLSHADE_BUILD_CLI=OFF
#   cmake --build build-bench -j2 --target bench_throughput bench_precision bench_specialise bench_shadows bench_coverage
# Usage: bench/run_all.sh [BUILD_DIR] [OUT_DIR] [extra args, e.g. --quick]
# (defaults build-bench and bench/results, relative to the repository root).
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
build="${1:-$root/build-bench}"
out="${2:-$root/bench/results}"
shift $(( $# > 2 ? 2 : $# ))
mkdir -p "$out"
for b in bench_throughput bench_precision bench_specialise bench_shadows bench_coverage; do
  exe="$build/bench/$b"
  if [[ ! -x "$exe" ]]; then
    echo "run_all.sh: $exe not built (see the cmake lines at the top of this script)" >&2
    exit 1
  fi
done
start=$(date +%s)
for b in bench_throughput bench_precision bench_specialise bench_shadows bench_coverage; do
  echo "=== $b $* (out: $out)"
  "$build/bench/$b" --out "$out" "$@" 2>&1 | tee "$out/$b.log"
done
if command -v gnuplot >/dev/null; then
  for gp in precision.gp throughput.gp shadows.gp; do
    [[ -f "$out/$gp" ]] && (cd "$out" && gnuplot "$gp")
  done
  echo "plots: $out/precision.png $out/throughput_scaling.png $out/shadows.png"
else
  echo "gnuplot not found: plots not drawn (scripts in $out/*.gp)"
fi
echo "run_all.sh: done in $(( $(date +%s) - start )) s; results in $out"
