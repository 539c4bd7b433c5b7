#!/usr/bin/env bash
# paper_point.sh: one of the paper's map solutions (Sec. III B, N = 256, sigma 0.75) found by orbitfind in shape
# unknowns from free evolution, with its multipliers (the dense report unless the options say otherwise), timed.
#   usage: [GUESS=evolve:15] bench/paper_point.sh [build] MU P [extra orbitfind options]
#          (log bench/results/orbits/paper-MU-pP-<host>-<commit>.txt; orbit in /tmp)
case "${1:-}" in -h|--help) sed -n '2,/^[^#]/{/^#/s/^# \{0,1\}//p}' "$0"; exit 0;; esac
set -euo pipefail
B=${1:-build}; mu=${2:?MU}; p=${3:?P}; shift 3
export OPENBLAS_CORETYPE=${OPENBLAS_CORETYPE:-Haswell}
mkdir -p bench/results/orbits
out=bench/results/orbits/paper-$mu-p$p-$(hostname -s)-$(git rev-parse --short HEAD).txt
{ echo "# $(date -u +%FT%TZ) $(git rev-parse --short HEAD) $(uname -n)" \
    "$(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2)"
  set -x
  /usr/bin/time -f "wall %e s, user %U s, max RSS %M kB" "$B"/orbitfind -N 256 -sigma 0.75 -mu "$mu" -p "$p" \
    -orbit_space shape -orbit_guess "${GUESS:-evolve:15}" -snes_monitor -o /tmp/paper-$mu-p$p.h5 -o_overwrite "$@"
} 2>&1 | tee "$out"
