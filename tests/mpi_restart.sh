#!/usr/bin/env bash
# tests/mpi_restart.sh FSI_RUN SCENE WORKDIR T [--set k=v ...]
# A run on 2 processes to T writing a checkpoint at T/2, continued from that checkpoint on 3
# processes and on one process alone: the continued runs' bodies.csv and probes.csv rows after
# T/2 are those of the run that wrote the checkpoint, bit for bit.
set -euo pipefail
exe=$1 scene=$2 work=$3 T=$4
shift 4
export OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1 OMPI_MCA_rmaps_base_oversubscribe=1
export OMP_WAIT_POLICY=PASSIVE OMP_NUM_THREADS=1
half=$(python3 -c "print($T / 2)")
rm -rf "$work"
mkdir -p "$work/np3" "$work/np1"
mpi=(mpirun --oversubscribe --bind-to none)
"${mpi[@]}" -np 2 "$exe" "$scene" "$@" --threads 1 --out "$work/a" --end-time "$T" --checkpoint-every "$half" \
  > "$work/a.log" 2>&1 || { cat "$work/a.log"; echo "FAIL: the run on 2 processes"; exit 1; }
ckpt="$work/a/checkpoint_000000.h5"
[ -f "$ckpt" ] || { ls "$work/a"; echo "FAIL: no checkpoint at T/2"; exit 1; }
cp "$ckpt" "$work/np3/"
cp "$ckpt" "$work/np1/"
"${mpi[@]}" -np 3 "$exe" --restart "$work/np3/checkpoint_000000.h5" --end-time "$T" --threads 1 > "$work/np3.log" 2>&1 \
  || { cat "$work/np3.log"; echo "FAIL: the restart on 3 processes"; exit 1; }
"$exe" --restart "$work/np1/checkpoint_000000.h5" --end-time "$T" --threads 1 > "$work/np1.log" 2>&1 \
  || { cat "$work/np1.log"; echo "FAIL: the restart on one process"; exit 1; }
python3 - "$work" <<'PY'
import re, sys
work = sys.argv[1]
for run in ("np3", "np1"):
    # The rows after the checkpoint's time (the run that wrote it wrote that time's row).
    half = float(re.search(r"at t = ([0-9.eE+-]+) s", open(f"{work}/{run}.log").read()).group(1))
    for name in ("bodies.csv", "probes.csv"):
        a = [r for r in open(f"{work}/a/{name}").read().splitlines()[1:] if float(r.split(",")[0]) > half * (1 + 1e-8)]
        b = [r for r in open(f"{work}/{run}/{name}").read().splitlines()[1:] if float(r.split(",")[0]) > half * (1 + 1e-8)]
        if not a or a != b:
            bad = next((x, y) for x, y in zip(a + ["(none)"], b + ["(none)"]) if x != y) if a != b else ("no rows", "")
            sys.exit(f"FAIL: {run}: {name} after t = {half} differs from the run that wrote the checkpoint: {bad[0]} | {bad[1]}")
        print(f"OK: {run}: {name}: {len(a)} rows after t = {half} identical to the run on 2 processes")
PY
