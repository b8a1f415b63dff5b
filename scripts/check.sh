#!/usr/bin/env bash
# Sanitizer and fuzz runs.
#   bash scripts/check.sh asan          the C++ test suite built with ASan + UBSan (clang, -O1)
#   bash scripts/check.sh tsan          the threaded tests and the concurrent-render stress under TSan
#   bash scripts/check.sh fuzz SECONDS  every libFuzzer target for SECONDS each, seeded from
#                                       fuzz/corpus/<target>/ (the asan build's library)
#   bash scripts/check.sh arm64         cross-builds for arm64 (the NEON kernels) and runs the
#                                       core tests under qemu-aarch64; installs what it needs
#                                       (as root: the cross compiler, qemu, arm64 libraries)
# asan and fuzz share one build folder (build-asan: the library is compiled
# once, with ASan, UBSan and the fuzzer's coverage); tsan has build-tsan.
# Each mode exits non-zero on any finding. Run scripts/setup.sh first (packages).
# TETCAST_CHECK_JOBS sets the build and test parallelism (default: the cores).
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/.."
mode=${1:-}
jobs=${TETCAST_CHECK_JOBS:-$(nproc)}

# The tests worth instrumenting: readers, splitting, connectivity, walking,
# rendering, the memory limits, the command line, verify. Left out (they run
# in the plain suite): the sample files through the command line and the
# first image (their time is 512 x 512 renders in instrumented processes),
# the comparisons with VTK's renderer and with Embree's visibility, the
# benchmarks and the Python module (an instrumented extension cannot load
# into a plain interpreter).
asan_tests=(
  test_bad_input test_cameras test_connectivity test_convert test_edge_function test_exodus_reader
  test_gmsh_reader test_hostile test_integrators test_legacy_vtk_reader test_memory_limits
  test_packets test_plot3d_multiblock test_readers test_render test_soak test_stress
  test_tetgen_reader test_tetrahedralize test_verify test_vtk_xml_reader test_walk_bruteforce
)
# Within them, the cases whose time is size, not new code paths: the Blunt
# Fin renders of every instruction set, the sample files' round trips
# through the command line, every encoding of SPX.
asan_exclude='*BluntFin*:Files/ConvertRoundTrip.*:*EveryEncodingOfSpx*'
# The threaded ones: every test of these whose name says threads, and the stress.
tsan_tests=(test_render test_packets test_connectivity test_stress)
tsan_filter='Thread|Concurrent|Stress'

# arm64: the core tests, run under qemu (about 10-30 times slower than
# native). Left out: the cases whose time is size (the datasets' renders);
# those that write images (no OpenImageIO for arm64 beside the amd64 one,
# see below); and those that run the command line (an arm64 program, which
# a test's shell cannot start without binfmt_misc; the other programs the
# tests run, Python and Gmsh, are the host's).
arm64_tests=(
  test_packets test_isa test_integrators test_render test_walk_bruteforce test_edge_function
  test_connectivity test_cameras test_readers test_legacy_vtk_reader test_vtk_xml_reader
  test_gmsh_reader test_tetgen_reader test_plot3d_multiblock test_tetrahedralize test_shading
)
arm64_exclude='*BluntFin*:*Combustion*:*Dataset*:*Soak*:ImageOutput.*:CommandLine.*'
arm64_exclude+=':CameraCli.*:PacketDispatch.CommandLine*:Connectivity.PaperTable1'
arm64_exclude+=':GmshReader.UnknownTypesAreCountedWhenNothingIsLeftOrPreparingFails'  # (its last part runs the command line)
# (and one of the slowest under qemu, whose subject, the point numbering,
# does not depend on the instruction set: the axis-aligned views themselves run)
arm64_exclude+=':*AxisAlignedViewsAnyPointNumbering*'
# The arm64 packages that install beside the amd64 ones. Left out, because
# installing them would remove the amd64 packages (they are not
# Multi-Arch: same): libopenimageio-dev (image output) and libexodusii-dev /
# libnetcdf-dev (the Exodus reader); the build goes without them.
arm64_packages=(
  g++-aarch64-linux-gnu qemu-user-static
  libtbb-dev:arm64 libgtest-dev:arm64 libembree-dev:arm64 libpugixml-dev:arm64 zlib1g-dev:arm64
  liblzma-dev:arm64 liblz4-dev:arm64 libb64-dev:arm64 libdeflate-dev:arm64
)

