#!/usr/bin/python3
"""Plot an orbitfind result: the p stroboscopic shapes, kappa(s), and (if present) the Floquet multipliers with
the unit circle (Debian python3-matplotlib, python3-h5py).

  examples/plot_orbit.py orbit.h5 [-o out.png]      (`plot_orbit.py orbit.h5 out.png` also works)"""
import argparse

ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
ap.add_argument("orbit", help="orbitfind output file (orbit.h5)")
ap.add_argument("out_pos", nargs="?", metavar="out.png", help="output figure (same as -o)")
ap.add_argument("-o", "--output", help="output figure (default: the input's name with .png)")
args = ap.parse_args()
if args.output and args.out_pos and args.output != args.out_pos:
    ap.error("two output names given: %s and %s" % (args.out_pos, args.output))
path = args.orbit
out = args.output or args.out_pos or path.rsplit(".", 1)[0] + ".png"

import h5py
import matplotlib
matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np

f = h5py.File(path, "r")
o = f["/orbit"]
pos, kap = o["positions"][()], o["curvature"][()]
p, N = pos.shape[0], pos.shape[1]
has_floquet = "/floquet/multipliers" in f
fig, ax = plt.subplots(1, 3 if has_floquet else 2, figsize=(15 if has_floquet else 10, 4.5))
for k in range(p):
    r = pos[k] - pos[k][0]
    ax[0].plot(r[:, 0], r[:, 1], label=f"state {k}")
ax[0].set_aspect("equal")
ax[0].set_xlabel("x / L")
ax[0].set_ylabel("y / L")
ax[0].set_title("shapes (bead 0 at the origin)")
ax[0].legend()
s = np.arange(1, N - 1) / (N - 1)
for k in range(p):
    ax[1].plot(s, kap[k], label=f"state {k}")
ax[1].set_xlabel("s / L")
ax[1].set_ylabel("kappa L")
a = o.attrs
ax[1].set_title(f"p = {int(a['periods'])}, mu = {float(a['mu']):.3g}, sigma = {float(a['sigma']):.3g}, N = {N}, "
                f"|N|/|x| = {float(a['residual_relative']):.1e}", fontsize=9)
if has_floquet:
    m = f["/floquet/multipliers"][()].reshape(-1, 2)
    t = np.linspace(0, 2 * np.pi, 400)
    ax[2].plot(np.cos(t), np.sin(t), "k-", lw=0.8)
    ax[2].plot(m[:, 0], m[:, 1], "o")
    ax[2].set_aspect("equal")
    ax[2].set_xlabel("Re")
    ax[2].set_ylabel("Im")
    ax[2].set_title(f"Floquet multipliers ({int(f['/floquet'].attrs['unstable'])} unstable)")
fig.tight_layout()
fig.savefig(out, dpi=120)
print("wrote", out)
