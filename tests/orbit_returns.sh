#!/usr/bin/env bash
# orbit_returns.sh EVOLVE ORBIT.h5 P TOL pass|fail [OPTIONS...]: re-integrates an orbitfind orbit from its written positions
# (orbitevolve -init file:ORBIT.h5:0) over its P periods and checks that the filament returns: the positions
# relative to bead 0 and the end-to-end orientation after P periods equal those at the start to TOL (L and rad).
# OPTIONS (the orbit's model: -N, -mu, -sigma) go to orbitevolve. With "fail" the check must fail instead (a curvature fixed point that turns is not an orbit of the filament).
set -u
evolve=$1 orbit=$2 p=$3 tol=$4 mode=$5
shift 5
out=$(mktemp -d)
trap 'rm -rf "$out"' EXIT
"$evolve" -init "file:$orbit:0" -periods "$p" -strobe 1 -o "$out/ret.h5" -quiet "$@" > "$out/log" 2>&1 \
  || { cat "$out/log"; echo "orbit_returns: FAIL: orbitevolve exited non-zero"; exit 1; }
/usr/bin/python3 - "$orbit" "$out/ret.h5" "$p" "$tol" "$mode" <<'PY'
import sys, h5py, numpy as np
orbit, run, p, tol, mode = sys.argv[1], sys.argv[2], int(sys.argv[3]), float(sys.argv[4]), sys.argv[5]
with h5py.File(run, "r") as f:
    R = f["/trajectory/positions"][...]
dim = R.shape[2] if R.ndim == 3 else 2
R = R.reshape(R.shape[0], -1, dim)
a, b = R[0] - R[0][0], R[p] - R[p][0]
shape_err = np.abs(b - a).max()
ang = lambda X: np.arctan2(X[-1, 1] - X[0, 1], X[-1, 0] - X[0, 0])
turn = abs((ang(R[p]) - ang(R[0]) + np.pi) % (2 * np.pi) - np.pi)
ok = shape_err <= tol and turn <= tol
print(f"orbit_returns: {orbit}: after {p} period(s) the shape misses by {shape_err:.3e} L, the orientation by {turn:.3e} rad "
      f"(tolerance {tol:g}; expected to {'fail' if mode == 'fail' else 'pass'})")
sys.exit(0 if ok == (mode != "fail") else 1)
PY
