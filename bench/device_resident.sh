#!/usr/bin/env bash
# device_resident.sh: the resident stages of the device step (-integ_step_resident, -integ_step_graph; issue #30)
# checked and timed in one device call, the card named in every log. Checks: test_cuda, test_cuda_map -test_N 256
# (one period: cpu, GPU velocity + host LU, device LU, device inverse stage by stage, resident stages kernel by kernel,
# resident stages as one CUDA graph a step; each against the cpu, with its time). Timings: one N = 256 period with the
# stage-by-stage, resident and graph paths under -log_view, and the graph path with at most 1 and 2 Newton-Schulz
# updates a step; one period at N = 128 and 192 on the GPU and this host's CPU (where -mobility_type auto should
# switch); the headline's Newton (-stab 0) and the headline orbit's Floquet report from its stored orbit (tests/data/n256/shape-probe-8.4e5.h5) by SLEPc
# on central differences, the two replays one after the other (resident) and as one ensemble.
#   usage (device): OUT=$OUT [DEADLINE=540] bash bench/device_resident.sh   (needs .bundle/bundle.tar.xz; docs/gpu.md)
case "${1:-}" in -h|--help) sed -n '2,/^[^#]/{/^#/s/^# \{0,1\}//p}' "$0"; exit 0;; esac
set -uo pipefail
DEADLINE_DEFAULT=540
. "$(dirname "$0")/device_lib.sh"
run tests.txt 60 test_cuda
run tests.txt 120 test_cuda_map -test_N 256
for o in "-integ_step_resident 0" "-integ_step_graph 0" "-integ_step_graph 1"; do
  run period.txt 40 orbitevolve -N 256 -periods 1 -mobility_type cuda $o -o /tmp/p.h5 -o_overwrite -log_view
done
for k in 1 2; do
  echo "OFCUDA_NS_MAX=$k" >> "$out/period.txt"
  OFCUDA_NS_MAX=$k run period.txt 40 orbitevolve -N 256 -periods 1 -mobility_type cuda -o /tmp/p.h5 -o_overwrite
done
for n in 128 192; do
  run crossover.txt 40 orbitevolve -N $n -periods 1 -mobility_type cuda -o /tmp/c.h5 -o_overwrite
  run crossover.txt 40 orbitevolve -N $n -periods 1 -mobility_type cpu -o /tmp/c.h5 -o_overwrite
done
run headline.txt 150 orbitfind -p 2 -mu 0.84e6 -snes_monitor -mobility_type auto -stab 0 -o /tmp/h.h5 -o_overwrite
orbit=tests/data/n256/shape-probe-8.4e5.h5
for b in 0 1; do
  lim=$(( $(left) / (2 - b) ))
  run floquet.txt "$lim" orbitfind -p 2 -mu 0.84e6 -orbit_guess file:$orbit -mobility_type auto -stab_tangent 0 \
    -stab_dense 0 -orbit_fd_batch $b -stab_eps_monitor -o /tmp/f$b.h5 -o_overwrite
done
echo "device_resident: $(( $(date +%s) - t0 )) s" | tee -a "$out/device.txt"
