#!/usr/bin/env bash
# extreme_newton.sh RUN MESSAGE -- ORBITFIND ARGS...: a Newton solve that must fail with a clear reason and save its
# best iterate. Runs ORBITFIND ARGS -o newton.h5 (through RUN = run_checked.sh, which fails on unused options) in a
# fresh folder and passes when: the exit code is 3, the output contains MESSAGE (fixed string), newton.h5 is not
# created, newton.h5.best.h5 is, and (h5py) its /orbit has status "not converged (best iterate)", a "diagnosis"
# attribute that contains MESSAGE without its "diagnosis: " prefix, finite positions and curvature, and a residual no
# larger than the lowest of its residual history (1e-6 relative: the best iterate is the lowest residual seen).
set -u
PY=/usr/bin/python3
"$PY" -c 'import h5py, numpy' > /dev/null 2>&1 || { echo "extreme_newton: SKIP: $PY cannot import h5py and numpy"; exit 77; }
RUN=$1 MSG=$2; shift 2
[ "$1" = "--" ] && shift
tag=$(echo "$*" | md5sum | cut -c1-12)
dir="$PWD/newton_$tag.d"
rm -rf "$dir" && mkdir -p "$dir" && cd "$dir" || exit 1
"$RUN" "$@" -o newton.h5 > out.txt 2>&1
rc=$?
cat out.txt
status=0
[ $rc -eq 3 ] || { echo "extreme_newton: FAIL: exit code $rc, expected 3 (Newton failed, best iterate written)"; status=1; }
grep -qF -- "$MSG" out.txt || { echo "extreme_newton: FAIL: message not found: $MSG"; status=1; }
[ -e newton.h5 ] && { echo "extreme_newton: FAIL: newton.h5 written for a failed solve"; status=1; }
[ -e newton.h5.best.h5 ] || { echo "extreme_newton: FAIL: no best iterate newton.h5.best.h5"; exit 1; }
"$PY" - "${MSG#diagnosis: }" << 'PYEOF' || status=1
import sys
import numpy as np, h5py
msg = sys.argv[1]
s = lambda x: x.decode() if isinstance(x, bytes) else str(x)
g = h5py.File("newton.h5.best.h5", "r")["orbit"]
fails = 0
def ok(c, m):
    global fails
    print(("  ok   " if c else "  FAIL ") + m)
    fails += not c
ok(s(g.attrs["status"]) == "not converged (best iterate)", f"status '{s(g.attrs['status'])}', snes_reason {s(g.attrs['snes_reason'])}")
d = s(g.attrs["diagnosis"]) if "diagnosis" in g.attrs else ""
ok(msg.split("; the best iterate")[0] in d, f"diagnosis attribute contains the message: '{d[:120]}...'")
ok(np.isfinite(g["positions"][...]).all() and np.isfinite(g["curvature"][...]).all(), "positions and curvature finite")
h = g["residual_history"][...].ravel()
r = float(g.attrs["residual"])
ok(np.isfinite(r) and r <= h.min() * (1 + 1e-6), f"residual of the best iterate {r:.6e} <= min of the history {h.min():.6e} (history {' '.join(f'{x:.2e}' for x in h)})")
sys.exit(1 if fails else 0)
PYEOF
[ $status -eq 0 ] && echo "extreme_newton: OK"
exit $status
