#!/usr/bin/env bash
# device_resident.sh: the resident stages of the device step (-integ_step_resident, issue #30) checked and timed in
# one device call, the card named in every log. Checks: test_cuda, test_cuda_map -test_N 256 (one period: cpu, GPU
# velocity + host LU, device LU, device inverse stage by stage, device inverse with resident stages; each against the
# cpu, with its time). Timings: one period at N = 256 with the stage-by-stage and the resident inverse solver under
# -log_view; one period at N = 128 and 192, resident GPU against this host's CPU (where -mobility_type auto should
# switch); the headline as typed with -mobility_type auto, Newton and its Floquet report.
#   usage (device): OUT=$OUT [DEADLINE=540] bash bench/device_resident.sh   (needs .bundle/bundle.tar.xz; docs/gpu.md)
case "${1:-}" in -h|--help) sed -n '2,/^[^#]/{/^#/s/^# \{0,1\}//p}' "$0"; exit 0;; esac
set -uo pipefail
DEADLINE_DEFAULT=540
. "$(dirname "$0")/device_lib.sh"
run tests.txt 60 test_cuda
run tests.txt 120 test_cuda_map -test_N 256
for r in 0 1; do
  run period.txt 40 orbitevolve -N 256 -periods 1 -mobility_type cuda -integ_step_resident $r -o /tmp/p.h5 -o_overwrite \
    -log_view
done
for n in 128 192; do
  run crossover.txt 40 orbitevolve -N $n -periods 1 -mobility_type cuda -o /tmp/c.h5 -o_overwrite
  run crossover.txt 40 orbitevolve -N $n -periods 1 -mobility_type cpu -o /tmp/c.h5 -o_overwrite
done
run headline.txt "$(left)" orbitfind -p 2 -mu 0.84e6 -snes_monitor -mobility_type auto -o /tmp/h.h5 -o_overwrite
echo "device_resident: $(( $(date +%s) - t0 )) s" | tee -a "$out/device.txt"
