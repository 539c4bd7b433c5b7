#!/usr/bin/env bash
# newton_device.sh: one device call, the headline's Newton as typed (orbitfind -p 2 -mu 0.84e6 -snes_monitor -stab 0)
# three ways side by side on the GPU machine's host, each pinned to a core of its own (one core per run,
# OPENBLAS_CORETYPE=Haswell): Newton's products by frozen forward differences of the map (-orbit_jacobian fd), by the
# tangent with central velocity differences inside (the default), and with forward ones (-orbit_fd_type forward).
# Every run stops inside DEADLINE seconds (default 570). Outputs: 4 files under $OUT.
#   usage (device): OUT=$OUT COMMIT=<hash> [DEADLINE=570] bash bench/newton_device.sh
#   the bundle (.bundle/bundle.tar.xz) holds orbitfind
case "${1:-}" in -h|--help) sed -n '2,/^[^#]/{/^#/s/^# \{0,1\}//p}' "$0"; exit 0;; esac
set -uo pipefail
out=${OUT:?}
mkdir -p "$out"
export OPENBLAS_CORETYPE=Haswell
t0=$(date +%s)
left() { echo $((${DEADLINE:-570} - ($(date +%s) - t0))); }
{ nvidia-smi --query-gpu=name --format=csv,noheader 2>/dev/null | head -n 1; nproc; grep -m1 'model name' /proc/cpuinfo
  echo "commit ${COMMIT:-not given}"; date -u +%FT%TZ; } > "$out/device.txt"
[ -x unpacked/bundle/run.sh ] || { mkdir -p unpacked && tar -C unpacked -xJf .bundle/bundle.tar.xz; }
B=$PWD/unpacked/bundle
job() { # job CORE LOG ARGS...: orbitfind in the background on one core, limited to what is left of DEADLINE
  local core=$1 log=$2; shift 2
  ( echo "== core $core: orbitfind $*"
    /usr/bin/time -f "wall %e s, max RSS %M kB" timeout "$(( $(left) - 5 ))" taskset -c "$core" "$B/run.sh" orbitfind "$@"
    echo "exit $?" ) >> "$out/$log" 2>&1 &
}
HL=(-p 2 -mu 0.84e6 -snes_monitor -stab 0 -o_overwrite)
job 2 newton_fd.txt "${HL[@]}" -o /tmp/n_fd.h5 -orbit_jacobian fd
job 4 newton_tangent.txt "${HL[@]}" -o /tmp/n_tan.h5
job 6 newton_tangent_forward.txt "${HL[@]}" -o /tmp/n_tanf.h5 -orbit_fd_type forward
wait
grep -h -E "^==|CONVERGED|wall" "$out"/newton_*.txt
