#!/usr/bin/env bash
# tests/mpi_identical.sh MPI_STATE SCENE STEPS WORKDIR [--set k=v ...]
# Runs SCENE for STEPS steps with tests/mpi_state: alone with 2 threads, then under mpirun on 1,
# 2, 3 and 4 processes of one thread (oversubscribed on a small machine), and on 2 processes of
# 2 threads; every run's final state (particles by id, bodies) must be the same bytes.
set -euo pipefail
exe=$1 scene=$2 steps=$3 work=$4
shift 4
mkdir -p "$work"
# OpenMPI refuses to start as root unless told (CI containers run as root).
export OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1 OMPI_MCA_rmaps_base_oversubscribe=1
export OMP_WAIT_POLICY=PASSIVE
mpirun_=(mpirun --oversubscribe --bind-to none)
OMP_NUM_THREADS=2 "$exe" "$scene" "$steps" "$work/alone.bin" --threads 2 "$@"
status=0
check() {
  if cmp -s "$work/alone.bin" "$work/$1.bin"; then
    echo "mpi_identical: $1: identical to the run alone"
  else
    echo "mpi_identical: $1: DIFFERS from the run alone ($(cmp "$work/alone.bin" "$work/$1.bin" 2>&1 | head -1))"
    status=1
  fi
}
for np in 1 2 3 4; do
  OMP_NUM_THREADS=1 "${mpirun_[@]}" -np $np "$exe" "$scene" "$steps" "$work/np$np.bin" --threads 1 "$@"
  check np$np
done
OMP_NUM_THREADS=2 "${mpirun_[@]}" -np 2 "$exe" "$scene" "$steps" "$work/np2x2.bin" --threads 2 "$@"
check np2x2
exit $status
