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
# -O1: the sanitizers' reports keep their frames; Python and the install test are left out (the
# extension module would need the sanitizer runtime preloaded into the interpreter).
cmake -S . -B "$build" -DCMAKE_BUILD_TYPE=Release -DCMAKE_CXX_FLAGS_RELEASE="-O1 -g" \
      -DCMAKE_C_COMPILER=clang -DCMAKE_CXX_COMPILER=clang++ \
      -DSPHFSI_SANITIZE=address,undefined -DSPHFSI_FUZZ=ON -DSPHFSI_FUZZ_SECONDS="$fuzz_seconds" \
      -DSPHFSI_PYTHON=OFF >/dev/null
cmake --build "$build" -j"$(nproc)" --target fsi-run unit_tests scene_tests checkpoint_tests \
      fuzz_scene fuzz_set fuzz_obj fuzz_stl
echo "sanitize: built in $(( $(date +%s) - start )) s"
export ASAN_OPTIONS=halt_on_error=1:detect_leaks=1:abort_on_error=0
export UBSAN_OPTIONS=halt_on_error=1:print_stacktrace=1
export OMP_WAIT_POLICY=PASSIVE
# The fast tests of the sanitized executables (alloc_tests replaces operator new itself, and the
# install and Python tests build or load other programs).
ctest --test-dir "$build" --output-on-failure -j"$(nproc)" -L fast -E "^(install|python|embedding)|allocat"
# One short coupled scene: a dam break hitting a floating box, through the whole run loop.
"$build"/fsi/fsi-run demos/scenes/dam_break_box.json --end-time 0.02 --set solver.spacing=0.02 \
      --out "$build"/sanitize_run
ctest --test-dir "$build" --output-on-failure -j"$(nproc)" -L fuzz
echo "sanitize: no reports ($(( $(date +%s) - start )) s)"
