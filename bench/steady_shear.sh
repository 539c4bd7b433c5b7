#!/usr/bin/env bash
# Steady shear, the comparison with Liu et al. (PNAS 2018): one orbitevolve run per mu from the same start (straight
# along the flow, tilted 3 deg into the compressional quadrant, perturbation 1e-3 x modes 1+2+3), then the figure
# and the class table (examples/steady_shear.py).
#   usage: bench/steady_shear.sh OUT [N]        (MUS="..." overrides the mu list; BIN=path/to/orbitevolve)
# Measured on the 2-core VM at N = 64 (see the report): t = 0..50, 13 values of mu, ~4 minutes in all.
case "${1:-}" in -h|--help) sed -n '2,/^[^#]/{/^#/s/^# \{0,1\}//p}' "$0"; exit 0;; esac
set -eu
OUT=${1:?usage: bench/steady_shear.sh OUT [N]}
N=${2:-64}
BIN=${BIN:-build/orbitevolve}
PY=/usr/bin/python3
MUS=${MUS:-"1e3 2.15e3 4.64e3 1e4 2.15e4 4.64e4 1e5 2.15e5 4.64e5 1e6 2.15e6 4.64e6 1e7"}
HERE=$(cd "$(dirname "$0")/.." && pwd)
mkdir -p "$OUT"
"$PY" "$HERE/examples/steady_shear.py" start --bin "$BIN" --N "$N" --angle -3 --amp 1e-3 --modes 1,2,3 -o "$OUT/start.h5"
for mu in $MUS; do
  t0=$(date +%s.%N)
  "$BIN" -options_file "$HERE/options/steady-shear-liu.opts" -N "$N" -mu "$mu" -init "file:$OUT/start.h5:0" -quiet -o_overwrite -o "$OUT/ss_N${N}_mu$mu.h5"
  echo "steady_shear: mu $mu done in $(echo "$(date +%s.%N) - $t0" | bc) s"
done
"$PY" "$HERE/examples/steady_shear.py" plot "$OUT"/ss_N"${N}"_mu*.h5 -o "$OUT/steady_shear.png" --csv "$OUT/steady_shear.csv"
