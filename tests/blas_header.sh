#!/usr/bin/env bash
# blas_header.sh RUN ORBITEVOLVE: the run header names the OpenBLAS kernels of an implicit step's dense LU, and gives
# the OPENBLAS_CORETYPE hint exactly when the CPU has AVX-512 and the kernels are AVX2 ones (here forced to Haswell);
# an explicit scene (Cash-Karp) has no LU and no such line. Skipped (77) where the BLAS is not OpenBLAS.
set -u
run=$1 evolve=$2
ldd "$evolve" | grep -q openblas || { echo "blas_header: the BLAS is not OpenBLAS: skipped"; exit 77; }
src=$(cd "$(dirname "$0")/.." && pwd)
fail=0
out=$(OPENBLAS_CORETYPE=Haswell "$run" "$evolve" -N 8 -periods 1 -o blas_header.h5 -o_overwrite 2>&1) || { echo "$out"; echo "blas_header: FAIL: exit code"; exit 1; }
echo "$out" | grep -E "Integrator|dense LU"
echo "$out" | grep -q "dense LU: OpenBLAS, Haswell kernels" || { echo "blas_header: FAIL: no 'dense LU: OpenBLAS, Haswell kernels' line"; fail=1; }
if grep -q -w avx512f /proc/cpuinfo; then
  echo "$out" | grep -q "OPENBLAS_CORETYPE=SkylakeX" || { echo "blas_header: FAIL: AVX-512 CPU with Haswell kernels but no hint"; fail=1; }
else
  echo "$out" | grep -q "OPENBLAS_CORETYPE" && { echo "blas_header: FAIL: a hint without AVX-512"; fail=1; }
fi
out=$("$run" "$evolve" -N 8 -periods 1 -options_file "$src/options/paper-cashkarp.opts" -o blas_header.h5 -o_overwrite 2>&1) || { echo "$out"; echo "blas_header: FAIL: exit code (Cash-Karp)"; exit 1; }
echo "$out" | grep -q "dense LU" && { echo "blas_header: FAIL: a dense-LU line for an explicit method"; fail=1; }
[ $fail -eq 0 ] && echo "blas_header: OK"
exit $fail
