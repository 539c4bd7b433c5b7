#!/usr/bin/env bash
# The headline command at N = 256 (defaults: sigma 0.75, K 16), timed, with its report kept:
#   [TAG=name] bench/headline.sh [build] [extra orbitfind options]   -> bench/results/headline/headline-<host>[-<TAG>].txt and headline.h5
#   usage: [TAG=name] bench/headline.sh [build] [extra orbitfind options]
case "${1:-}" in -h|--help) sed -n '2,/^[^#]/{/^#/s/^# \{0,1\}//p}' "$0"; exit 0;; esac
set -euo pipefail
B=${1:-build}; shift || true
export OPENBLAS_CORETYPE=${OPENBLAS_CORETYPE:-Haswell} # the kernels of the tests and of every timing reported
out=bench/results/headline/headline-$(hostname -s)${TAG:+-$TAG}.txt
{ echo "# $(date -u +%FT%TZ) $(git rev-parse --short HEAD 2>/dev/null) $(uname -n) $(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2)"
  echo "# $B/orbitfind -p 2 -mu 0.84e6 -snes_monitor -o headline.h5 -o_overwrite $*"
  /usr/bin/time -f "wall %e s, user %U s, max RSS %M kB" "$B"/orbitfind -p 2 -mu 0.84e6 -snes_monitor -o headline.h5 -o_overwrite "$@"; } 2>&1 | tee "$out"
