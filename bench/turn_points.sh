#!/usr/bin/env bash
# turn_points.sh FILE.h5 K [K ...]: the net rotation over one map of points K of an orbitcont branch file (files from
# before its turn column), each by orbitfind at the point's mu from the point's orbit with no Newton step; one line
# per point: K, mu, kappa_rms, the rotation and the residual re-evaluated at the final tolerance.
#   usage: [PROG=build/orbitfind] bench/turn_points.sh branch.h5 0 3 7 [-- extra orbitfind options]
case "${1:-}" in -h|--help) sed -n '2,/^[^#]/{/^#/s/^# \{0,1\}//p}' "$0"; exit 0;; esac
set -uo pipefail
here=$(cd "$(dirname "$0")/.." && pwd)
prog=${PROG:-$here/build/orbitfind}
file=${1:?branch file}; shift
ks=(); while [ $# -gt 0 ] && [ "$1" != "--" ]; do ks+=("$1"); shift; done; [ "${1:-}" = "--" ] && shift
export OPENBLAS_CORETYPE=${OPENBLAS_CORETYPE:-Haswell} # the kernels of the tests and timings (docs/accuracy.md)
tmp=$(mktemp -d); trap 'rm -rf "$tmp"' EXIT
read -r N sigma < <(/usr/bin/python3 -c "import h5py,sys; a=h5py.File(sys.argv[1],'r')['/branch'].attrs; print(int(a['N']), float(a['sigma']))" "$file")
for k in "${ks[@]}"; do
  read -r mu kr < <(/usr/bin/python3 -c "import h5py,sys; r=h5py.File(sys.argv[1],'r')['/branch/points'][int(sys.argv[2])]; print(repr(r[3]), r[4])" "$file" "$k")
  "$prog" -N "$N" -sigma "$sigma" -mu "$mu" -orbit_guess "file:$file:$k" -snes_max_it 0 -stab 0 "$@" -o "$tmp/o.h5" > "$tmp/log" 2>&1
  rot=$(sed -n 's/.*net rotation over 1 periods \([-+0-9.e]*\) rad.*/\1/p' "$tmp/log")
  res=$(sed -n 's/.*re-evaluated outside the solver: [-+0-9.e]* absolute, \([-+0-9.e]*\) relative.*/\1/p' "$tmp/log")
  printf "  point %3s  mu %.6e  kappa_rms %.4e  rotation %s rad  residual %s (relative)\n" "$k" "$mu" "$kr" "${rot:-?}" "${res:-?}"
done
