#!/usr/bin/env bash
# extreme_check.sh RUN BIN BUILD SRC TOL START -- ARGS...: one stiff or extreme orbitevolve run that must complete.
# RUN is run_checked.sh (fails on unused options), BIN orbitevolve, BUILD the folder that holds it, SRC the source
# root, TOL the bound on the bond strain, START "straight" or SHAPE[:gap] of tools/starts.py (the
# shape is made at the run's -N and passed as -init file:start.h5:1). Runs ARGS with -integ_monitor_summary and
# checks with h5py: exit 0, status complete, every snapshot finite, max bond strain over the snapshots <= TOL, the
# monitor's max bond strain over every accepted step <= TOL and >= the snapshots' (the monitor sees every step).
# Works in its own fresh folder extreme_<tag>.d. Exit 77 (skipped) if /usr/bin/python3 has no h5py and numpy.
set -u
PY=/usr/bin/python3
"$PY" -c 'import h5py, numpy' > /dev/null 2>&1 || { echo "extreme_check: SKIP: $PY cannot import h5py and numpy"; exit 77; }
RUN=$1 BIN=$2 BUILD=$3 SRC=$4 TOL=$5 START=$6; shift 6
[ "$1" = "--" ] && shift
N=256; prev=""
for a in "$@"; do [ "$prev" = "-N" ] && N=$a; prev=$a; done
tag=$(echo "$START $*" | md5sum | cut -c1-12)
dir="$PWD/extreme_$tag.d"
rm -rf "$dir" && mkdir -p "$dir" && cd "$dir" || exit 1
init=()
if [ "$START" != straight ]; then
  shape=${START%%:*}; gap=1.05; [ "$shape" != "$START" ] && gap=${START#*:}
  "$PY" "$SRC/tools/starts.py" "$shape" "$N" start.h5 --build "$BUILD" --gap "$gap" || exit 1
  init=(-init file:start.h5:1)
fi
"$RUN" "$BIN" "$@" "${init[@]+"${init[@]}"}" -integ_monitor_summary -progress 0 -o run.h5 > out.txt 2>&1
rc=$?
cat out.txt
[ $rc -eq 0 ] || { echo "extreme_check: FAIL: exit code $rc"; exit 1; }
"$PY" - "$TOL" << 'PYEOF'
import re, sys
import numpy as np, h5py
tol = float(sys.argv[1])
fails = 0
def ok(c, msg):
    global fails
    print(("  ok   " if c else "  FAIL ") + msg)
    fails += not c
g = h5py.File("run.h5", "r")["trajectory"]
st = g.attrs["status"]
st = st.decode() if isinstance(st, bytes) else str(st)
ok(st == "complete", f"status '{st}'")
R, k = g["positions"][...], g["curvature"][...]
ok(np.isfinite(R).all() and np.isfinite(k).all(), f"{R.shape[0]} snapshots, positions and curvature finite")
N = R.shape[1]
a = 1.0 / (N - 1)
snap = max(float(np.abs(np.linalg.norm(np.diff(r, axis=0), axis=1) / a - 1).max()) for r in R)
mon = [float(x) for x in re.findall(r"max bond strain ([0-9.e+-]+), min bead distance", open("out.txt").read())]
ok(len(mon) >= R.shape[0] - 1, f"{len(mon)} monitor summaries for {R.shape[0] - 1} snapshot intervals")
ok(snap <= tol, f"max bond strain over the snapshots {snap:.3e} <= {tol:g}")
if mon:
    ok(max(mon) <= tol, f"max bond strain over every accepted step (monitor) {max(mon):.3e} <= {tol:g}")
    ok(max(mon) >= snap * (1 - 1e-3), f"monitor's max strain {max(mon):.3e} >= the snapshots' {snap:.3e} (it sees every step)")
print("extreme_check: " + ("OK" if not fails else f"{fails} FAILED"))
sys.exit(1 if fails else 0)
PYEOF
