#!/usr/bin/env bash
# tests/mpi_scenes.sh FSI_RUN SCENES_DIR WORKDIR [END_TIME]
# Every scene of SCENES_DIR runs under mpirun on 3 processes (oversubscribed on a small
# machine) to END_TIME (default 0.004 s), and its bodies.csv and probes.csv are the same bytes as
# those of the run on one process, and so is run.json's fluid_in_solids.
set -euo pipefail
exe=$1 scenes=$2 work=$3 end=${4:-0.004}
export OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1 OMPI_MCA_rmaps_base_oversubscribe=1
export OMP_WAIT_POLICY=PASSIVE OMP_NUM_THREADS=1
rm -rf "$work"
mkdir -p "$work"
status=0
for scene in "$scenes"/*.json; do
  name=$(basename "$scene" .json)
  "$exe" "$scene" --out "$work/$name.1" --end-time "$end" --threads 1 > "$work/$name.1.log" 2>&1 || {
    echo "mpi_scenes: $name fails on one process:"; tail -3 "$work/$name.1.log"; status=1; continue; }
  if ! mpirun --oversubscribe --bind-to none -np 3 "$exe" "$scene" --out "$work/$name.3" --end-time "$end" \
       --threads 1 > "$work/$name.3.log" 2>&1; then
    echo "mpi_scenes: $name fails on 3 processes:"; tail -3 "$work/$name.3.log"; status=1; continue
  fi
  same=yes
  for f in bodies.csv probes.csv; do
    [ -f "$work/$name.1/$f" ] || continue
    cmp -s "$work/$name.1/$f" "$work/$name.3/$f" || { same=no; echo "mpi_scenes: $name: $f differs"; }
  done
  # The fluid in walls and bodies over the frames, counts and deepest, as one process sees it.
  if [ -f "$work/$name.1/run.json" ] && ! python3 - "$work/$name.1/run.json" "$work/$name.3/run.json" <<'PY'
import json, sys
one, three = (json.load(open(p)).get("fluid_in_solids") for p in sys.argv[1:3])
sys.exit(0 if one == three else 1)
PY
  then
    same=no; echo "mpi_scenes: $name: run.json's fluid_in_solids differs"
  fi
  if [ -f "$work/$name.1/fluid_000000.vtu" ] && [ ! -f "$work/$name.3/fluid_000000.pvtu" ]; then
    same=no; echo "mpi_scenes: $name: no fluid_000000.pvtu"
  fi
  [ $same = yes ] && echo "mpi_scenes: $name: 3 processes give the same bodies.csv, probes.csv and fluid_in_solids" || status=1
done
exit $status
