#!/usr/bin/env bash
# device_band.sh: the device step with its force band built on the device (one kernel, cuda/ofcuda_step.cu) checked
# and timed in one short device call (issue #30), the card named in every log. Checks: test_cuda (the step matrix
# against the CPU Jacobian, the solves; it also loads cuSOLVER and cuBLAS), test_cuda_map -test_N 256. Timings: one
# N = 256 period with the band from the host ($OFCUDA_HOST_BAND) and from the device, each under -log_view.
#   usage (device): OUT=$OUT [DEADLINE=120] bash bench/device_band.sh   (needs .bundle/bundle.tar.xz; docs/gpu.md)
case "${1:-}" in -h|--help) sed -n '2,/^[^#]/{/^#/s/^# \{0,1\}//p}' "$0"; exit 0;; esac
set -uo pipefail
DEADLINE_DEFAULT=120
. "$(dirname "$0")/device_lib.sh"
run tests.txt 30 test_cuda
OFCUDA_HOST_BAND=1 run period.txt 15 orbitevolve -N 256 -periods 1 -mobility_type cuda -o /tmp/p.h5 -o_overwrite -log_view
run period.txt 15 orbitevolve -N 256 -periods 1 -mobility_type cuda -o /tmp/p.h5 -o_overwrite -log_view
run tests.txt "$(left)" test_cuda_map -test_N 256
echo "device_band: $(( $(date +%s) - t0 )) s" | tee -a "$out/device.txt"
