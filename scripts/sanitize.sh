#!/usr/bin/env bash
# The sanitizer stage of CI (.ci/run): builds with AddressSanitizer and UndefinedBehaviorSanitizer
# (-DSPHFSI_SANITIZE=address,undefined, in build-sanitize/) and runs the fast tests and one short
# coupled scene through fsi-run, stopping at the first report. Needs the packages of
# scripts/install-deps.sh (run by dev.sh before this).
set -euo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$here"
build="${SANITIZE_BUILD_DIR:-build-sanitize}"
# -O1: the sanitizers' reports keep their frames; Python and the install test are left out (the
# extension module would need the sanitizer runtime preloaded into the interpreter).
cmake -S . -B "$build" -DCMAKE_BUILD_TYPE=Release -DCMAKE_CXX_FLAGS_RELEASE="-O1 -g" \
      -DSPHFSI_SANITIZE=address,undefined -DSPHFSI_PYTHON=OFF >/dev/null
cmake --build "$build" -j"$(nproc)" --target fsi-run unit_tests scene_tests checkpoint_tests
export ASAN_OPTIONS=halt_on_error=1:detect_leaks=1:abort_on_error=0
export UBSAN_OPTIONS=halt_on_error=1:print_stacktrace=1
export OMP_WAIT_POLICY=PASSIVE
# The fast tests of the sanitized executables (alloc_tests replaces operator new itself, and the
# install and Python tests build or load other programs).
ctest --test-dir "$build" --output-on-failure -j"$(nproc)" -L fast -E "^(install|python|embedding)|allocat"
# One short coupled scene: a dam break hitting a floating box, through the whole run loop.
"$build"/fsi/fsi-run demos/scenes/dam_break_box.json --end-time 0.02 --set solver.spacing=0.02 \
      --out "$build"/sanitize_run
echo "sanitize: no reports"
