#!/usr/bin/env bash
# Runs the clshade benchmarks (full mode), draws the plots and stamps each results file
# with the date, CPU and load of its run (OUT_DIR/stamps.json, which
# bench/performance_tables.py reads when it writes docs/performance.md). Builds nothing:
#   cmake -S . -B build-bench -DCMAKE_BUILD_TYPE=Release -DCLSHADE_BUILD_TESTS=OFF
#   cmake --build build-bench -j2 --target bench_throughput bench_precision bench_specialise bench_shadows bench_coverage bench_outputs
# (bench_outputs runs the CLI, so keep CLSHADE_BUILD_CLI on.)
# Usage: bench/run_all.sh [BUILD_DIR] [OUT_DIR] [extra args, e.g. --quick]
# (defaults build-bench and bench/results, relative to the repository root). Then:
#   python3 bench/performance_tables.py [OUT_DIR]
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
build="${1:-$root/build-bench}"
out="${2:-$root/bench/results}"
shift $(( $# > 2 ? 2 : $# ))
mkdir -p "$out"
benches=(bench_throughput bench_precision bench_specialise bench_shadows bench_coverage bench_outputs)
for b in "${benches[@]}"; do
  exe="$build/bench/$b"
  if [[ ! -x "$exe" ]]; then
    echo "run_all.sh: $exe not built (see the cmake lines at the top of this script)" >&2
    exit 1
  fi
done
start=$(date +%s)
# stamp FILE...: records each results file's run (date, CPU, load average) in stamps.json.
stamp() {
  python3 - "$out/stamps.json" "$@" <<'PY'
import json, os, platform, sys, time
path, files = sys.argv[1], sys.argv[2:]
stamps = json.load(open(path)) if os.path.exists(path) else {}
cpu = next((l.split(":", 1)[1].strip() for l in open("/proc/cpuinfo") if l.startswith("model name")),
           platform.processor())
for f in files:
    stamps[os.path.basename(f)] = {"date": time.strftime("%Y-%m-%dT%H:%M:%S+00:00", time.gmtime()),
                                   "cpu": "%s, %d CPUs" % (cpu, os.cpu_count()),
                                   "load": "%.1f" % os.getloadavg()[0]}
json.dump(stamps, open(path, "w"), indent=1, sort_keys=True)
PY
}
for b in "${benches[@]}"; do
  echo "=== $b $* (out: $out)"
  marker=$(mktemp)
  "$build/bench/$b" --out "$out" "$@" 2>&1 | tee "$out/$b.log"
  mapfile -t written < <(find "$out" -maxdepth 1 -name '*.md' -newer "$marker")
  [ ${#written[@]} -eq 0 ] || stamp "${written[@]}"
  rm -f "$marker"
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