install_arm64_packages() {
  local missing=() p
  for p in "${arm64_packages[@]}"; do
    [[ $(dpkg-query -W -f='${Status}' "$p" 2>/dev/null || true) == "install ok installed" ]] || missing+=("$p")
  done
  ((${#missing[@]})) || return 0
  if ((EUID != 0)); then
    echo "check.sh: missing packages: ${missing[*]}; run as root to install them" >&2
    exit 1
  fi
  echo "check.sh: installing ${missing[*]}"
  dpkg --add-architecture arm64
  export DEBIAN_FRONTEND=noninteractive
  apt-get update -q
  apt-get install -y -q --no-install-recommends "${missing[@]}"
}

fuzz_targets() { (cd fuzz && ls fuzz_*.cpp | sed 's/\.cpp$//'); }

# -O1: the sanitizers' reports stay exact and the build is about half as
# long as at -O2; assertions stay on.
configure_asan() {
  CXX=clang++ CC=clang cmake -S . -B build-asan -DCMAKE_BUILD_TYPE=RelWithDebInfo \
    -DTETCAST_BUILD_BENCH=OFF -DTETCAST_BUILD_PYTHON=OFF -DTETCAST_BUILD_FUZZ=ON -DTETCAST_BUILD_TESTS=ON \
    -DCMAKE_CXX_FLAGS_RELWITHDEBINFO="-O1 -g1" \
    -DCMAKE_CXX_FLAGS="-fsanitize=address,undefined,fuzzer-no-link -fno-sanitize-recover=undefined -fno-omit-frame-pointer" \
    >/dev/null
}

seconds_since() { echo $(($(date +%s) - $1)); }

case "$mode" in
  asan)
    start=$(date +%s)
    configure_asan
    cmake --build build-asan -j"$jobs" --target tetcast_cli "${asan_tests[@]}"
    echo "check.sh: asan build $(seconds_since "$start") s"
    start=$(date +%s)
    # One process per test executable (an instrumented process takes seconds
    # to start; ctest would start one per test), two at a time. An
    # allocation that cannot be served throws std::bad_alloc, as without
    # ASan (allocator_may_return_null), for the memory-limit tests.
    export ASAN_OPTIONS=detect_leaks=1:abort_on_error=1:allocator_may_return_null=1
    export UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1
    mkdir -p build-asan/logs
    run_one() {
      if (cd build-asan/tests && "./$1" --gtest_filter="-$asan_exclude" >"../logs/$1.log" 2>&1); then
        echo "check.sh: $1 passed ($(grep -Eo '[0-9]+ tests? from [0-9]+ test suites? ran' "build-asan/logs/$1.log"))"
      else
        echo "check.sh: $1 FAILED (build-asan/logs/$1.log):" >&2
        grep -E "FAILED|ERROR|runtime error|SUMMARY" "build-asan/logs/$1.log" | head -20 >&2
        return 1
      fi
    }
    export -f run_one
    export asan_exclude
    printf '%s\n' "${asan_tests[@]}" | xargs -P "$jobs" -I{} bash -c 'run_one {}'
    echo "check.sh: asan tests $(seconds_since "$start") s"
    ;;
  tsan)
    start=$(date +%s)
    CXX=clang++ CC=clang cmake -S . -B build-tsan -DCMAKE_BUILD_TYPE=RelWithDebInfo \
      -DTETCAST_BUILD_BENCH=OFF -DTETCAST_BUILD_PYTHON=OFF -DCMAKE_CXX_FLAGS_RELWITHDEBINFO="-O1 -g1" \
      -DCMAKE_CXX_FLAGS="-fsanitize=thread -fno-omit-frame-pointer" >/dev/null
    cmake --build build-tsan -j"$jobs" --target "${tsan_tests[@]}"
    echo "check.sh: tsan build $(seconds_since "$start") s"
    start=$(date +%s)
    # 1. Renders on one prepared mesh from 8 threads, each render on its own
    # thread only (threads = 1: no pool thread is involved): every access is
    # seen by TSan, so this runs without any suppression.
    TSAN_OPTIONS="halt_on_error=1:second_deadlock_stack=1" TETCAST_STRESS_RENDERS=800 \
      build-tsan/tests/test_stress --gtest_filter='Stress.*SerialRenders*'
    # 2. The tests that render in TBB's pool. libtbb is not instrumented: its
    # hand-offs between pool threads are invisible to TSan, so reports whose
    # stacks run through libtbb are suppressed (scripts/tsan.supp). Races
    # between tetcast's own threads stay reported.
    TSAN_OPTIONS="halt_on_error=1:suppressions=$PWD/scripts/tsan.supp" TETCAST_STRESS_RENDERS=400 \
      ctest --test-dir build-tsan --output-on-failure -j"$jobs" -R "$tsan_filter" -E '_NOT_BUILT'
    echo "check.sh: tsan tests $(seconds_since "$start") s"
    ;;
  fuzz)
    seconds=${2:-60}
    start=$(date +%s)
    configure_asan
    mapfile -t targets < <(fuzz_targets)
    cmake --build build-asan -j"$jobs" --target "${targets[@]}"
    echo "check.sh: fuzz build $(seconds_since "$start") s"
    for name in "${targets[@]}"; do
      corpus=build-asan/corpus/${name#fuzz_}
      mkdir -p "$corpus"
      cp -r "fuzz/corpus/${name#fuzz_}/." "$corpus/" 2>/dev/null || true
      rm -f "build-asan/$name-"*
      echo "check.sh: $name for ${seconds}s"
      ASAN_OPTIONS=detect_leaks=1 "build-asan/fuzz/$name" -max_total_time="$seconds" -rss_limit_mb=4096 \
        -timeout=20 -print_final_stats=1 -artifact_prefix="build-asan/$name-" "$corpus" 2>&1 |
        grep -E "^(#[0-9]+ +DONE|==[0-9]+==ERROR|SUMMARY|stat::number_of_executed_units|stat::peak_rss)" || true
      if ls "build-asan/$name-"* >/dev/null 2>&1; then
        echo "check.sh: $name found a failing input: $(ls build-asan/$name-*)" >&2
        exit 1
      fi
    done
    ;;
  arm64)
    start=$(date +%s)
    install_arm64_packages
    echo "check.sh: arm64 packages $(seconds_since "$start") s"
    start=$(date +%s)
    # Tests are listed when ctest runs (PRE_TEST), not run under qemu at build time.
    cmake -S . -B build-arm64 -DCMAKE_BUILD_TYPE=Release \
      -DCMAKE_TOOLCHAIN_FILE="$PWD/cmake/aarch64-linux-gnu.cmake" \
      -DTETCAST_WITH_OPENIMAGEIO=OFF -DTETCAST_WITH_EXODUS=OFF -DTETCAST_BUILD_BENCH=OFF \
      -DTETCAST_BUILD_PYTHON=OFF -DTETCAST_BUILD_VTK=OFF -DTETCAST_BUILD_PARAVIEW=OFF \
      -DCMAKE_GTEST_DISCOVER_TESTS_DISCOVERY_MODE=PRE_TEST >/dev/null
    cmake --build build-arm64 -j"$jobs" --target tetcast_cli "${arm64_tests[@]}"
    readelf -h build-arm64/tests/test_packets | grep -q "Machine:.*AArch64" || {
      echo "check.sh: build-arm64 did not produce arm64 programs" >&2
      exit 1
    }
    echo "check.sh: arm64 build $(seconds_since "$start") s"
    start=$(date +%s)
    mkdir -p build-arm64/logs
    export QEMU_LD_PREFIX=/  # the arm64 loader and libraries from multiarch
    # One emulated process per test executable, `jobs` at a time.
    run_arm64() {
      if (cd build-arm64/tests && qemu-aarch64-static "./$1" --gtest_filter="-$arm64_exclude" \
            >"../logs/$1.log" 2>&1); then
        echo "check.sh: $1 passed ($(grep -Eo '[0-9]+ tests? from [0-9]+ test suites? ran' "build-arm64/logs/$1.log"))"
      else
        echo "check.sh: $1 FAILED (build-arm64/logs/$1.log):" >&2
        grep -E "FAILED|Failure|error" "build-arm64/logs/$1.log" | head -20 >&2
        return 1
      fi
    }
    export -f run_arm64
    export arm64_exclude
    # (test_packets first: it takes longest)
    printf '%s\n' "${arm64_tests[@]}" | xargs -P "$jobs" -I{} bash -c 'run_arm64 {}'
    # The kernels that ran must be the NEON ones, not the scalar path alone.
    grep -q "OK \] Isa/PacketTest.*/neon" build-arm64/logs/test_packets.log || {
      echo "check.sh: test_packets ran no NEON kernels" >&2
      exit 1
    }
    echo "check.sh: arm64 tests $(seconds_since "$start") s"
    ;;
  *)
    echo "usage: bash scripts/check.sh asan | tsan | fuzz SECONDS | arm64" >&2
    exit 2
    ;;
esac
echo "check.sh: $mode passed"
