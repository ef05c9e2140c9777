#!/usr/bin/env bash
# Before/after in one run: the benchmarks of two builds (a baseline commit's and the
# current tree's), alternated rep by rep (ABBA: base, current, current, base, ...) so
# that other load and the machine's drift fall on both alike. Each rep runs
#   bench_throughput --vs-hand --vs-s 32 --vs-lights 1,8,64   the kernel at 1, 8, 64 lights
#   bench_shadows --quick                                     the shadow build, exact and fast
#   bench_outputs --quick                                     the batch against the I/O floor
# into WORK/<side>/<rep>/, then bench/before_after.py writes OUT_DIR/before_after.{json,md}
# (medians over the reps of each rep's own median, and their spread), which
# bench/performance_tables.py puts into docs/performance.md.
# Usage: bench/before_after.sh BASE_BUILD CURRENT_BUILD [REPS] [OUT_DIR] [WORK]
#   (REPS default 4; OUT_DIR default bench/results; WORK default a temporary directory)
# BENCHES="shadows throughput" restricts the set. Builds nothing: each build needs
# -DCLSHADE_BUILD_BENCH=ON and its bench_throughput, bench_shadows, bench_outputs and CLI.
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
base=$(cd "$1" && pwd)
cur=$(cd "$2" && pwd)
reps=${3:-4}
out=${4:-$root/bench/results}
work=${5:-$(mktemp -d /tmp/before_after.XXXXXX)}
benches=(${BENCHES:-throughput shadows outputs})
mkdir -p "$out" "$work"
for b in "$base" "$cur"; do
  for n in "${benches[@]}"; do
    [[ -x "$b/bench/bench_$n" ]] || { echo "before_after.sh: $b/bench/bench_$n not built" >&2; exit 1; }
  done
done
args_of() {
  case $1 in
    throughput) echo "--vs-hand --vs-s 32 --vs-lights 1,8,64" ;;
    *) echo "--quick" ;;
  esac
}
run_side() { # side build rep
  local d="$work/$1/$3"
  mkdir -p "$d"
  for n in "${benches[@]}"; do
    echo "== rep $3 $1 bench_$n (load $(cut -d' ' -f1 /proc/loadavg))"
    # shellcheck disable=SC2046
    "$2/bench/bench_$n" $(args_of "$n") --out "$d" > "$d/bench_$n.log" 2>&1 ||
      { echo "before_after.sh: bench_$n failed (see $d/bench_$n.log)" >&2; exit 1; }
  done
}
{
  echo "base=$base ($(git -C "$base/.." rev-parse --short HEAD 2>/dev/null || echo '?'))"
  echo "current=$cur ($(git -C "$cur/.." rev-parse --short HEAD 2>/dev/null || echo '?'))"
  echo "reps=$reps start=$(date -u +%Y-%m-%dT%H:%M:%S+00:00) load=$(cut -d' ' -f1 /proc/loadavg)"
} > "$work/run.txt"
for ((r = 1; r <= reps; ++r)); do
  if (( r % 2 )); then run_side base "$base" "$r"; run_side current "$cur" "$r"
  else run_side current "$cur" "$r"; run_side base "$base" "$r"; fi
done
echo "end=$(date -u +%Y-%m-%dT%H:%M:%S+00:00) load=$(cut -d' ' -f1 /proc/loadavg)" >> "$work/run.txt"
python3 "$root/bench/before_after.py" "$work" "$out"
