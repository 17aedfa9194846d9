#!/usr/bin/env bash
# tests/mpi_failures.sh FSI_RUN SCENE WORKDIR
# Under mpirun on 3 processes: bad scene input is reported once (exit 2), and a state that goes
# bad on one process stops every process, not a hang, with that process's message printed once
# and in run.json (exit 1).
set -u
exe=$1 scene=$2 work=$3
export OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1 OMPI_MCA_rmaps_base_oversubscribe=1
export OMP_WAIT_POLICY=PASSIVE OMP_NUM_THREADS=1
rm -rf "$work"
mkdir -p "$work"
fail() { echo "FAIL: $*"; exit 1; }
mpi=(timeout 300 mpirun --oversubscribe --bind-to none -np 3)

"${mpi[@]}" "$exe" "$scene" --set solver.spacing=-1 --out "$work/bad" > "$work/bad.out" 2> "$work/bad.err"
rc=$?
[ $rc -eq 2 ] || { cat "$work/bad.err"; fail "bad input: exit $rc, expected 2"; }
n=$(grep -c "solver.spacing must be > 0, got -1" "$work/bad.err")
[ "$n" -eq 1 ] || { cat "$work/bad.err"; fail "bad input reported $n times, expected once"; }
echo "OK: bad input reported once, exit 2"

# Sound speed 2 m/s with the stop policy: a particle runs away above it after about 70 steps.
"${mpi[@]}" "$exe" "$scene" --set solver.spacing=0.02 --set solver.out_of_domain=stop --set fluid.sound_speed=2 \
  --end-time 0.5 --threads 1 --out "$work/state" > "$work/state.out" 2> "$work/state.err"
rc=$?
[ $rc -eq 1 ] || { cat "$work/state.err"; fail "bad state: exit $rc, expected 1 (124: a hang)"; }
n=$(grep -c "runs away at .* (on process [0-9] of 3)" "$work/state.err")
[ "$n" -eq 1 ] || { cat "$work/state.err"; fail "bad state reported $n times, expected once, naming the process"; }
grep -q '"status": "failed"' "$work/state/run.json" && grep -q 'runs away at .*(on process [0-9] of 3)' "$work/state/run.json" \
  || fail "run.json does not hold the failure"
echo "OK: a bad state on one process stops all: $(grep -o 'step [0-9]*.*' "$work/state.err" | head -1)"
