#!/usr/bin/env bash
# FCL is loaded only by a process that queries a mesh, from the module libsphfsi_mesh_bvh
# (fsi/src/mesh_bvh.hpp): the box dam break must not load it (3 MB resident), the bucket scene
# (a mesh body) must, through the module.
#   fcl_loaded.sh <fsi-run> <scenes dir> <work dir>
set -uo pipefail
run="$1" scenes="$2" work="$3"
rm -rf "$work" && mkdir -p "$work"
LD_DEBUG=files "$run" "$scenes/dam_break_box.json" --end-time 0 --out "$work/box" >"$work/box.log" 2>&1 \
  || { tail -5 "$work/box.log"; echo "fcl_loaded: the box scene failed" >&2; exit 1; }
if grep -q "file=libfcl" "$work/box.log"; then
  grep "file=libfcl" "$work/box.log" | head -2
  echo "fcl_loaded: the box dam break (no mesh) loaded FCL" >&2
  exit 1
fi
LD_DEBUG=files "$run" "$scenes/bucket.json" --end-time 0 --out "$work/bucket" >"$work/bucket.log" 2>&1 \
  || { tail -5 "$work/bucket.log"; echo "fcl_loaded: the bucket scene failed" >&2; exit 1; }
grep -q "file=libfcl.*needed by .*sphfsi_mesh_bvh" "$work/bucket.log" \
  || { echo "fcl_loaded: the bucket scene (a mesh body) did not load FCL through the module" >&2; exit 1; }
echo "fcl_loaded: the box scene ran without FCL; the bucket scene loaded it through the module"
