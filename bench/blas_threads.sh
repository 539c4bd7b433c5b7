#!/usr/bin/env bash
# blas_threads.sh: the block tangent (the dense monodromy's work: GEMMs and getrs with k right-hand sides) with
# Debian's serial OpenBLAS against its threaded build (libopenblas0-pthread, a user's choice: install it and select it
# with update-alternatives, or point LD_LIBRARY_PATH at its directory as here), side by side in one run on this
# machine. Runs test_tangent_device -test_emulate -test_N N (one period, every shape direction): it times the CPU block
# (src/tangent.c) and the device object's block run on the host, and checks that they agree.
#   usage: bench/blas_threads.sh [build] [N ...]     (default: build 64 128; output bench/results/tangent/)
case "${1:-}" in -h|--help) sed -n '2,/^[^#]/{/^#/s/^# \{0,1\}//p}' "$0"; exit 0;; esac
set -euo pipefail
B=${1:-build}; shift || true
[ $# -gt 0 ] || set -- 64 128
export OPENBLAS_CORETYPE=Haswell
P=/usr/lib/x86_64-linux-gnu/openblas-pthread
[ -e $P/libblas.so.3 ] || { echo "blas_threads.sh: $P not found (apt-get install libopenblas0-pthread)"; exit 1; }
mkdir -p bench/results/tangent
out=bench/results/tangent/blas-threads-$(hostname -s).txt
{ echo "# $(date -u +%FT%TZ) $(git rev-parse --short HEAD) $(uname -n) $(nproc) cores" \
    "$(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2)"
  for N in "$@"; do
    T="-test_emulate -test_N $N -test_tol 1e-5 -test_mtol 1e-5" # the comparison is test_tangent_device's; here the time
    echo "== N = $N, serial OpenBLAS"; "$B"/tests/test_tangent_device $T
    for t in 1 2; do
      echo "== N = $N, threaded OpenBLAS, OPENBLAS_NUM_THREADS=$t"
      OPENBLAS_NUM_THREADS=$t LD_LIBRARY_PATH=$P "$B"/tests/test_tangent_device $T
    done
  done; } 2>&1 | tee "$out"
