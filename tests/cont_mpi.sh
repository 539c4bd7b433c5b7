#!/usr/bin/env bash
# cont_mpi.sh ORBITCONT ARGS...: two starts (-cont_starts) on 2 MPI ranks give the same branch files, bitwise, as on
# 1 rank, and start i runs on rank i mod 2. Exit 77 (skipped) without mpiexec or h5py.
set -u
here=$(cd "$(dirname "$0")" && pwd)
MPIEXEC=$(command -v mpiexec) || { echo "cont_mpi: SKIP: no mpiexec"; exit 77; }
ROOT=""; [ "$(id -u)" = 0 ] && ROOT=--allow-run-as-root
d=$(mktemp -d cont_mpi.XXXX)
"$here/run_checked.sh" "$@" -o "$d/one.h5" > "$d/one.log" 2>&1 || { cat "$d/one.log"; echo "cont_mpi: FAIL: 1-rank run"; exit 1; }
$MPIEXEC $ROOT -n 2 --oversubscribe "$here/run_checked.sh" "$@" -o "$d/two.h5" > "$d/two.log" 2>&1 || { cat "$d/two.log"; echo "cont_mpi: FAIL: 2-rank run"; exit 1; }
cat "$d/two.log"
for i in 0 1; do
  [ -f "$d/one-$i.h5" ] && [ -f "$d/two-$i.h5" ] || { echo "cont_mpi: FAIL: missing branch file $i"; exit 1; }
  "$here/cont_check.sh" same "$d/one-$i.h5" "$d/two-$i.h5" || exit $?
done
echo "cont_mpi: OK"
