#!/usr/bin/env bash
# turn_check.sh: curvature-space fixed points that return turned are not periodic orbits of the filament (docs/limits.md,
# src/stability.c). Two cases, each in curvature and in shape unknowns, with the multipliers:
#   N = 64, sigma 0.5, mu 6.44e5, -p 2 from 20 periods of free evolution (the Fig. 3 grid's two-period point);
#   the N = 32 quick start (options/quickstart.opts), and shape-space Newton from 100, 400 and 1500 periods of free
#   evolution (does the filament settle on a period-1 orbit?); N = 64, sigma 0.75, mu 8.4e5 from 30 and 300 periods;
#   the straight orbit in both unknowns.
# Prints the lines that matter of each report; the full reports go to OUT (default .).
#   usage: [PROG=build/orbitfind] [OUT=.] bench/turn_check.sh
case "${1:-}" in -h|--help) sed -n '2,/^[^#]/{/^#/s/^# \{0,1\}//p}' "$0"; exit 0;; esac
set -uo pipefail
here=$(cd "$(dirname "$0")/.." && pwd)
prog=${PROG:-$here/build/orbitfind}
out=${OUT:-.}
mkdir -p "$out"
export OPENBLAS_CORETYPE=${OPENBLAS_CORETYPE:-Haswell} # the kernels of the tests and timings (docs/accuracy.md)
keep='^Orbit|CONVERGED|guess:|net rotation|turn of|outside the unit|^ +[0-3]: |WARNING: the orbit returns'
run() { # run TAG ARGS...
  local tag=$1; shift
  echo "== $tag: orbitfind $*"
  /usr/bin/time -f "  wall %e s" "$prog" "$@" -o "$out/$tag.h5" -o_overwrite > "$out/$tag.log" 2>&1
  grep -E "$keep" "$out/$tag.log" | cut -c1-160; grep -E "^  wall" "$out/$tag.log"
}
two=(-N 64 -sigma 0.5 -mu 643701 -p 2 -orbit_guess evolve:20 -stab 1)
run n64p2-curvature "${two[@]}" -orbit_space curvature
run n64p2-shape "${two[@]}" -orbit_space shape
qs=(-options_file "$here/options/quickstart.opts")
run qs-curvature "${qs[@]}"
for n in 100 400 1500; do run qs-shape-evolve$n "${qs[@]}" -orbit_space shape -orbit_guess evolve:$n -snes_max_it 30 -stab 0; done
# N = 64, sigma 0.75, mu 8.4e5: 30 periods of free evolution end two-period, 300 end near a period-1 orbit that shape
# unknowns find (unturned, but moving: a swimming orbit)
for n in 30 300; do run n64-s075-shape-evolve$n -N 64 -sigma 0.75 -mu 8.4e5 -orbit_space shape -orbit_guess evolve:$n -snes_max_it 20 -stab 0; done
# the straight orbit (N = 32, sigma 0.75, mu 1.5e5, dense multipliers) in both unknowns: shape space has the rigid
# rotation's multiplier 1 besides curvature space's, which agree with its others to the bond-strain error (~1e-3 at N = 32)
for sp in curvature shape; do run straight-$sp -N 32 -sigma 0.75 -mu 1.5e5 -orbit_guess straight -orbit_space $sp -stab_dense 1; done
