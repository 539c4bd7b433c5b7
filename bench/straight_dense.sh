#!/usr/bin/env bash
# straight_dense.sh: the straight orbit's leading Floquet multipliers from the dense monodromy (issue #7), for the
# low-sigma end where bench/straight_branch.sh's snapshot method fails (long periods: the perturbation leaves the
# linear window within a period or two). One `orbitfind -p 1 -orbit_guess straight -stab_dense` per (sigma, mu): the
# straight filament is the orbit, and its m = N - 2 tangent columns give every multiplier. A multiplier leaving
# through -1 is the paper's route through period two, through +1 buckling.
#   usage: OUT=dir [N=64] [JOBS=ncpu] [PROG=build/orbitfind] [EXTRA="orbitfind options"] bench/straight_dense.sh sigma:mu ...
# Writes $OUT/d<sigma>_<mu>.h5 and .log, and $OUT/straight-dense.txt (the 4 largest multipliers per point).
case "${1:-}" in -h|--help) sed -n '2,/^[^#]/{/^#/s/^# \{0,1\}//p}' "$0"; exit 0;; esac
set -uo pipefail
out=${OUT:?set OUT to the output folder}
N=${N:-64} JOBS=${JOBS:-$(nproc)} PROG=${PROG:-build/orbitfind} EXTRA=${EXTRA:-}
[ $# -ge 1 ] || { echo "usage: OUT=dir bench/straight_dense.sh sigma:mu [sigma:mu ...]" >&2; exit 2; }
mkdir -p "$out"
{ echo "# $(date -u +%FT%TZ) $(git -C "$(dirname "$0")" rev-parse --short HEAD 2>/dev/null) $(uname -n) $(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2)"
  echo "# N $N jobs $JOBS prog $PROG extra: $EXTRA"; } >> "$out/straight-dense-runs.txt"
export out N PROG EXTRA
printf '%s\n' "$@" | xargs -P "$JOBS" -I{} bash -c '
  p={}; s=${p%%:*}; mu=${p#*:}; t0=$(date +%s.%N)
  $PROG -N $N -sigma $s -mu $mu -p 1 -orbit_guess straight -stab_dense $EXTRA -o "$out/d${s}_${mu}.h5" -o_overwrite > "$out/d${s}_${mu}.log" 2>&1
  rc=$?; t1=$(date +%s.%N)
  printf "sigma %s mu %s exit %d wall %.1f s\n" "$s" "$mu" $rc "$(awk "BEGIN { print $t1 - $t0 }")" >> "$out/straight-dense-runs.txt"'
cat "$out/straight-dense-runs.txt"
py=python3; [ -x /usr/bin/python3 ] && py=/usr/bin/python3
$py - $(ls "$out"/d*.h5 | grep -v "\.best\.h5$") << 'PY' | tee "$out/straight-dense.txt"
import sys, h5py, numpy as np
print("sigma     mu          leading multipliers (|m|@arg/pi)                                    unstable  leading kind")
rows = []
for path in sys.argv[1:]:
    try:
        f = h5py.File(path, "r")
        a = f["/"].attrs if "sigma" in f["/"].attrs else f["/orbit"].attrs
        s, mu = float(np.ravel(a["sigma"])[0]), float(np.ravel(a["mu"])[0])
        m = f["/floquet/multipliers"][()]
    except Exception as e:
        print(f"{path}: no multipliers ({e})"); continue
    z = m[:, 0] + 1j * m[:, 1]
    z = z[np.argsort(-np.abs(z))]
    lead = z[0]
    # the kind of the leading multiplier: where it leaves the unit circle as mu grows, the route out of the straight state
    route = "real > 0 (+1: buckling)" if abs(lead.imag) < 1e-12 and lead.real > 0 else ("real < 0 (-1: period two)" if abs(lead.imag) < 1e-12 else "complex pair (Neimark-Sacker)")
    rows.append((s, mu, "  ".join(f"{abs(w):.4f}@{np.angle(w)/np.pi:+.3f}" for w in z[:4]), int((np.abs(z) > 1).sum()), route))
for r in sorted(rows):
    print(f"{r[0]:<9g} {r[1]:<11.4g} {r[2]:<68} {r[3]:<9d} {r[4]}")
PY
