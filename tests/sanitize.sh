#!/usr/bin/env bash
# sanitize.sh [CTEST ARGS...]: builds the code with -DORBITFIND_SANITIZE=ON (ASan + UBSan, halting at the first
# error) in build-sanitize next to the sources and runs the test suite there. Leak detection is off: MPI and
# OpenBLAS keep allocations to the end of the process; leaks of PETSc objects are checked by -malloc_dump in the
# tests (tests/malloc_dump_check.sh). Extra arguments go to ctest, e.g. -L robust or -E fd_refine (too slow).
set -eu
src=$(cd "$(dirname "$0")/.." && pwd)
build=$src/build-sanitize
cmake -S "$src" -B "$build" -DCMAKE_BUILD_TYPE=Release -DORBITFIND_SANITIZE=ON -DORBITFIND_ENABLE_CUDA=OFF > /dev/null
cmake --build "$build" -j2
export ASAN_OPTIONS=detect_leaks=0:halt_on_error=1:abort_on_error=1
export UBSAN_OPTIONS=halt_on_error=1:print_stacktrace=1
cd "$build"
ctest --output-on-failure -j2 "$@"
