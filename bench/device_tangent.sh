#!/usr/bin/env bash
# device_tangent.sh: the block tangent on the device (-integ_tangent_device, FilamentCUDATangentSteps; issues #29 and
# #30) and the force band built on the device, checked and timed in one device call, the card named in every log.
# Checks: test_cuda (the step matrix with the device band against the CPU Jacobian, the solves); test_tangent_device
# (the device block against the CPU block, same record and directions) at N = 64 with every direction (the whole
# monodromy: its multipliers too) and at N = 256 with 16 directions, each path timed. Timings: one N = 256 period with
# the band from the host ($OFCUDA_HOST_BAND) and from the device; the headline's Floquet report (the dense monodromy,
# all 510 multipliers) from its stored orbit with the velocity, the steps and the tangent on the GPU, under -log_view.
#   usage (device): OUT=$OUT [DEADLINE=480] bash bench/device_tangent.sh   (needs .bundle/bundle.tar.xz; docs/gpu.md)
case "${1:-}" in -h|--help) sed -n '2,/^[^#]/{/^#/s/^# \{0,1\}//p}' "$0"; exit 0;; esac
set -uo pipefail
DEADLINE_DEFAULT=480
. "$(dirname "$0")/device_lib.sh"
run tests.txt 40 test_cuda
run tests.txt 60 test_tangent_device -test_N 64 -test_tol 3e-6 -test_mtol 3e-6
run headline.txt 150 orbitfind -p 2 -mu 0.84e6 -snes_monitor -orbit_guess file:tests/data/n256/shape-probe-8.4e5.h5 \
  -mobility_type cuda -integ_tangent_device -o /tmp/h.h5 -o_overwrite -log_view
# N = 256: the stiff steps amplify the two assemblies' rounding more (test_tangent -check_N 256 saw 1.5e-6..5.7e-6
# between captured and replayed products, the same operations in another order)
run tests.txt 150 test_tangent_device -test_N 256 -test_k 16 -test_tol 1e-5
OFCUDA_HOST_BAND=1 run period.txt 15 orbitevolve -N 256 -periods 1 -mobility_type cuda -o /tmp/p.h5 -o_overwrite
run period.txt 15 orbitevolve -N 256 -periods 1 -mobility_type cuda -o /tmp/p.h5 -o_overwrite
echo "device_tangent: $(( $(date +%s) - t0 )) s" | tee -a "$out/device.txt"
