#!/usr/bin/python3
"""Map error of one run against a reference run of the same scene, as bench/period.py measures it:
  bench/map_error.py run.h5 reference.h5   ->  max_i |R_i - R_i^ref| / L and max |kappa - kappa^ref| at the last snapshot
(for runs made by hand, e.g. the paper's Cash-Karp at N = 256, which period.py skips with --skip-ck-above)."""
import argparse, sys

ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
ap.add_argument("run", help="orbitevolve file of the run")
ap.add_argument("reference", help="orbitevolve file of the reference run (same scene, same end time)")
opt = ap.parse_args()
import h5py, numpy as np

run, ref = (h5py.File(p, "r") for p in (opt.run, opt.reference))
for k in ("N", "mu", "sigma"):
    a, b = run["/trajectory"].attrs.get(k), ref["/trajectory"].attrs.get(k)
    if a is not None and b is not None and not np.allclose(a, b):
        sys.exit(f"{k} differs: {a} against {b}")
tr, tf = float(np.ravel(run["/trajectory/time"][-1])[0]), float(np.ravel(ref["/trajectory/time"][-1])[0])
if abs(tr - tf) > 1e-9 * max(1, abs(tf)):
    sys.exit(f"last snapshots at different times: {tr} against {tf}")
dR = np.abs(run["/trajectory/positions"][-1] - ref["/trajectory/positions"][-1]).max()
dk = np.abs(run["/trajectory/curvature"][-1] - ref["/trajectory/curvature"][-1]).max()
at = run["/trajectory"].attrs
name = lambda v: v.decode() if isinstance(v, bytes) else str(v)
print(f"{name(at.get('integrator', '?'))}: t = {tr:.6g}, {int(np.ravel(at.get('steps', [-1]))[0])} steps, "
      f"wall {float(np.ravel(at.get('wall_time', [np.nan]))[0]):.1f} s: map error {dR:.3e} (max |R - R_ref| / L), kappa error {dk:.3e} (1/L)")
