#!/usr/bin/env bash
# device_step.sh: the device step's checks and timings in one device call (issue #30), with the card named in every
# log. Checks: test_cuda (right-hand side; step matrix; LU and inverse solves against PETSc's LU), test_ensemble
# -test_device (the inverse solver), test_cuda_map -test_N 256 (one period: cpu, GPU velocity + host LU, device LU, device
# inverse; each against the cpu). Timings: one period at N = 256 with each solver under -log_view, the inverse solver
# with at most 2 and 3 Newton-Schulz updates a step, a sweep of 8 points as one ensemble and one by one
# (bench/ensemble_gpu.sh), one period at N = 64 and 128 on the GPU and the host CPU (where -mobility_type auto should
# switch), and the headline orbit on the GPU.
#   usage (device): OUT=$OUT [DEADLINE=540] bash bench/device_step.sh   (needs .bundle/bundle.tar.xz; docs/gpu.md)
case "${1:-}" in -h|--help) sed -n '2,/^[^#]/{/^#/s/^# \{0,1\}//p}' "$0"; exit 0;; esac
set -uo pipefail
DEADLINE_DEFAULT=540
. "$(dirname "$0")/device_lib.sh"
run tests.txt 60 test_cuda
run tests.txt 60 test_ensemble -test_device -integ_step_solver inverse
run tests.txt 200 test_cuda_map -test_N 256
for s in lu inverse; do
  run period.txt 40 orbitevolve -N 256 -periods 1 -mobility_type cuda -integ_step_solver $s -o /tmp/p.h5 -o_overwrite -log_view
done
for k in 2; do
  echo "OFCUDA_NS_MAX=$k" >> "$out/period.txt"
  OFCUDA_NS_MAX=$k run period.txt 40 orbitevolve -N 256 -periods 1 -mobility_type cuda -integ_step_solver inverse -o /tmp/p.h5 -o_overwrite
done
# where the GPU starts to pay (-mobility_type auto): one period at N = 64 and 128, GPU and this host's CPU
for n in 64 128; do
  run crossover.txt 40 orbitevolve -N $n -periods 1 -mobility_type cuda -o /tmp/c.h5 -o_overwrite
  run crossover.txt 40 orbitevolve -N $n -periods 1 -mobility_type cpu -o /tmp/c.h5 -o_overwrite
done
# a sweep of 8 points x 3 periods at N = 256, as one ensemble (-sweep_batch 8) and one by one
lim=$(( $(left) < ${SWEEP:-100} ? $(left) : ${SWEEP:-100} ))
[ "$lim" -gt 30 ] && PROG="$B/run.sh orbitsweep" N=256 NB=8 PERIODS=3 MOB=cuda timeout "$lim" bash bench/ensemble_gpu.sh > "$out/sweep.txt" 2>&1
sed -i "1i [$gpu]" "$out/sweep.txt"; tail -n 12 "$out/sweep.txt"
run headline.txt "$(left)" orbitfind -p 2 -mu 0.84e6 -snes_monitor -mobility_type cuda -integ_step_solver inverse -o /tmp/h.h5 -o_overwrite
echo "device_step: $(( $(date +%s) - t0 )) s" | tee -a "$out/device.txt"
