#!/usr/bin/env bash
# device_band.sh: the device step with its force band built on the device (one kernel, cuda/ofcuda_step.cu) checked
# and timed in one device call (issue #30), the card named in every log. Checks: test_cuda (the step matrix against
# the CPU Jacobian), test_ensemble -test_device, test_cuda_map -test_N 256. Timings: one N = 256 period with the band
# from the host ($OFCUDA_HOST_BAND) and from the device under -log_view; the headline's Newton (-stab 0); then, from the
# stored headline orbit, its Floquet report by SLEPc on central differences (resident replays) for the time left.
#   usage (device): OUT=$OUT [DEADLINE=380] bash bench/device_band.sh   (needs .bundle/bundle.tar.xz; docs/gpu.md)
case "${1:-}" in -h|--help) sed -n '2,/^[^#]/{/^#/s/^# \{0,1\}//p}' "$0"; exit 0;; esac
set -uo pipefail
DEADLINE_DEFAULT=380
. "$(dirname "$0")/device_lib.sh"
run tests.txt 40 test_cuda
run tests.txt 60 test_ensemble -test_device
run tests.txt 80 test_cuda_map -test_N 256
OFCUDA_HOST_BAND=1 run period.txt 30 orbitevolve -N 256 -periods 1 -mobility_type cuda -o /tmp/p.h5 -o_overwrite -log_view
run period.txt 30 orbitevolve -N 256 -periods 1 -mobility_type cuda -o /tmp/p.h5 -o_overwrite -log_view
run headline.txt 120 orbitfind -p 2 -mu 0.84e6 -snes_monitor -mobility_type auto -stab 0 -o /tmp/h.h5 -o_overwrite
run floquet.txt "$(left)" orbitfind -p 2 -mu 0.84e6 -orbit_guess file:tests/data/n256/shape-probe-8.4e5.h5 \
  -mobility_type auto -stab_tangent 0 -stab_dense 0 -stab_eps_monitor -o /tmp/f.h5 -o_overwrite
echo "device_band: $(( $(date +%s) - t0 )) s" | tee -a "$out/device.txt"
