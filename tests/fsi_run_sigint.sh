#!/usr/bin/env bash
# fsi-run stopped by SIGINT: exit code 130, run.json "interrupted", the .pvd index complete.
#   fsi_run_sigint.sh FSI_RUN SCENE OUT_DIR
set -u
exe=$1 scene=$2 out=$3
rm -rf "$out"
"$exe" "$scene" --out "$out" --threads 1 --end-time 100 > "$out.log" 2>&1 &
pid=$!
# Wait for the first frame, then interrupt.
for _ in $(seq 100); do [ -f "$out/run.json" ] && break; sleep 0.1; done
sleep 0.5
kill -INT "$pid"
wait "$pid"
rc=$?
cat "$out.log"
[ "$rc" -eq 130 ] || { echo "FAIL: exit code $rc, expected 130"; exit 1; }
grep -q '"status": "interrupted"' "$out/run.json" || { echo "FAIL: run.json status"; exit 1; }
tail -1 "$out/fluid.pvd" | grep -q '</VTKFile>' || { echo "FAIL: fluid.pvd not closed"; exit 1; }
listed=$(grep -c 'file="fluid_' "$out/fluid.pvd")
files=$(ls "$out"/fluid_*.vtu | wc -l)
[ "$listed" -eq "$files" ] && [ "$files" -ge 2 ] || { echo "FAIL: $listed frames listed, $files files"; exit 1; }
ls "$out"/*.tmp 2>/dev/null && { echo "FAIL: temporary files left"; exit 1; }
echo "OK: interrupted with $files frames"
