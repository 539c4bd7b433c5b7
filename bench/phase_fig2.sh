#!/usr/bin/env bash
# bench/phase_fig2.sh: the five panels of the paper's Fig. 2 (options/fig2-*.opts, N = 256), one orbitsweep process per
# panel, in parallel, each under `timeout`; then every panel is classified from what it has (a timed-out run leaves its
# last checkpoint, written every CKPT seconds), and the table, the figure and the logs go under $OUT.
#
#   OUT=/path/out [BIN=build/orbitsweep] [N=256] [PERIODS_A=60 PERIODS_B=30 PERIODS_C=80 PERIODS_D=80 PERIODS_E=130] [TIMEOUT=10800] [CKPT=120]
#   [MAXJOBS=5] [PANELS="a b c d e"] [EXTRA="-mobility_type cuda"] bench/phase_fig2.sh
#
# Rerunning with the same OUT continues every unfinished panel from its checkpoint (bitwise the same trajectory) and
# skips finished ones. Outputs: $OUT/fig2-<p>/ (point file + summary.h5), $OUT/fig2-<p>.log, $OUT/fig2_phases.txt,
# $OUT/fig2.png, $OUT/machine.txt. Cost at N = 256 (rodasp, dense LU, 10 snapshots per period): 124 s per period
# measured for panel B on the 2-core VM under a load of 6-8 from other jobs (20 periods: 2474 s, 105610 steps); ~30-50 s
# on an idle core. Panel E (130 periods) is then ~1.3-4.5 h, the five panels (330 periods) 2.7-11 h of CPU; the default
# TIMEOUT (3 h) stops a slow panel at its last checkpoint, and a rerun with the same OUT continues it.
#   usage: OUT=/path/out [options as environment variables, above] bench/phase_fig2.sh
case "${1:-}" in -h|--help) sed -n '2,/^[^#]/{/^#/s/^# \{0,1\}//p}' "$0"; exit 0;; esac
set -u
here=$(cd "$(dirname "$0")/.." && pwd)
OUT=${OUT:?set OUT to the output directory}
BIN=${BIN:-$here/build/orbitsweep}
N=${N:-256}
TIMEOUT=${TIMEOUT:-10800}
CKPT=${CKPT:-120}
MAXJOBS=${MAXJOBS:-5}
EXTRA=${EXTRA:-}
PY=/usr/bin/python3
export OPENBLAS_NUM_THREADS=1 OMP_NUM_THREADS=1
[ -x "$BIN" ] || { echo "phase_fig2: no program $BIN (build first, or set BIN)"; exit 1; }
mkdir -p "$OUT" || exit 1
OUT=$(cd "$OUT" && pwd)

panels=${PANELS:-a b c d e}
declare -A PAPER=([a]="periodic buckling" [b]="two-period" [c]="complex" [d]="complex" [e]="complex transient")
declare -A PER=([a]=${PERIODS_A:-60} [b]=${PERIODS_B:-30} [c]=${PERIODS_C:-80} [d]=${PERIODS_D:-80} [e]=${PERIODS_E:-130})
opts() { ls "$here"/options/fig2-$1-*.opts; }

{
  echo "date: $(date -u +%FT%TZ)"
  echo "host: $(hostname), $(nproc --all) cores, $(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2)"
  echo "commit: $(git -C "$here" rev-parse --short HEAD 2>/dev/null) $(git -C "$here" status --porcelain 2>/dev/null | grep -q . && echo '(working tree modified)')"
  echo "binary: $BIN (built from the commit above unless it is a copy from elsewhere)"
  echo "N = $N, timeout $TIMEOUT s per panel, checkpoint every $CKPT s, at most $MAXJOBS at once, extra options: $EXTRA"
} > "$OUT/machine.txt"
cat "$OUT/machine.txt"

for p in $panels; do
  while [ "$(jobs -rp | wc -l)" -ge "$MAXJOBS" ]; do wait -n; done
  (
    t0=$(date +%s.%N)
    timeout "$TIMEOUT" "$BIN" -options_file "$(opts $p)" -N "$N" -sweep_periods "${PER[$p]}" -sweep_dir "$OUT/fig2-$p" \
      -sweep_checkpoint_interval "$CKPT" -progress $EXTRA > "$OUT/fig2-$p.log" 2>&1
    rc=$?
    rm -f "$OUT/fig2-$p"/*.tmp.* # a checkpoint the timeout interrupted (the last complete one is intact)
    t1=$(date +%s.%N)
    echo "$rc $(awk "BEGIN { print $t1 - $t0 }")" > "$OUT/fig2-$p.rc"
  ) &
  echo "panel $p: mu, sigma from $(basename "$(opts $p)"), ${PER[$p]} periods, log $OUT/fig2-$p.log"
done
wait

# classify each panel from its point file (complete, or the last checkpoint of a timed-out run)
table=$OUT/fig2_phases.txt
printf "%-5s %-10s %-6s %-18s %-18s %-8s %-8s %-9s %-10s %-10s %-10s %-5s %-10s %-10s %s\n" panel mu sigma paper ours status periods exit integ_s ret_p1 between cplx disp/T rot/T swimming > "$table"
for p in $panels; do
  read -r rc wall < "$OUT/fig2-$p.rc" 2>/dev/null || { rc=none; wall=0; }
  if ! "$BIN" -options_file "$(opts $p)" -N "$N" -sweep_periods "${PER[$p]}" -sweep_dir "$OUT/fig2-$p" -sweep_assemble $EXTRA \
      > "$OUT/fig2-$p.assemble.log" 2>&1; then
    printf "%-5s %s\n" "$p" "no classification (see $OUT/fig2-$p.assemble.log)" >> "$table"
    continue
  fi
  "$PY" - "$OUT/fig2-$p/summary.h5" "$p" "${PAPER[$p]}" "$rc" "$wall" >> "$table" << 'EOF'
import sys, h5py
g = h5py.File(sys.argv[1], "r")["sweep"]
s = lambda x: x.decode() if isinstance(x, bytes) else str(x)
names, st = s(g.attrs["phase_names"]).split(","), s(g.attrs["status_names"]).split(",")
v = lambda k: g[k][()].ravel()[0]
ph = names[int(v("phase"))] + (f" (p={int(v('period'))})" if int(v("period")) > 2 else "")
print(f"{sys.argv[2]:<5} {v('mu'):<10.4g} {v('sigma'):<6g} {sys.argv[3]:<18} {ph:<18} {st[int(v('status'))]:<8} {int(v('periods')):<8} "
      f"{sys.argv[4]:<9} {v('wall_time'):<10.0f} {v('return_error_1'):<10.3e} {v('between_error'):<10.3e} {int(v('complex_periods')):<5} "
      f"{v('displacement_per_period'):<10.3e} {v('rotation_per_period'):<10.3e} {'yes' if v('swimming') else 'no'}")
EOF
done
echo "exit: of this run's process (124 = stopped by the timeout: classified from its last checkpoint; rerun with the same OUT to continue)" >> "$table"
echo "integ_s: integration wall time of the point over all runs; cplx: periods whose shape changed by > -phase_shape_tol" >> "$table"
cat "$table"
"$PY" "$here/examples/phase_diagram.py" --panels $(for p in $panels; do echo "$OUT/fig2-$p"; done) -o "$OUT/fig2.png"
