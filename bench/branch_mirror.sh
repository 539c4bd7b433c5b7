#!/usr/bin/env bash
# branch_mirror.sh BRANCH.h5 "k1 k2 ..." [N] [SIGMA]: for period-2 points of an orbitcont file, how close the two
# periods are to mirror images: each point's orbit is re-integrated over 2 periods (orbitevolve at the point's mu) and
# |k(T) + k(0)| / |k(0)| (mirror defect) and |k(2T) - k(0)| / |k(0)| (return, ~ the map error) are printed.
# usage: [PROG=build/orbitevolve] bench/branch_mirror.sh bench/results/diagram/n64/p2-branch-down.h5 "0 3 5 10 15 23" 64 0.75
case "${1:-}" in -h|--help) sed -n '2,/^[^#]/{/^#/s/^# \{0,1\}//p}' "$0"; exit 0;; esac
set -euo pipefail
file=${1:?branch file}; pts=${2:?points}; N=${3:-64}; SIGMA=${4:-0.75}
prog=${PROG:-$(cd "$(dirname "$0")/.." && pwd)/build/orbitevolve}
py=/usr/bin/python3
export OPENBLAS_CORETYPE=${OPENBLAS_CORETYPE:-Haswell} # the kernels of the tests and timings (docs/accuracy.md)
tmp=$(mktemp -d); trap 'rm -rf "$tmp"' EXIT
echo "# $file N $N sigma $SIGMA: point mu kappa_rms mirror_defect return_2T"
for k in $pts; do
  mu=$($py -c "import h5py, sys; print(repr(float(h5py.File(sys.argv[1], 'r')['/branch/points'][int(sys.argv[2]), 3])))" "$file" "$k")
  "$prog" -N "$N" -sigma "$SIGMA" -mu "$mu" -init "file:$file:$k" -periods 2 -quiet -o "$tmp/e$k.h5" > /dev/null
  $py -c "
import h5py, numpy as np, sys
K = h5py.File(sys.argv[1], 'r')['/trajectory/curvature'][...]
n = np.linalg.norm(K[0])
print('%s %.6e %.3f %.3e %.2e' % (sys.argv[2], float(sys.argv[3]), np.sqrt(np.mean(K[0] ** 2)), np.linalg.norm(K[1] + K[0]) / n, np.linalg.norm(K[2] - K[0]) / n))" "$tmp/e$k.h5" "$k" "$mu"
done
