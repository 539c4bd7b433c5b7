#!/usr/bin/env bash
# Passive tracers at paper scale (Sec. III D, Fig. mixing): the scene options/tracers.opts (mu = 3.3e6, sigma = 1.5,
# N = 256, release after 10 cycles) advected for CYCLES cycles, then the four figures (examples/tracers.py).
#   usage: tools/tracers.sh OUT CYCLES [JOBS]
# JOBS > 1 splits the circles over JOBS processes that each integrate the same filament (bitwise identical, checked
# when merging) and a contiguous block of circles: the tracer work, which dominates at many tracers, parallelises;
# the filament is recomputed per job. Environment overrides: N (256), CIRCLES (16), PER (128), RMIN (0.1),
# RMAX (0.8), TRANSIENT (10), STROBE (4), BIN (build/orbitevolve), EXTRA (more orbitevolve options).
# Cost, measured on the shared 2-core VM (load ~6): N = 256 takes 2890 filament steps per period, 56 s wall; the
# tracers add 4 x (tracers) x N pair evaluations per step, 2048 tracers +22 s wall per period (AVX2 kernel), so the
# paper-scale run (10 + 256 cycles, 2048 tracers) is ~6 h here, ~3 h on an idle core. N = 128, 512 tracers,
# 10 + 30 cycles: 1148 s wall. JOBS = 2 halves the tracer part; the filament part does not split.
case "${1:-}" in -h|--help) sed -n '2,/^[^#]/{/^#/s/^# \{0,1\}//p}' "$0"; exit 0;; esac
set -eu
OUT=${1:?usage: tools/tracers.sh OUT CYCLES [JOBS]}
CYCLES=${2:?usage: tools/tracers.sh OUT CYCLES [JOBS]}
JOBS=${3:-1}
N=${N:-256} CIRCLES=${CIRCLES:-16} PER=${PER:-128} RMIN=${RMIN:-0.1} RMAX=${RMAX:-0.8} TRANSIENT=${TRANSIENT:-10} STROBE=${STROBE:-4}
BIN=${BIN:-build/orbitevolve}
EXTRA=${EXTRA:-}
PY=/usr/bin/python3
HERE=$(cd "$(dirname "$0")/.." && pwd)
mkdir -p "$OUT"
PERIODS=$((TRANSIENT + CYCLES))
[ "$JOBS" -ge 1 ] && [ "$JOBS" -le "$CIRCLES" ] || { echo "tools/tracers.sh: JOBS $JOBS must be in [1, CIRCLES = $CIRCLES]"; exit 2; }
echo "tools/tracers.sh: N $N, $CIRCLES circles x $PER tracers, radii $RMIN..$RMAX, $TRANSIENT + $CYCLES periods, $JOBS job(s) -> $OUT"
files=()
pids=()
start=0
for j in $(seq 0 $((JOBS - 1))); do
  nc=$(( (CIRCLES - start) / (JOBS - j) ))
  # radii of circles start .. start+nc-1 of linspace(RMIN, RMAX, CIRCLES)
  read -r ra rb <<< "$("$PY" -c "import numpy as np; r = np.linspace($RMIN, $RMAX, $CIRCLES) if $CIRCLES > 1 else np.array([$RMIN]); print(repr(float(r[$start])), repr(float(r[$start + $nc - 1])))")"
  f="$OUT/tracers_job$j.h5"
  files+=("$f")
  ( t0=$(date +%s)
    "$BIN" -options_file "$HERE/options/tracers.opts" -N "$N" -periods "$PERIODS" -strobe "$STROBE" -tracers_start_period "$TRANSIENT" \
      -tracers_circles "$nc" -tracers_per_circle "$PER" -tracers_radius_min "$ra" -tracers_radius_max "$rb" $EXTRA -o_overwrite -o "$f" > "$OUT/tracers_job$j.log" 2>&1
    echo "tools/tracers.sh: job $j (circles $start..$((start + nc - 1)), radii $ra..$rb) done in $(( $(date +%s) - t0 )) s" ) &
  pids+=($!)
  start=$((start + nc))
done
fail=0
for p in "${pids[@]}"; do wait "$p" || fail=1; done
[ $fail -eq 0 ] || { echo "tools/tracers.sh: a job failed (see $OUT/tracers_job*.log)"; exit 1; }
"$PY" "$HERE/examples/tracers.py" "${files[@]}" --outdir "$OUT" | tee "$OUT/tracers_summary.txt"
