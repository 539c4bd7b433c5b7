#!/usr/bin/env bash
# input_check.sh BINDIR: unreadable input files (-orbit_guess file:, -init file:, -cont_restart, -cont_known,
# -orbit_deflate) give one line on stderr, "<program>: error: <option>: <file>: <what>", no HDF5 error stack and no
# PETSc traceback, and a non-zero exit. Files: not HDF5, truncated (half of a valid file), missing, a valid file of
# another kind (no /branch datasets), a row out of range, another N or dim, and (with h5py) files of the run's N with
# a dataset or the N attribute removed: a trajectory without /trajectory/positions or /trajectory/time, an orbit
# without /orbit/positions, a branch without /branch/x.
set -u
bin=$1
work=$(mktemp -d "${TMPDIR:-/tmp}/input_check.XXXXXX")
trap 'rm -rf "$work"' EXIT
cd "$work" || exit 1
fail=0

"$bin/orbitevolve" -N 8 -periods 1 -strobe 4 -quiet -o good.h5 > /dev/null 2>&1 || { echo "FAIL: fixture"; exit 1; }
echo "this is not an HDF5 file" > junk.h5
size=$(stat -c %s good.h5)
head -c $((size / 2)) good.h5 > trunc.h5

# one NAME MESSAGE -- PROGRAM ARGS: exit non-zero, stderr is exactly the one line MESSAGE
one() {
  local name=$1 msg=$2; shift 3
  local rc nerr
  "$@" > out.txt 2> err.txt; rc=$?
  sed "s/^/  [$name] /" err.txt
  nerr=$(wc -l < err.txt)
  [ $rc -ne 0 ] || { echo "FAIL $name: exit 0"; fail=1; }
  [ "$nerr" -eq 1 ] || { echo "FAIL $name: $nerr lines on stderr, expected 1"; fail=1; }
  [ "$(head -1 err.txt)" = "$msg" ] || { echo "FAIL $name: expected the line: $msg"; fail=1; }
  if grep -q "HDF5-DIAG\|PETSC ERROR" out.txt err.txt; then echo "FAIL $name: HDF5 stack or PETSc traceback"; fail=1; fi
}

one guess_junk "orbitfind: error: -orbit_guess: junk.h5: not an HDF5 file" -- "$bin/orbitfind" -N 8 -orbit_guess file:junk.h5
one guess_trunc "orbitfind: error: -orbit_guess: trunc.h5: a damaged or truncated HDF5 file (HDF5 cannot open it)" -- \
  "$bin/orbitfind" -N 8 -orbit_guess file:trunc.h5
one guess_row "orbitfind: error: -orbit_guess: file:good.h5:7: snapshot 7 out of range [-5, 5)" -- "$bin/orbitfind" -N 8 -orbit_guess file:good.h5:7
one guess_N "orbitfind: error: -orbit_guess: good.h5 has N = 8, dim = 2 but this run has -N 16 -dim 2: pass the file's -N/-dim" -- \
  "$bin/orbitfind" -N 16 -orbit_guess file:good.h5
one deflate_junk "orbitfind: error: -orbit_deflate: junk.h5: not an HDF5 file" -- "$bin/orbitfind" -N 8 -orbit_deflate junk.h5
one init_junk "orbitevolve: error: -init: junk.h5: not an HDF5 file" -- "$bin/orbitevolve" -N 8 -init file:junk.h5 -o x.h5
one init_trunc "orbitevolve: error: -init: trunc.h5: a damaged or truncated HDF5 file (HDF5 cannot open it)" -- \
  "$bin/orbitevolve" -N 8 -init file:trunc.h5 -o x.h5
one init_missing "orbitevolve: error: -init: cannot read file missing.h5 (missing or unreadable)" -- \
  "$bin/orbitevolve" -N 8 -init file:missing.h5 -o x.h5
