#!/usr/bin/env bash
# tangent_device.sh: one device call. The GPU checks (test_cuda, test_cuda_map), and on the host's CPU, each run pinned
# to a core of its own (one core per run, OPENBLAS_CORETYPE=Haswell, as on the 2-core VM), side by side in the same
# call: the derivative's cost against the map's (bench_tangent_cost at N = 256), and the headline as typed
# (orbitfind -p 2 -mu 0.84e6 -snes_monitor) with Newton's products by frozen differences (-orbit_jacobian fd) and by
# the tangent (the default), Newton alone (-stab 0), and the tangent run with its Floquet report, end to end.
# Every run stops inside DEADLINE seconds (default 570, under the call's 600). Outputs: 7 files under $OUT.
#   usage (device): OUT=$OUT COMMIT=<hash> [DEADLINE=570] bash bench/tangent_device.sh
#   the bundle (.bundle/bundle.tar.xz) holds orbitfind, test_cuda, test_cuda_map and bench_tangent_cost
case "${1:-}" in -h|--help) sed -n '2,/^[^#]/{/^#/s/^# \{0,1\}//p}' "$0"; exit 0;; esac
set -uo pipefail
out=${OUT:?}
mkdir -p "$out"
export OPENBLAS_CORETYPE=Haswell
t0=$(date +%s)
left() { echo $((${DEADLINE:-570} - ($(date +%s) - t0))); }
gpu=$(nvidia-smi --query-gpu=name,driver_version --format=csv,noheader 2>/dev/null | head -n 1)
{ echo "${gpu:-no GPU visible}"; nproc; grep -m1 'model name' /proc/cpuinfo; git rev-parse --short HEAD 2>/dev/null
  echo "commit ${COMMIT:-not given}"; date -u +%FT%TZ; } > "$out/device.txt"
[ -x unpacked/bundle/run.sh ] || { mkdir -p unpacked && tar -C unpacked -xJf .bundle/bundle.tar.xz; }
B=$PWD/unpacked/bundle
job() { # job CORE LOG PROG ARGS...: in the background on one core, limited to what is left of DEADLINE
  local core=$1 log=$2; shift 2
  ( echo "== core $core: $* [$gpu]"
    /usr/bin/time -f "wall %e s, max RSS %M kB" timeout "$(( $(left) - 5 ))" taskset -c "$core" "$B/run.sh" "$@"
    echo "exit $?" ) >> "$out/$log" 2>&1 &
}
HL=(orbitfind -p 2 -mu 0.84e6 -snes_monitor -o_overwrite)
job 2 hl_fd.txt "${HL[@]}" -o /tmp/hl_fd.h5 -stab 0 -orbit_jacobian fd
job 3 hl_tangent.txt "${HL[@]}" -o /tmp/hl_tan.h5 -stab 0
job 4 hl_full.txt "${HL[@]}" -o /tmp/hl_full.h5
job 5 cost256.txt bench_tangent_cost -N 256 -k 16 -reps 2
job 6 cost64.txt bench_tangent_cost -N 64 -k 16 -reps 3
( taskset -c 8-11 "$B/run.sh" test_cuda -options_left; echo "exit $?"
  timeout 240 taskset -c 8-11 "$B/run.sh" test_cuda_map -test_N 256; echo "exit $?" ) > "$out/tests.txt" 2>&1 &
wait
tail -n 3 "$out"/*.txt
