#!/usr/bin/env bash
# The sanitizer and fuzzing stage of CI (.ci/run): a clang build with AddressSanitizer and
# UndefinedBehaviorSanitizer and libFuzzer's instrumentation (-DSPHFSI_SANITIZE=address,undefined
# -DSPHFSI_FUZZ=ON, in build-sanitize/), then, each stopping at the first report:
#   1. the fast tests of the sanitized executables, with every fuzz target replaying its seed
#      corpus (tests/fuzz/corpus: the regression inputs of crashes found so far);
#   2. one short coupled scene through fsi-run (a dam break hitting a floating box);
#   3. each fuzz target fuzzing for SANITIZE_FUZZ_SECONDS (30) from its corpus (ctest -L fuzz).
# Needs the packages of scripts/install-deps.sh (dev.sh runs it first).
set -euo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$here"
build="${SANITIZE_BUILD_DIR:-build-sanitize}"
fuzz_seconds="${SANITIZE_FUZZ_SECONDS:-30}"
start=$(date +%s)
# -O1 with line tables only: the reports keep file and line, the build and the tests fit CI's
# time; the solver (sph/) and the test programs at -O2, for the tests' time (its CMakeLists).
# On 2026-12-22 (fast day, 2 cores, fresh build directory): 289 s in all, the build 152 s;
# everything at -O2 took 304 s (build 170 s), everything at -O1 about 320 s.
# A unity build (CMAKE_UNITY_BUILD: the sources of a target compiled in batches of 8, so Eigen,
# Bullet, Catch2 and the JSON reader are parsed once a batch, not once a file): on 2026-12-25, one
# core, a slow day, the stage's programs took 224 s of compiling against 310 s file by file. The
# Release build (dev.sh) stays file by file, so a missing #include still shows there.
# Python and the install test are left out (the extension module would need the sanitizer
# runtime preloaded into the interpreter).
cmake -S . -B "$build" -DCMAKE_BUILD_TYPE=Release -DCMAKE_CXX_FLAGS_RELEASE="-O1 -gline-tables-only" \
      -DCMAKE_UNITY_BUILD=ON -DCMAKE_C_COMPILER=clang -DCMAKE_CXX_COMPILER=clang++ \
      -DSPHFSI_SANITIZE=address,undefined -DSPHFSI_FUZZ=ON -DSPHFSI_FUZZ_SECONDS="$fuzz_seconds" \
      -DSPHFSI_PYTHON=OFF >/dev/null
# SANITIZE_ALL=1: also the checkpoint tests and the long ones left out below.
all="${SANITIZE_ALL:-0}"
# One target for all the stage's programs (tests/CMakeLists.txt: make builds goals named one by
# one in turn).
cmake --build "$build" -j"$(nproc)" --target sanitize_stage
if [ "$all" = 1 ]; then cmake --build "$build" -j"$(nproc)" --target checkpoint_tests; fi
echo "sanitize: built in $(( $(date +%s) - start )) s"
export ASAN_OPTIONS=halt_on_error=1:detect_leaks=1:abort_on_error=0
export UBSAN_OPTIONS=halt_on_error=1:print_stacktrace=1
export OMP_WAIT_POLICY=PASSIVE
# One short coupled scene: a dam break hitting a floating box, through the whole run loop.
"$build"/fsi/fsi-run demos/scenes/dam_break_box.json --end-time 0.02 --set solver.spacing=0.02 \
      --out "$build"/sanitize_run
# The same scene over 3 MPI processes (the decomposition's exchanges, migration and output).
# Leak checking is off for it: OpenMPI keeps its own allocations to the end of the process.
if command -v mpirun >/dev/null && grep -q "SPHFSI_MPI:BOOL=ON" "$build"/CMakeCache.txt; then
  OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1 ASAN_OPTIONS=halt_on_error=1:detect_leaks=0:abort_on_error=0 \
    mpirun --oversubscribe --bind-to none -np 3 -x ASAN_OPTIONS -x UBSAN_OPTIONS -x OMP_WAIT_POLICY \
    "$build"/fsi/fsi-run demos/scenes/dam_break_box.json --end-time 0.02 --set solver.spacing=0.02 --threads 1 \
    --out "$build"/sanitize_run_mpi
fi
# The fast tests of the sanitized executables and the fuzzing, in one ctest so that both cores
# stay busy. Always left out: alloc_tests (it replaces operator new itself), the install and
# Python tests (they build or load other programs). Left out of CI's stage, for its time, and
# run with SANITIZE_ALL=1 (all passed on 2026-12-17): the checkpoint tests (checkpoint_tests,
# and the fsi-run restart, 52 s here) and the two that step small scenes hundreds of times over
# (1 and 2 threads bitwise, 90 s; the momentum over 1000 steps, 85 s), whose loops the other
# tests run too, threaded.
# The MPI tests: run above through fsi-run under mpirun, not through ctest (mpi_state is not
# built here, and OpenMPI's allocations at exit would be reported as leaks).
# The ten Cate scenes' smoke tests but the first: the four differ in the fluid's density and
# viscosity only, so they run the same code (3 s each here).
skip="^(install|python|embedding|mpi:)|allocat|^smoke: ten_cate_e[234]"
[ "$all" = 1 ] || skip="$skip|^1 and 2 threads give bitwise|total momentum over 1000 steps|restarted from a checkpoint"
ctest --test-dir "$build" --output-on-failure -j"$(nproc)" -L "^(fast|fuzz)$" -E "$skip"
echo "sanitize: no reports ($(( $(date +%s) - start )) s)"