one restart_junk "orbitcont: error: -cont_restart: junk.h5: not an HDF5 file" -- "$bin/orbitcont" -N 8 -cont_restart junk.h5:0 -o c.h5
one restart_trunc "orbitcont: error: -cont_restart: trunc.h5: a damaged or truncated HDF5 file (HDF5 cannot open it)" -- \
  "$bin/orbitcont" -N 8 -cont_restart trunc.h5:0 -o c.h5
one restart_nodataset "orbitcont: error: -cont_restart: good.h5: no dataset /branch/points (not a file written by orbitfind, orbitevolve or orbitcont?)" -- \
  "$bin/orbitcont" -N 8 -cont_restart good.h5:0 -o c.h5
one known_junk "orbitcont: error: -cont_known: junk.h5: not an HDF5 file" -- \
  "$bin/orbitcont" -N 8 -mu 1e5 -orbit_guess straight -cont_known junk.h5 -o c.h5
one init_dim "orbitevolve: error: -init: good.h5 has N = 8, dim = 2 but this run has -N 8 -dim 3: pass the file's -N/-dim" -- \
  "$bin/orbitevolve" -N 8 -dim 3 -init file:good.h5 -o x.h5

# files of the run's N with a dataset removed
if /usr/bin/python3 -c 'import h5py' 2> /dev/null; then
  "$bin/orbitfind" -N 8 -mu 1e5 -stab 0 -quiet -o orbit.h5 > /dev/null 2>&1 || { echo "FAIL: orbit fixture"; exit 1; }
  "$bin/orbitcont" -N 8 -mu 1e5 -orbit_guess straight -orbit_space curvature -cont_mu_max 1.2e5 -quiet -o branch.h5 \
    > /dev/null 2>&1 || { echo "FAIL: branch fixture"; exit 1; }
  /usr/bin/python3 - << 'PYEOF' || { echo "FAIL: h5py fixtures"; exit 1; }
import h5py, shutil
for src, obj, dst in (("good.h5", "trajectory/positions", "nopos.h5"), ("good.h5", "trajectory/time", "notime.h5"),
                      ("orbit.h5", "orbit/positions", "orbitnopos.h5"), ("branch.h5", "branch/x", "branchnox.h5")):
    shutil.copy(src, dst)
    with h5py.File(dst, "r+") as f:
        del f[obj]
shutil.copy("good.h5", "noN.h5")
with h5py.File("noN.h5", "r+") as f:
    del f["trajectory"].attrs["N"]
PYEOF
  nods="(not a file written by orbitfind, orbitevolve or orbitcont?)"
  one guess_nopos "orbitfind: error: -orbit_guess: nopos.h5: no dataset /trajectory/positions $nods" -- \
    "$bin/orbitfind" -N 8 -orbit_guess file:nopos.h5 -o o.h5
  one guess_orbitnopos "orbitcont: error: -orbit_guess: orbitnopos.h5: no dataset /orbit/positions $nods" -- \
    "$bin/orbitcont" -N 8 -orbit_guess file:orbitnopos.h5 -o c.h5
  one init_notime "orbitevolve: error: -init: notime.h5: no dataset /trajectory/time $nods" -- \
    "$bin/orbitevolve" -N 8 -init file:notime.h5 -o x.h5
  one init_noN "orbitevolve: error: -init: noN.h5: no attribute N on /trajectory" -- \
    "$bin/orbitevolve" -N 8 -init file:noN.h5 -o x.h5
  one restart_nox "orbitcont: error: -cont_restart: branchnox.h5: no dataset /branch/x $nods" -- \
    "$bin/orbitcont" -N 8 -orbit_space curvature -cont_restart branchnox.h5:1 -cont_mu_max 1.3e5 -o c.h5
else
  echo "h5py not found: the cases of files with a dataset removed are skipped"
fi
ls x.h5 c.h5 o.h5 2> /dev/null && { echo "FAIL: an output file was written"; fail=1; }
[ $fail -eq 0 ] && echo "input_check: OK"
exit $fail
