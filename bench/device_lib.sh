#!/usr/bin/env bash
# device_lib.sh: what the one-call device scripts (bench/device_all.sh, bench/device_step.sh) share, sourced by them
# on the device: $out (= $OUT, created), the bundle unpacked into unpacked/bundle ($B), $gpu (the card and driver)
# and $out/device.txt naming it, OPENBLAS_CORETYPE (Haswell unless set), left (seconds left of DEADLINE, default
# $DEADLINE_DEFAULT) and
#   run LOG LIMIT PROG ARGS...: runs the bundle's PROG under the limit (never past DEADLINE), appends its output,
#   wall time and exit code to $out/LOG and prints the last lines.
#   usage: DEADLINE_DEFAULT=560; . "$(dirname "$0")/device_lib.sh"
case "${1:-}" in -h|--help) sed -n '2,/^[^#]/{/^#/s/^# \{0,1\}//p}' "${BASH_SOURCE[0]}"; exit 0;; esac
out=${OUT:?}
mkdir -p "$out"
t0=$(date +%s)
left() { echo $((${DEADLINE:-${DEADLINE_DEFAULT:-560}} - ($(date +%s) - t0))); }
gpu=$(nvidia-smi --query-gpu=name,driver_version --format=csv,noheader 2>/dev/null | head -n 1)
{ echo "${gpu:-no GPU visible}"; nproc; grep -m1 'model name' /proc/cpuinfo; git rev-parse HEAD 2>/dev/null
  ls /usr/local/cuda/lib64/libcusolver.so* /usr/local/cuda/lib64/libcublas.so* 2>&1; } > "$out/device.txt"
[ -x unpacked/bundle/run.sh ] || { mkdir -p unpacked && tar -C unpacked -xJf .bundle/bundle.tar.xz; }
B=$PWD/unpacked/bundle
export OPENBLAS_CORETYPE=${OPENBLAS_CORETYPE:-Haswell} # the kernels of the tests and timings (docs/accuracy.md)
run() {
  local log=$1 lim=$2; shift 2
  [ "$lim" -gt "$(left)" ] && lim=$(left)
  [ "$lim" -gt 5 ] || { echo "== $* skipped: no time left" | tee -a "$out/$log"; return; }
  echo "== $* [$gpu] (limit ${lim} s)" | tee -a "$out/$log"
  /usr/bin/time -f "wall %e s" timeout "$lim" "$B/run.sh" "$@" >> "$out/$log" 2>&1
  echo "exit $?" >> "$out/$log"
  tail -n 4 "$out/$log"
}
