#!/usr/bin/env bash
# gpu.sh: everything orbitfind runs on a GPU machine without PETSc, from the repository root, through a bundle of
# the programs and their shared libraries (docs/gpu.md, "Running where PETSc is not installed"): the CUDA test, the kernel harness (correctness, one-filament latency,
# batched throughput) and the orbit runs. Every section names the card it ran on.
#   usage: bench/gpu.sh [all|test|kernel|orbit|headline]      results also go to $OUT (or ./gpu-out)
# headline (not part of all): the issue's `orbitfind -p 2 -mu 0.84e6` at N = 256 (options/headline.opts) with the CUDA
# backend, under `timeout $HEADLINE_TIMEOUT` (default 540 s, inside one device call); a run stopped by it still shows
# the Newton monitor up to there and exits 124.
# Needs a bundle ($BUNDLE, default .bundle/bundle.tar.xz) holding bin/test_cuda (and bin/orbitfind for
# the orbit section), and .gpubin/gpu_kernel_bench (built with the nvcc line below when missing).
case "${1:-}" in -h|--help) sed -n '2,/^[^#]/{/^#/s/^# \{0,1\}//p}' "$0"; exit 0;; esac
set -uo pipefail
what=${1:-all}
out=${OUT:-$PWD/gpu-out}
mkdir -p "$out"
status=0

# nvidia-smi before any env.sh: the bundle's libraries must not come first for it
gpu=$(nvidia-smi --query-gpu=name,driver_version --format=csv,noheader 2>/dev/null | head -n 1)
gpu=${gpu:-"no GPU visible"}
section() { printf '\n== %s [%s]\n' "$1" "$gpu"; }
# the device step loads cuSOLVER at run time (cuda/ofcuda_step.cu): say where this machine has it
echo "cuSOLVER here: $(ls /usr/local/cuda/lib64/libcusolver.so* 2>/dev/null | tr '\n' ' ')$(ldconfig -p 2>/dev/null | grep -c libcusolver) in ldconfig"

bundle=${BUNDLE:-.bundle/bundle.tar.xz}
if [ -f "$bundle" ] && [ ! -x unpacked/bundle/run.sh ]; then
  mkdir -p unpacked && tar -C unpacked -xJf "$bundle"
fi
B=$PWD/unpacked/bundle

run_bundled() { # run_bundled LOG PROG ARGS...: one rank through the bundle, log kept under $out
  local log=$1; shift
  if [ ! -x "$B/run.sh" ] || [ ! -x "$B/bin/$1" ]; then
    echo "missing: $B/bin/$1 (pack it into $bundle)"
    status=1
    return 1
  fi
  "$B/run.sh" "$@" 2>&1 | tee "$out/$log"
  local rc=${PIPESTATUS[0]}
  echo "exit $rc"
  [ "$rc" = 0 ] || [ "$rc" = 77 ] || status=1
  return 0
}

if [ "$what" = all ] || [ "$what" = test ]; then
  section "test_cuda: CUDA vs CPU right-hand side, 1e-12 relative"
  run_bundled test_cuda.txt test_cuda -options_left
fi

if [ "$what" = all ] || [ "$what" = kernel ]; then
  section "gpu_kernel_bench: check, latency, throughput"
  if [ ! -x .gpubin/gpu_kernel_bench ]; then
    mkdir -p .gpubin
    nvcc -O3 -arch=sm_90 -Icuda bench/gpu_kernel_bench.cu cuda/ofcuda.cu cuda/ofcuda_step.cu -ldl -o .gpubin/gpu_kernel_bench || status=1
  fi
  .gpubin/gpu_kernel_bench all 2>&1 | tee "$out/gpu_kernel_bench.txt"
  if [ "${PIPESTATUS[0]}" != 0 ]; then
    status=1
    # diagnosis: the same checks with one Newton step on the device rsqrt (nvcc -DOFC_RSQRT_REFINE)
    [ -x .gpubin/gpu_kernel_bench_refine ] && .gpubin/gpu_kernel_bench_refine check 2>&1 | tee "$out/gpu_kernel_bench_refine.txt"
  fi
fi

if [ "$what" = all ] || [ "$what" = orbit ]; then
  section "orbit runs"
  run_bundled test_cuda_map.txt test_cuda_map -test_N 256
  # one period at N = 256: where the time goes (-log_view events FilRHS, FilJacobian, PCSetUp on the host;
  # DeviceStepFactor, DeviceStepSolve with the step on the device): all on the host CPU, the GPU velocity with the host LU,
  # and velocity, Jacobian, LU and solves on the GPU (the default with -mobility_type cuda)
  run_bundled evolve256_cpu.txt orbitevolve -N 256 -periods 1 -mobility_type cpu -integ_frame lab -o /tmp/evolve256_cpu.h5 -o_overwrite -log_view
  run_bundled evolve256_cuda_hostlu.txt orbitevolve -N 256 -periods 1 -mobility_type cuda -integ_jacobian_type cpu -o /tmp/evolve256_cuda_hostlu.h5 -o_overwrite -log_view
  run_bundled evolve256_cuda.txt orbitevolve -N 256 -periods 1 -mobility_type cuda -o /tmp/evolve256_cuda.h5 -o_overwrite -log_view
fi

if [ "$what" = headline ]; then
  section "headline: orbitfind -options_file options/headline.opts -mobility_type cuda"
  HEADLINE_TIMEOUT=${HEADLINE_TIMEOUT:-540}
  if [ -x "$B/bin/orbitfind" ]; then
    /usr/bin/time -f "headline wall %e s" timeout "$HEADLINE_TIMEOUT" "$B/run.sh" orbitfind -options_file options/headline.opts \
      -mobility_type cuda -snes_monitor -o /tmp/headline_cuda.h5 -o_overwrite 2>&1 | tee "$out/headline_cuda.txt"
    echo "exit ${PIPESTATUS[0]} (124: stopped by the timeout)"
  else
    echo "missing: $B/bin/orbitfind"
    status=1
  fi
fi

section "done: status $status"
exit $status
