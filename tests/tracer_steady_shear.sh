#!/usr/bin/env bash
# tracer_steady_shear.sh RUN BIN SCENE EXAMPLE: the steady-shear comparison scene (options/steady-shear-liu.opts) at
# N = 24 on both sides of the buckling threshold, classified by examples/steady_shear.py (the figure command):
#   mu = 3e3: rigid tumbling, the shortening never exceeds its initial value by more than 1%
#   mu = 1e5: buckles (max shortening > 0.1, max |kappa| L > 5)
# and both tumble through the compressional quadrant and realign with the flow (end angle within 5 deg of -180).
# Also checks that the figure was written. Works in a fresh folder tracer_steady_shear.d; exit 77 without h5py.
set -u
PY=/usr/bin/python3
"$PY" -c 'import h5py, numpy, matplotlib' > /dev/null 2>&1 || { echo "tracer_steady_shear: SKIP: no h5py/numpy/matplotlib"; exit 77; }
RUN=$1 BIN=$2 SCENE=$3 EX=$4
dir="$PWD/tracer_steady_shear.d"
rm -rf "$dir" && mkdir -p "$dir" && cd "$dir" || exit 1
for mu in 3e3 1e5; do
  "$RUN" "$BIN" -options_file "$SCENE" -N 24 -mu $mu -quiet -progress 0 -o ss_mu$mu.h5 || exit 1
done
"$PY" "$EX" plot ss_mu3e3.h5 ss_mu1e5.h5 -o ss.png --csv ss.csv || exit 1
"$PY" - << 'PYEOF'
import csv, os, sys
rows = {float(r["mu"]): r for r in csv.DictReader(open("ss.csv"))}
fails = 0
def ok(c, m):
    global fails
    print(("  ok   " if c else "  FAIL ") + m); fails += not c
lo, hi = rows[3e3], rows[1e5]
g = float(lo["max_shortening"]) / float(lo["shortening_0"])
ok(lo["class"] == "rigid" and g <= 1.01, f"mu 3e3: class {lo['class']}, max shortening / initial = {g:.4f} (rigid, <= 1.01)")
ok(float(hi["max_shortening"]) > 0.1 and float(hi["max_kappa_L"]) > 5 and hi["class"] != "rigid", f"mu 1e5: class {hi['class']}, max shortening {float(hi['max_shortening']):.3f} (> 0.1), max |kappa| L {float(hi['max_kappa_L']):.1f} (> 5)")
for mu, r in rows.items():
    a = float(r["end_angle_deg"])
    ok(abs(abs(a) - 180) <= 5, f"mu {mu:g}: end angle {a:.1f} deg, tumbled and realigned (within 5 deg of -180)")
ok(os.path.getsize("ss.png") > 10000, f"figure ss.png written ({os.path.getsize('ss.png')} bytes)")
print("tracer_steady_shear: " + ("OK" if not fails else f"{fails} FAILED"))
sys.exit(1 if fails else 0)
PYEOF
