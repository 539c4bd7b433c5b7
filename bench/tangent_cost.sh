#!/usr/bin/env bash
# The derivative's cost against the map's, the products side by side in one run (bench/tangent_cost.c): one map, one
# frozen forward-difference product (Newton's default product), the stored tangent (set-up, one product, Newton's
# product), blocks of K directions by the stored and the exact-Jacobian paths, at each N given; one core, Haswell
# kernels. Output: bench/results/tangent/cost-<host>.txt
#   usage: bench/tangent_cost.sh [build] [N ...]     (default: build 64 256)
case "${1:-}" in -h|--help) sed -n '2,/^[^#]/{/^#/s/^# \{0,1\}//p}' "$0"; exit 0;; esac
set -euo pipefail
B=${1:-build}; shift || true
[ $# -gt 0 ] || set -- 64 256
export OPENBLAS_CORETYPE=Haswell
cmake --build "$B" --target bench_tangent_cost > /dev/null
mkdir -p bench/results/tangent
out=bench/results/tangent/cost-$(hostname -s).txt
{ echo "# $(date -u +%FT%TZ) $(git rev-parse --short HEAD) $(uname -n) $(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2)"
  for N in "$@"; do taskset -c 0 "$B"/bench_tangent_cost -N "$N" -ndir "${NDIR:-16}" -reps 2; done; } 2>&1 | tee "$out"
