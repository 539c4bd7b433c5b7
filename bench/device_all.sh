#!/usr/bin/env bash
# device_all.sh: one device call that checks and times the GPU step, then spends what is left of the call on the
# N = 256 continuation (bench/device_cont.sh), so that a single lease gives all of issue #5's checks and numbers and
# as much of #7's as fits. Every part has its own time limit inside DEADLINE seconds (default 560, under the call's
# 600); outputs (7 files; the device returns at most 8) under $OUT.
#   usage (device): OUT=$OUT [DEADLINE=560 HEADLINE=240] bash bench/device_all.sh
#   CHECKS_ONLY=1: stop after the correctness checks (test_cuda, test_ensemble, test_cuda_map); the bundle then needs
#   only those three programs.
case "${1:-}" in -h|--help) sed -n '2,/^[^#]/{/^#/s/^# \{0,1\}//p}' "$0"; exit 0;; esac
set -uo pipefail
DEADLINE_DEFAULT=560
. "$(dirname "$0")/device_lib.sh"
# correctness: the right-hand side (single, batched, ensembles of different mu) and the step matrix (assembly vs the
# CPU Jacobian, LU solves vs PETSc's); the ensemble all on the GPU vs the CPU
run tests.txt 120 test_cuda -options_left
rc_cuda=$(tail -n 1 "$out/tests.txt")
run tests.txt 60 test_ensemble -test_device
rc_ens=$(tail -n 1 "$out/tests.txt")
# the central differences of orbitfind/orbitcont go through the ensemble on the GPU (-orbit_fd_batch, on with cuda):
# only if its checks passed; otherwise the two replays one after the other
FD=()
[ "$rc_cuda" = "exit 0" ] && [ "$rc_ens" = "exit 0" ] || { FD=(-orbit_fd_batch 0); echo "ensemble checks failed: -orbit_fd_batch 0 from here on" | tee -a "$out/tests.txt"; }
# and if the device step itself failed its checks (test_cuda's step-matrix and LU parts), the implicit step's linear
# algebra stays on the host for the timings below (the velocity still runs on the GPU), so that they still measure something
grep -q -E 'FAIL step|cuSOLVER' "$out/tests.txt" && { FD+=(-integ_jacobian_type cpu); echo "device step checks failed: -integ_jacobian_type cpu from here on" | tee -a "$out/tests.txt"; }
# one period at N = 256 three ways (cpu; GPU velocity + host LU; all on the GPU): agreement and time
run tests.txt 200 test_cuda_map -test_N ${MAP_N:-256}
[ -n "${CHECKS_ONLY:-}" ] && { echo "device_all: checks only, $(( $(date +%s) - t0 )) s"; exit 0; }
# where a step's time goes with everything on the GPU (-log_view)
run evolve256_cuda.txt 60 orbitevolve -N 256 -periods 1 -mobility_type cuda "${FD[@]}" -o /tmp/e_cuda.h5 -o_overwrite -log_view
# issue #8: a sweep's points one by one and as one ensemble on the GPU
lim=$(( $(left) < 150 ? $(left) : 150 ))
[ "$lim" -gt 30 ] && EXTRA="${FD[*]}" PROG="$B/run.sh orbitsweep" N=256 NB=8 PERIODS=3 MOB=cuda timeout "$lim" bash bench/ensemble_gpu.sh > "$out/sweep_batch.txt" 2>&1
tail -n 12 "$out/sweep_batch.txt"
# the headline orbit on the GPU
lim=$(( $(left) < ${HEADLINE:-240} ? $(left) : ${HEADLINE:-240} ))
[ "$lim" -gt 30 ] && run headline_cuda.txt "$lim" orbitfind -options_file options/headline.opts -mobility_type cuda -snes_monitor "${FD[@]}" -o /tmp/headline.h5 -o_overwrite
# the rest: the straight branch at N = 256 by continuation
lim=$(left)
[ "$lim" -gt 60 ] && LIMIT=$lim OUT=$out bash bench/device_cont.sh "${FD[@]}"
echo "device_all: $(( $(date +%s) - t0 )) s"
