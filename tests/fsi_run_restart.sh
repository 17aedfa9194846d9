#!/usr/bin/env bash
# fsi-run checkpoints and restarts (docs/SCENES.md "Checkpoints and restart"):
#  1. a run to T, and the same run to T/2 (checkpoint) continued with --restart to T, give the
#     same bodies.csv and probes.csv rows, bit for bit (the restarted output also has the rows of
#     the frame written at the stop), and the same last fluid frame, byte for byte;
#  2. run.json records the restart; frames and the .pvd index continue;
#  3. --checkpoint-every keeps the last two checkpoints;
#  4. SIGTERM and SIGHUP write a checkpoint and stop with exit 143 and 129.
#   fsi_run_restart.sh FSI_RUN SCENE OUT_DIR T [--set k=v ...]
set -u
exe=$1 scene=$2 out=$3 T=$4
shift 4
sets=("$@")
half=$(python3 -c "print($T / 2)")
fail() { echo "FAIL: $*"; exit 1; }
rm -rf "$out"
mkdir -p "$out"
export OMP_NUM_THREADS=1 OMP_WAIT_POLICY=PASSIVE

"$exe" "$scene" "${sets[@]}" --threads 1 --out "$out/a" --end-time "$T" > "$out/a.log" 2>&1 || { cat "$out/a.log"; fail "run a"; }
"$exe" "$scene" "${sets[@]}" --threads 1 --out "$out/b" --end-time "$half" --checkpoint-every "$half" > "$out/b.log" 2>&1 \
  || { cat "$out/b.log"; fail "run b"; }
ckpt=$(ls "$out"/b/checkpoint_*.h5 | tail -1)
[ -n "$ckpt" ] || fail "no checkpoint in $out/b"
"$exe" --restart "$ckpt" --end-time "$T" > "$out/r.log" 2>&1 || { cat "$out/r.log"; fail "restart"; }
cat "$out/r.log"
grep -q '"restart"' "$out/b/run.json" || fail "run.json does not record the restart"
grep -q '"status": "completed"' "$out/b/run.json" || fail "run.json status"
python3 - "$out" "$ckpt" <<'PY' || exit 1
import re, sys, subprocess, filecmp, os
out, ckpt = sys.argv[1], sys.argv[2]
t_ckpt = float(re.search(r"at t = ([0-9.eE+-]+) s", open(out + "/r.log").read()).group(1))
for name in ("bodies.csv", "probes.csv"):
    a = open(f"{out}/a/{name}").read().splitlines()
    b = open(f"{out}/b/{name}").read().splitlines()
    if a[0] != b[0]: sys.exit(f"FAIL: {name} headers differ")
    extra = [r for r in b[1:] if r not in set(a[1:])]
    missing = [r for r in a[1:] if r not in set(b[1:])]
    if missing: sys.exit(f"FAIL: {name}: {len(missing)} rows of the straight run differ after the restart, first {missing[0]}")
    # The restarted output's rows are the straight run's plus those of the frame at the stop.
    bad = [r for r in extra if abs(float(r.split(",")[0]) - t_ckpt) > 1e-9 * max(1, t_ckpt)]
    if bad: sys.exit(f"FAIL: {name}: rows not in the straight run: {bad[:2]}")
    times = [float(r.split(",")[0]) for r in b[1:]]
    if times != sorted(times): sys.exit(f"FAIL: {name}: times not increasing after the restart")
    print(f"OK: {name}: {len(a) - 1} rows identical, {len(extra)} more at the stop t = {t_ckpt}")
def frames(d):
    return re.findall(r'timestep="([^"]+)"[^>]*file="([^"]+)"', open(f"{d}/fluid.pvd").read())
fa, fb = frames(out + "/a"), frames(out + "/b")
if [f for _, f in fb] != [f"fluid_{i:06d}.vtu" for i in range(len(fb))]: sys.exit("FAIL: fluid.pvd frames do not continue")
if fa[-1][0] != fb[-1][0]: sys.exit(f"FAIL: last frame times differ: {fa[-1][0]} vs {fb[-1][0]}")
if not filecmp.cmp(f"{out}/a/{fa[-1][1]}", f"{out}/b/{fb[-1][1]}", shallow=False):
    sys.exit("FAIL: the last fluid frames differ")
print(f"OK: the last fluid frames (t = {fa[-1][0]}) are identical; {len(fb)} frames listed")
PY

# Refused: a truncated checkpoint, and one continued with a key that changes the simulation.
head -c 5000 "$ckpt" > "$out/truncated.h5"
"$exe" --restart "$out/truncated.h5" > "$out/t.log" 2>&1
rc=$?
[ "$rc" -eq 2 ] && grep -q "$out/truncated.h5" "$out/t.log" || { cat "$out/t.log"; fail "truncated checkpoint: exit $rc"; }
"$exe" --restart "$ckpt" --set solver.cfl=0.2 > "$out/s.log" 2>&1
rc=$?
[ "$rc" -eq 2 ] && grep -q "same scene" "$out/s.log" || { cat "$out/s.log"; fail "another scene: exit $rc"; }
echo "OK: refused: $(cat "$out/t.log"); $(cat "$out/s.log")"

# The last two checkpoints kept.
"$exe" "$scene" "${sets[@]}" --threads 1 --out "$out/c" --end-time "$half" --checkpoint-every "$(python3 -c "print($T / 10)")" \
  > "$out/c.log" 2>&1 || { cat "$out/c.log"; fail "run c"; }
n=$(ls "$out"/c/checkpoint_*.h5 | wc -l)
[ "$n" -eq 2 ] || fail "$n checkpoints kept, expected 2"
ls "$out"/c/*.tmp 2>/dev/null && fail "temporary files left"

# SIGTERM and SIGHUP: a checkpoint, then the exit code.
for sig in TERM HUP; do
  d="$out/sig$sig"
  "$exe" "$scene" "${sets[@]}" --threads 1 --out "$d" --end-time 100 > "$d.log" 2>&1 &
  pid=$!
  for _ in $(seq 200); do [ -f "$d/run.json" ] && break; sleep 0.1; done
  sleep 0.5
  kill -$sig "$pid"
  wait "$pid"
  rc=$?
  want=143; [ $sig = HUP ] && want=129
  [ "$rc" -eq "$want" ] || { cat "$d.log"; fail "SIG$sig: exit code $rc, expected $want"; }
  ls "$d"/checkpoint_*.h5 > /dev/null 2>&1 || fail "SIG$sig: no checkpoint"
  grep -q '"status": "interrupted"' "$d/run.json" || fail "SIG$sig: run.json status"
  c=$(ls "$d"/checkpoint_*.h5 | tail -1)
  "$exe" --restart "$c" --end-time "$T" > "$d.restart.log" 2>&1 || { cat "$d.restart.log"; fail "SIG$sig: restart from $c"; }
  grep -q '"status": "completed"' "$d/run.json" || fail "SIG$sig: run.json status after the restart"
  echo "OK: SIG$sig: exit $rc, $c, restarted from it"
done
echo "OK: restart"
