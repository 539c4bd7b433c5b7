#!/usr/bin/env bash
# The tangent's checks of tests/test_tangent.c at a large N (default 256), which CI cannot afford: against the central
# frozen difference at five steps, 1e-3..1e-7 (its O(h^2) fall; its best agreement within 3e-6 or twice its own
# error, min |D(h) - D(h/10)|, which rough random directions make large at this N), block vs single products,
# linearity, the stored and captured paths; shape and curvature unknowns, buckled and straight starts of the default
# scene. One core, Haswell kernels. Output: bench/results/tangent/check-n<N>-<host>.txt
#   usage: bench/tangent_check.sh [build] [N]     (default: build 256)
case "${1:-}" in -h|--help) sed -n '2,/^[^#]/{/^#/s/^# \{0,1\}//p}' "$0"; exit 0;; esac
set -euo pipefail
B=${1:-build}; N=${2:-256}
export OPENBLAS_CORETYPE=Haswell
cmake --build "$B" --target test_tangent > /dev/null
mkdir -p bench/results/tangent
out=bench/results/tangent/check-n$N-$(hostname -s).txt
{ echo "# $(date -u +%FT%TZ) $(git rev-parse --short HEAD) $(uname -n) $(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2)"
  /usr/bin/time -f "wall %e s" taskset -c 0 "$B"/tests/test_tangent -check_N "$N"; } 2>&1 | tee "$out"
