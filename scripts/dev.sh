#!/usr/bin/env bash
# One entry point for a fresh Debian 12 machine:
#   scripts/dev.sh demo   install missing packages, build (Release), run the default demo
#                         (fsi-run's default scene, a dam break hitting a floating box)
#   scripts/dev.sh test   install missing packages, build (Release), run the whole test suite
#   scripts/dev.sh fast   same as test, but only the fast (unit) tests
#   scripts/dev.sh long   same as test, but only the long validation cases (label long)
set -euo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$here"
mode="${1:-demo}"
bash scripts/install-deps.sh
build="${BUILD_DIR:-build}"
cmake -S . -B "$build" -DCMAKE_BUILD_TYPE=Release >/dev/null
cmake --build "$build" -j"$(nproc)"
case "$mode" in
  # The default scene (a dam break hitting a floating box) through fsi-run, and its figure.
  demo) BUILD_DIR="$build" bash scripts/demo.sh dam_break_box ;;
  # Unit tests two at a time; validation tests one at a time, each on all cores (two OpenMP
  # teams on two cores would spin against each other; one test per core on one thread each
  # took as long, 778 s against 795 s, each test 1.8-2.3x its two-thread time).
  test)
    ctest --test-dir "$build" --output-on-failure -j2 -L fast
    ctest --test-dir "$build" --output-on-failure -L validation ;;
  fast) ctest --test-dir "$build" --output-on-failure -j2 -L fast ;;
  # The long validation cases (minutes each), outside the test suite's time budget.
  long) ctest --test-dir "$build" --output-on-failure -L long ;;
  *) echo "dev.sh: unknown mode '$mode' (expected demo, test, fast or long)" >&2; exit 2 ;;
esac
