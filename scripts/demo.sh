#!/usr/bin/env bash
# The demo gallery (docs/DEMOS.md): each demo is one command that runs the simulation and writes
# its figure (a PNG in out/NAME/) and prints the measured figure.
#
#   bash scripts/demo.sh NAME [fsi-run options, e.g. --threads 2]
#   bash scripts/demo.sh list
#
# Run after a build (`bash scripts/dev.sh demo`, or cmake -S . -B build && cmake --build build).
# BUILD_DIR selects the build directory (default build), OUT_ROOT the output root (default out).
set -euo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$here"
build="${BUILD_DIR:-build}"
root="${OUT_ROOT:-out}"
py=/usr/bin/python3
name="${1:-list}"
shift || true
run="$build/fsi/fsi-run"
# OpenMP threads wait passively so that two runs (or a run and a build) can share the cores.
export OMP_WAIT_POLICY="${OMP_WAIT_POLICY:-PASSIVE}"

need() {
  [[ -x "$1" ]] || { echo "demo.sh: $1 is not built; run: cmake -S . -B $build && cmake --build $build -j2" >&2; exit 2; }
}

case "$name" in
  list)
    cat <<'EOF'
demos (bash scripts/demo.sh NAME):
  poiseuille     1. transient Poiseuille profiles, Approach 1 and 2 vs exact (TR-2015-09 Fig. 3)
  bucket         2. water column thrown into a mesh bucket, Approach 1 and 2 (TR-2015-09 Fig. 4)
  dam_break      3. quasi-2D dam break, surge front vs Martin & Moyce (1952)
  floating       4. floating box released displaced and tilted: heave, roll, Archimedes draft
  object_drop    5. sphere, box, cylinder and a mesh body dropped into a tank
  dam_break_box  6. 3D dam break hitting a floating box (the default scene): box trajectory
  wave_tank      7. piston wavemaker, floating box in the waves: gauges and heave
  flap_gate      8. hinged flap gate opened by the water behind it: gate angle
  embed          9. the embedding example: your own Bullet world with fluid added
EOF
    ;;
  poiseuille)
    need "$build/demos/poiseuille_demo"
    mkdir -p "$root/poiseuille"
    "$build/demos/poiseuille_demo" --out "$root/poiseuille/profiles.csv" "$@"
    "$py" scripts/plot_poiseuille.py "$root/poiseuille/profiles.csv" "$root/poiseuille/poiseuille.png" ;;
  bucket)
    need "$run"
    "$run" demos/scenes/bucket.json --out "$root/bucket/a2" "$@"
    "$run" demos/scenes/bucket.json --out "$root/bucket/a1" --set 'bodies[0].approach=1' "$@"
    "$py" scripts/plot_bucket.py "$root/bucket" ;;
  dam_break)
    need "$run"
    "$run" demos/scenes/dam_break_2d.json --out "$root/dam_break" "$@"
    "$py" scripts/plot_dam_break.py "$root/dam_break" ;;
  floating)
    need "$run"
    "$run" demos/scenes/floating_heave_roll.json --out "$root/floating" "$@"
    "$py" scripts/plot_floating.py "$root/floating" ;;
  object_drop)
    need "$run"
    "$run" demos/scenes/object_drop.json --out "$root/object_drop" "$@"
    "$py" scripts/plot_object_drop.py "$root/object_drop" ;;
  dam_break_box)
    need "$run"
    "$run" demos/scenes/dam_break_box.json --out "$root/dam_break_box" "$@"
    "$py" scripts/plot_dam_break_box.py "$root/dam_break_box" ;;
  wave_tank)
    need "$run"
    "$run" demos/scenes/wave_tank.json --out "$root/wave_tank" "$@"
    "$py" scripts/plot_wave_tank.py "$root/wave_tank" ;;
  flap_gate)
    need "$run"
    # To 0.6 s (the scene runs to 1 s): the gate has opened fully by 0.26 s.
    "$run" demos/scenes/flap_gate.json --out "$root/flap_gate" --end-time 0.6 "$@"
    "$py" scripts/plot_flap_gate.py "$root/flap_gate" ;;
  embed)
    need "$build/demos/embed_bullet"
    "$build/demos/embed_bullet" "$@" ;;
  *)
    echo "demo.sh: unknown demo '$name'" >&2
    "$0" list >&2
    exit 2 ;;
esac
