#!/usr/bin/env bash
# period_cpu.sh: one default period (orbitevolve -periods 1, the default scene and frame) on the CPU for each N, one
# job at a time, with the machine, kernels and commit in a header; the CPU side of the GPU's crossover and speed-up
# (bench/RESULTS.md, section 3).
#   usage: [BIN=build] [NS="128 192 256"] bash bench/period_cpu.sh
case "${1:-}" in -h|--help) sed -n '2,/^[^#]/{/^#/s/^# \{0,1\}//p}' "$0"; exit 0;; esac
set -uo pipefail
BIN=${BIN:-build}
export OPENBLAS_CORETYPE=${OPENBLAS_CORETYPE:-Haswell} # the kernels of the tests and timings (docs/accuracy.md)
echo "# $(date -u +%FT%TZ) $(git -C "$(dirname "$0")" rev-parse --short HEAD 2>/dev/null) $(nproc) cores$(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2), OPENBLAS_CORETYPE=$OPENBLAS_CORETYPE"
for n in ${NS:-128 192 256}; do
  echo "== N $n"
  "$BIN/orbitevolve" -N "$n" -periods 1 -o "/tmp/period_cpu_$$.h5" -o_overwrite 2>&1 | grep -E "^Integrator|^Done"
done
rm -f "/tmp/period_cpu_$$.h5"
