#!/usr/bin/env bash
# Builds the libFuzzer targets (clang, CLSHADE_FUZZ=ON, separate build directory
# build-fuzz/) and runs each for a bounded time. Not part of CI.
#
#   scripts/fuzz.sh                 # every target, 60 s each
#   scripts/fuzz.sh -t 300 fuzz_scene
#   scripts/fuzz.sh --build-only
#   FUZZ_FORK=2 scripts/fuzz.sh     # 2 workers (default 1; fork mode goes on past
#                                   # crashes, timeouts and OOMs, saving each input)
#   FUZZ_FORK=0 scripts/fuzz.sh     # one process: stops at the first finding, with
#                                   # its full report in the output
#   FUZZ_FLAGS="-only_ascii=1" scripts/fuzz.sh   # extra libFuzzer flags
#
# Limits: -timeout=5 s per input, -rss_limit_mb=2048, and a single allocation over
# FUZZ_MALLOC_LIMIT_MB (default 1024) is reported at once as an OOM (a few-pixel
# G-buffer or a scene never needs that much; without it OpenEXR's huge-attribute
# allocations show up as slow timeouts under ASan).
#
# New crashing inputs (crash-*, leak-*, timeout-*, oom-*) are copied to
# tests/data/fuzz/regressions/<target>/, where tests/test_fuzz_regressions.cpp replays
# them in the normal test build (rename them after the bug; list unfixed ones in
# KNOWN_OPEN there). Reproduce and minimise one with
#   build-fuzz/tests/fuzz/<target> <file>
#   build-fuzz/tests/fuzz/<target> -minimize_crash=1 -runs=10000 -exact_artifact_path=min <file>
# The working corpus (seeds + what the fuzzer found) lives in build-fuzz/corpus/<target>;
# the seed corpora tests/data/fuzz/<scene|gbuffer|obj>/ are only read. Saved findings are
# not fed back as seeds (unfixed ones would stop every run at once).
set -euo pipefail

root=$(cd "$(dirname "$0")/.." && pwd)
build=${FUZZ_BUILD_DIR:-$root/build-fuzz}
seconds=60
build_only=0
targets=()
while (($#)); do
  case $1 in
    -t|--time) seconds=$2; shift 2 ;;
    --build-only) build_only=1; shift ;;
    -h|--help) sed -n '2,28p' "$0"; exit 0 ;;
    *) targets+=("$1"); shift ;;
  esac
done
((${#targets[@]})) || targets=(fuzz_scene fuzz_gbuffer fuzz_obj)

if [[ ! -f $build/CMakeCache.txt ]]; then
  CC=${CC:-clang} CXX=${CXX:-clang++} cmake -S "$root" -B "$build" \
    -DCMAKE_BUILD_TYPE=RelWithDebInfo -DCLSHADE_FUZZ=ON \
    -DCLSHADE_BUILD_TESTS=OFF -DCLSHADE_BUILD_BENCH=OFF -DCLSHADE_BUILD_CLI=OFF
fi
cmake --build "$build" --parallel "${FUZZ_BUILD_JOBS:-2}" --target "${targets[@]}"
((build_only)) && exit 0

# UBSan findings abort (the build uses -fno-sanitize-recover); ASan's leak checker is
# on: the parsers need no OpenCL, so PoCL's leaks never show up here.
export ASAN_OPTIONS=${ASAN_OPTIONS:-abort_on_error=1:detect_leaks=1:symbolize=1}
export UBSAN_OPTIONS=${UBSAN_OPTIONS:-print_stacktrace=1:halt_on_error=1}

status=0
for t in "${targets[@]}"; do
  case $t in
    fuzz_scene) seeds=$root/tests/data/fuzz/scene ;;
    fuzz_gbuffer) seeds=$root/tests/data/fuzz/gbuffer ;;
    fuzz_obj) seeds=$root/tests/data/fuzz/obj ;;
    *) echo "unknown target $t" >&2; exit 2 ;;
  esac
  corpus=$build/corpus/$t
  artifacts=$build/artifacts/$t
  regress=$root/tests/data/fuzz/regressions/$t
  mkdir -p "$corpus" "$artifacts/seen" "$regress"
  dict=()
  [[ -f $root/tests/fuzz/$t.dict ]] && dict=(-dict="$root/tests/fuzz/$t.dict")
  mode=()
  fork=${FUZZ_FORK:-1}
  if ((fork > 0)); then mode=(-fork="$fork" -ignore_crashes=1 -ignore_timeouts=1 -ignore_ooms=1); fi
  read -r -a extra <<< "${FUZZ_FLAGS:-}"
  echo "== $t: ${seconds}s (corpus $corpus)"
  rc=0
  (cd "$artifacts" && "$build/tests/fuzz/$t" "$corpus" "$seeds" "${dict[@]}" "${mode[@]}" \
     -max_total_time="$seconds" -timeout=5 -rss_limit_mb=2048 -malloc_limit_mb="${FUZZ_MALLOC_LIMIT_MB:-1024}" -max_len="${FUZZ_MAX_LEN:-65536}" \
     -artifact_prefix="$artifacts/" -print_final_stats=1 "${extra[@]}") || rc=$?
  found=0
  for f in "$artifacts"/crash-* "$artifacts"/leak-* "$artifacts"/timeout-* "$artifacts"/oom-*; do
    [[ -f $f ]] || continue
    # Each artifact is handed over once, then kept under artifacts/<target>/seen.
    cp -n "$f" "$regress/"
    mv -f "$f" "$artifacts/seen/"
    found=1
    echo "   new finding: $regress/$(basename "$f")"
  done
  if ((rc != 0 || found)); then status=1; fi
done
exit $status
