#!/usr/bin/env bash
# guess_length.sh: the headline's Newton from free-evolution guesses of different lengths, side by side in one run
# (one core each): the "cheaper guess" lever of issue #29. Each run is the headline as typed with -stab 0 and the
# products by the stored tangent, its guess -orbit_guess evolve:K.
#   usage: bench/guess_length.sh [build] [K ...]   (default: build 10 20; log in bench/results/headline/)
case "${1:-}" in -h|--help) sed -n '2,/^[^#]/{/^#/s/^# \{0,1\}//p}' "$0"; exit 0;; esac
set -euo pipefail
B=${1:-build}; shift || true
[ $# -gt 0 ] || set -- 10 20
export OPENBLAS_CORETYPE=${OPENBLAS_CORETYPE:-Haswell}
mkdir -p bench/results/headline
out=bench/results/headline/guess-length-$(hostname -s)-$(git rev-parse --short HEAD).txt
tmp=$(mktemp -d)
for K in "$@"; do
  /usr/bin/time -f "wall %e s, user %U s, max RSS %M kB" "$B"/orbitfind -p 2 -mu 0.84e6 -snes_monitor -stab 0 \
    -orbit_jacobian tangent -orbit_guess evolve:"$K" -o "$tmp/g$K.h5" -o_overwrite > "$tmp/g$K.log" 2>&1 &
done
wait
{ echo "# $(date -u +%FT%TZ) $(git rev-parse --short HEAD) $(uname -n) $(nproc) cores, runs side by side: $*"
  for K in "$@"; do echo "== evolve:$K"; grep -v "SNES Function\|KSP" "$tmp/g$K.log"; done; } | tee "$out"
rm -rf "$tmp"
