#!/usr/bin/env bash
# ensemble_gpu.sh: what batching buys a parameter sweep (issue #8): the same orbitsweep points integrated one by one
# (-sweep_batch 1) and as one ensemble (-sweep_batch NB), wall time per point, with the velocity, step matrices and
# LUs where -mobility_type MOB puts them. NB points of one sigma, mu log-spaced over [2e5, 1.6e6], PERIODS periods. Lab axes throughout (-integ_frame lab), as the ensembles integrate, so that batch 1 and NB compare like with like.
#   usage: [PROG="unpacked/bundle/run.sh orbitsweep"] [N=256 NB=8 PERIODS=3 MOB=cuda EXTRA=<more options>] bash bench/ensemble_gpu.sh
case "${1:-}" in -h|--help) sed -n '2,/^[^#]/{/^#/s/^# \{0,1\}//p}' "$0"; exit 0;; esac
set -uo pipefail
PROG=${PROG:-build/orbitsweep}
N=${N:-256} NB=${NB:-8} PERIODS=${PERIODS:-3} MOB=${MOB:-cuda}
PY=python3 # Debian's python3 has h5py here; the device's python3 (a venv on PATH) has it there
/usr/bin/python3 -c 'import h5py' 2> /dev/null && PY=/usr/bin/python3
pts=$($PY -c "import numpy as np; print(','.join(f'{m:.6g},0.75' for m in np.geomspace(2e5, 1.6e6, $NB)))")
work=$(mktemp -d)
for batch in "$NB" 1; do
  echo "== N $N, $NB points, $PERIODS periods, -mobility_type $MOB, -sweep_batch $batch"
  s=$(date +%s.%N)
  $PROG -N "$N" -mobility_type "$MOB" -sweep_points "$pts" -sweep_periods "$PERIODS" -sweep_strobe 1 -sweep_batch "$batch" -integ_frame lab ${EXTRA:-} -sweep_dir "$work/b$batch" -quiet 2>&1 | tail -n 3
  e=$(date +%s.%N)
  $PY - "$work/b$batch" "$s" "$e" "$NB" << 'PY'
import sys, glob, h5py
d, s, e, nb = sys.argv[1], float(sys.argv[2]), float(sys.argv[3]), int(sys.argv[4])
rows = []
for p in sorted(glob.glob(d + "/mu*.h5")):
    a = h5py.File(p)["point"].attrs
    st = a["status"].decode() if isinstance(a["status"], bytes) else a["status"]
    rows.append((float(a["mu"]), st, int(a["steps"]), a.get("phase", b"?")))
print(f"  wall {e - s:.1f} s for {nb} points: {(e - s) / nb:.2f} s a point")
for r in rows:
    print(f"  mu {r[0]:.4g} {r[1]} steps {r[2]} phase {r[3].decode() if isinstance(r[3], bytes) else r[3]}")
PY
done
$PY - "$work/b$NB" "$work/b1" << 'PY'
import sys, glob, os, h5py, numpy as np
for p in sorted(glob.glob(sys.argv[2] + "/mu*.h5")):
    a, b = h5py.File(p)["point"], h5py.File(sys.argv[1] + "/" + os.path.basename(p))["point"]
    if a["positions"].shape == b["positions"].shape:
        print(f"  {os.path.basename(p)}: batched vs alone max |dR| {np.abs(a['positions'][()] - b['positions'][()]).max():.3e}")
PY
rm -rf "$work"
