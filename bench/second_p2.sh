#!/usr/bin/env bash
# second_p2.sh: the paper's second period-2 orbit at mu = 0.84e6 (N = 256, sigma 0.75; Sec. III B lists two there) by
# deflation: Newton from the headline's guess with the known orbit's whole cycle deflated
# (tests/data/n256/shape-probe-8.4e5.h5, the headline's orbit in shape unknowns), then its multipliers.
#   usage: bench/second_p2.sh [build] [extra orbitfind options]   (log and orbit in bench/results/headline/)
case "${1:-}" in -h|--help) sed -n '2,/^[^#]/{/^#/s/^# \{0,1\}//p}' "$0"; exit 0;; esac
set -euo pipefail
B=${1:-build}; shift || true
export OPENBLAS_CORETYPE=Haswell
mkdir -p bench/results/headline
out=bench/results/headline/second-p2-$(hostname -s)-$(git rev-parse --short HEAD).txt
{ echo "# $(date -u +%FT%TZ) $(git rev-parse --short HEAD) $(uname -n)" \
    "$(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2)"
  set -x
  /usr/bin/time -f "wall %e s, user %U s, max RSS %M kB" "$B"/orbitfind -p 2 -mu 0.84e6 -snes_monitor \
    -orbit_deflate tests/data/n256/shape-probe-8.4e5.h5 -o /tmp/second-p2.h5 -o_overwrite "$@"; } 2>&1 | tee "$out"
