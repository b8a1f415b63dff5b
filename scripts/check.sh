#!/usr/bin/env bash
# Sanitizer and fuzz runs.
#   bash scripts/check.sh asan          the whole test suite built with ASan + UBSan
#   bash scripts/check.sh tsan          the threaded tests and a concurrent-render stress under TSan
#   bash scripts/check.sh fuzz SECONDS  every reader's libFuzzer target for SECONDS each,
#                                       seeded from fuzz/corpus/<reader>/ (clang, ASan + UBSan)
# Each mode builds in its own folder (build-asan, build-tsan, build-fuzz) and
# exits non-zero on any finding. Run scripts/setup.sh first (packages).
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/.."
mode=${1:-}
jobs=$(nproc)

configure() {  # folder, extra cmake arguments...
  local dir=$1
  shift
  # No Python module: an instrumented extension cannot load into a plain interpreter.
  cmake -S . -B "$dir" -DCMAKE_BUILD_TYPE=RelWithDebInfo -DTETCAST_BUILD_BENCH=OFF -DTETCAST_BUILD_PYTHON=OFF "$@" >/dev/null
}

case "$mode" in
  asan)
    configure build-asan \
      -DCMAKE_CXX_FLAGS="-fsanitize=address,undefined -fno-sanitize-recover=undefined -fno-omit-frame-pointer"
    cmake --build build-asan -j"$jobs"
    # The installed-package example links a plain (uninstrumented) program.
    ASAN_OPTIONS=detect_leaks=1:abort_on_error=1 UBSAN_OPTIONS=print_stacktrace=1 \
      ctest --test-dir build-asan --output-on-failure -j"$jobs" -E installed_package_example
    ;;
  tsan)
    configure build-tsan -DCMAKE_CXX_FLAGS="-fsanitize=thread -fno-omit-frame-pointer"
    cmake --build build-tsan -j"$jobs"
    TSAN_OPTIONS="halt_on_error=1 suppressions=$PWD/scripts/tsan.supp" \
      ctest --test-dir build-tsan --output-on-failure -j"$jobs" \
      -R 'Thread|Concurrent|Parallel|Render\.|Packets?\.'
    ;;
  fuzz)
    seconds=${2:-60}
    CXX=clang++ CC=clang configure build-fuzz -DTETCAST_BUILD_FUZZ=ON -DTETCAST_BUILD_TESTS=OFF \
      -DCMAKE_CXX_FLAGS="-fsanitize=address,undefined,fuzzer-no-link -fno-sanitize-recover=undefined"
    cmake --build build-fuzz -j"$jobs" --target $(cd fuzz && ls fuzz_*.cpp | sed 's/\.cpp$//')
    for source in fuzz/fuzz_*.cpp; do
      name=$(basename "$source" .cpp)
      corpus=build-fuzz/corpus/${name#fuzz_}
      mkdir -p "$corpus"
      cp -r "fuzz/corpus/${name#fuzz_}/." "$corpus/" 2>/dev/null || true
      echo "check.sh: $name for ${seconds}s"
      ASAN_OPTIONS=detect_leaks=1 "build-fuzz/fuzz/$name" -max_total_time="$seconds" -rss_limit_mb=4096 \
        -timeout=20 -print_final_stats=1 -artifact_prefix="build-fuzz/$name-" "$corpus" 2>&1 |
        grep -E "^(#[0-9]+ +DONE|==[0-9]+==ERROR|SUMMARY|stat::number_of_executed_units|stat::peak_rss)" || true
      if ls "build-fuzz/$name-"* >/dev/null 2>&1; then
        echo "check.sh: $name found a failing input: $(ls build-fuzz/$name-*)" >&2
        exit 1
      fi
    done
    ;;
  *)
    echo "usage: bash scripts/check.sh asan | tsan | fuzz SECONDS" >&2
    exit 2
    ;;
esac
echo "check.sh: $mode passed"
