#!/usr/bin/env bash
# sweep_check.sh MODE RUN BIN: orbitsweep driver runs at N = 24 (4 points, 6 periods, 2 snapshots per period) whose
# files are then compared with h5py. RUN is run_checked.sh (fails on unused options), BIN the orbitsweep program.
#   mpi     the sweep on 2 ranks (mpiexec -n 2 --oversubscribe) equals the sweep on 1 rank bitwise (every point's
#           curvature, positions, centroid, angle, time; the summary's classification), and point i ran on rank i mod 2
#   resume  a second run skips every point (files unchanged); -sweep_periods 8 continues from period 6 and equals a
#           fresh 8-period run bitwise; other model options on the same directory fail with a message; -sweep_assemble
#           reclassifies with other thresholds without integrating
#   interrupt a run killed (SIGKILL) after 1.5 s, checkpointing every period, then rerun: it continues from its last
#           checkpoint (status partial) and the result equals an uninterrupted run bitwise
#   failed  a point whose integration fails (-integ_ts_max_steps 10) is recorded (status failed, the integrator's
#           message), the run exits 3 and goes on with the other points; a rerun skips it; -sweep_retry_failed runs it
#   batch   -sweep_batch 3 (points 0-2 of sigma 0.75 as one ensemble, point 3 alone): 2 ranks == 1 rank bitwise (batch k
#           on rank k mod 2); against the unbatched sweep (in lab axes, as ensembles integrate) the same phases and positions to 1e-6 (point 3, a batch of one,
#           bitwise); extended from 6 to 8 periods == a fresh 8-period batched run bitwise; a batch whose softest point
#           trips -integ_max_strain records that point as failed (its own message) and completes the other
#   evolve  a sweep point equals orbitevolve with the same model options, -periods and -strobe, bitwise (curvature at
#           every snapshot, positions at the period ends): the driver runs the same library calls (needs EVOLVE=path)
# Every mode works in its own fresh folder sweep_<mode>.d. Exit 77 (skipped) without h5py or mpiexec.
set -u
PY=/usr/bin/python3
mode=$1 RUN=$2 BIN=$3
if ! "$PY" -c 'import h5py, numpy' > /dev/null 2>&1; then echo "sweep_check: SKIP: $PY cannot import h5py and numpy"; exit 77; fi
work=sweep_$mode.d
rm -rf "$work" && mkdir -p "$work" && cd "$work" || exit 1
GRID=(-N 24 -sweep_points 2e5,0.75,4e5,0.75,8e5,0.75,4e5,1.5 -sweep_strobe 2)
fail=0
die() { echo "sweep_check: FAIL: $*"; fail=1; }

compare() { # compare DIR_A DIR_B [periods]: point files and summaries equal bitwise (wall times excepted)
  "$PY" - "$@" << 'EOF'
import sys, glob, os
import numpy as np, h5py
a, b = sys.argv[1], sys.argv[2]
fails = 0
def ok(c, m):
    global fails
    print(("  ok   " if c else "  FAIL ") + m)
    fails += 0 if c else 1
pa = sorted(os.path.basename(p) for p in glob.glob(a + "/mu*.h5"))
pb = sorted(os.path.basename(p) for p in glob.glob(b + "/mu*.h5"))
ok(pa == pb and len(pa) == 4, f"same 4 point files: {pa} vs {pb}")
for p in pa:
    ga, gb = h5py.File(f"{a}/{p}")["point"], h5py.File(f"{b}/{p}")["point"]
    for name in ("time", "curvature", "positions", "centroid", "angle"):
        x, y = ga[name][()], gb[name][()]
        ok(x.shape == y.shape and np.array_equal(x, y), f"{p} {name} {x.shape}: bitwise equal (max diff {np.abs(x - y).max() if x.shape == y.shape else 'shape'})")
    for at in ("status", "periods", "phase", "phase_period", "steps", "rhs_evaluations"):
        ok(ga.attrs[at] == gb.attrs[at], f"{p} attribute {at}: {ga.attrs[at]} == {gb.attrs[at]}")
sa, sb = h5py.File(f"{a}/summary.h5")["sweep"], h5py.File(f"{b}/summary.h5")["sweep"]
for name in sa:
    if name == "wall_time":
        continue
    ok(np.array_equal(sa[name][()], sb[name][()]), f"summary {name}: equal {sa[name][()].ravel().tolist()}")
names = sa.attrs["phase_names"]
names = (names.decode() if isinstance(names, bytes) else str(names)).split(",")
print("  phases:", [names[int(c)] for c in sa["phase"][()].ravel()])
sys.exit(1 if fails else 0)
EOF
}

case $mode in
mpi)
  MPIEXEC=$(command -v mpiexec) || { echo "sweep_check: SKIP: no mpiexec"; exit 77; }
  ROOT=""; [ "$(id -u)" = 0 ] && ROOT=--allow-run-as-root
  $RUN "$BIN" "${GRID[@]}" -sweep_periods 6 -sweep_dir one > one.log 2>&1 || { cat one.log; die "1-rank sweep failed"; }
  cat one.log
  $MPIEXEC $ROOT -n 2 --oversubscribe $RUN "$BIN" "${GRID[@]}" -sweep_periods 6 -sweep_dir two > two.log 2>&1 || { cat two.log; die "2-rank sweep failed"; }
  cat two.log
  for i in 0 1 2 3; do
    grep -q "^orbitsweep\[$((i % 2))\]: point $i " two.log || die "point $i did not run on rank $((i % 2))"
  done
  grep -q "1 ranks" one.log && grep -q "2 ranks" two.log || die "rank counts not reported"
  compare one two || fail=1
  ;;
resume)
  $RUN "$BIN" "${GRID[@]}" -sweep_periods 6 -sweep_dir d > a.log 2>&1 || { cat a.log; die "first run failed"; }
  cat a.log
  sums=$(md5sum d/mu*.h5)
  $RUN "$BIN" "${GRID[@]}" -sweep_periods 6 -sweep_dir d > b.log 2>&1 || { cat b.log; die "second run failed"; }
  cat b.log
  [ "$(grep -c 'complete with 6 periods in .*, skipped$' b.log)" = 4 ] || die "second run did not skip all 4 points"
  [ "$sums" = "$(md5sum d/mu*.h5)" ] || die "second run changed point files"
  $RUN "$BIN" "${GRID[@]}" -sweep_periods 8 -sweep_dir d > c.log 2>&1 || { cat c.log; die "extension to 8 periods failed"; }
  cat c.log
  [ "$(grep -c 'continuing from period 6 of' c.log)" = 4 ] || die "extension did not continue all 4 points from period 6"
  $RUN "$BIN" "${GRID[@]}" -sweep_periods 8 -sweep_dir fresh > f.log 2>&1 || { cat f.log; die "fresh 8-period run failed"; }
  compare d fresh || fail=1
  # the same directory with another model: refused, files untouched
  sums=$(md5sum d/mu*.h5)
  "$BIN" "${GRID[@]}" -K 8 -sweep_periods 8 -sweep_dir d > k.log 2>&1 && die "-K 8 on a K = 16 directory did not fail"
  cat k.log
  grep -qF "was computed with K = 16; this run has 8: use another -sweep_dir or the same model options" k.log || die "mismatch message not found"
  [ "$sums" = "$(md5sum d/mu*.h5)" ] || die "refused run changed point files"
  # -sweep_assemble: no integration (no per-point lines), new thresholds: everything straight with straight_tol 1e3
  $RUN "$BIN" "${GRID[@]}" -sweep_periods 8 -sweep_dir d -sweep_assemble -phase_straight_tol 1e3 -sweep_o relabel.h5 > r.log 2>&1 || { cat r.log; die "assemble failed"; }
  cat r.log
  grep -q "^orbitsweep\[" r.log && die "-sweep_assemble integrated something"
  grep -q "Phases: straight 4$" r.log || die "-phase_straight_tol 1e3 did not make all 4 points straight"
  [ "$sums" = "$(md5sum d/mu*.h5)" ] || die "assemble changed point files"
  ls d/*.tmp.* > /dev/null 2>&1 && die "temporary files left in d/"
  ;;
interrupt)
  ONE=(-N 24 -sweep_points 4e5,0.75 -sweep_strobe 2 -sweep_periods 16)
  f=d/mu400000_sigma0.75.h5
  "$BIN" "${ONE[@]}" -sweep_dir d -sweep_checkpoint_interval 1e-6 > a.log 2>&1 &
  pid=$!
  for i in $(seq 600); do [ -e "$f" ] && break; sleep 0.05; done # the first checkpoint (end of period 1)
  sleep 0.3
  kill -KILL $pid 2> /dev/null; wait $pid 2> /dev/null
  echo "killed run: exit $?"
  [ -e "$f" ] || die "no checkpoint after 30 s"
  state=$("$PY" -c "import h5py; a = h5py.File('$f')['point'].attrs; print(a['status'].decode() if isinstance(a['status'], bytes) else a['status'], int(a['periods']))")
  echo "  checkpoint left: $state periods"
  rm -f d/*.tmp.*
  $RUN "$BIN" "${ONE[@]}" -sweep_dir d > b.log 2>&1 || { cat b.log; die "continued run failed"; }
  cat b.log
  case $state in
  partial*) grep -q "continuing from period ${state#partial } of" b.log || die "the rerun did not continue from the checkpoint ($state)" ;;
  *) echo "  (the run finished before the kill: nothing to continue; the comparison still holds)" ;;
  esac
  $RUN "$BIN" "${ONE[@]}" -sweep_dir fresh > f.log 2>&1 || { cat f.log; die "fresh run failed"; }
  "$PY" - << 'EOF2' || fail=1
import h5py, numpy as np, sys
a, b = h5py.File("d/mu400000_sigma0.75.h5")["point"], h5py.File("fresh/mu400000_sigma0.75.h5")["point"]
bad = 0
for n in ("time", "curvature", "positions", "centroid", "angle"):
    eq = a[n].shape == b[n].shape and np.array_equal(a[n][()], b[n][()])
    print(("  ok   " if eq else "  FAIL ") + f"{n} {a[n].shape}: interrupted + continued == uninterrupted, bitwise")
    bad += not eq
for at in ("status", "periods", "steps", "phase"):
    eq = a.attrs[at] == b.attrs[at]
    print(("  ok   " if eq else "  FAIL ") + f"attribute {at}: {a.attrs[at]} == {b.attrs[at]}")
    bad += not eq
sys.exit(1 if bad else 0)
EOF2
  ;;
failed)
  TWO=(-N 12 -sweep_points 1e5,1,2e5,1 -sweep_periods 3 -sweep_strobe 1 -sweep_dir d)
  $RUN "$BIN" "${TWO[@]}" -integ_ts_max_steps 10 > a.log 2>&1
  rc=$?
  cat a.log
  [ $rc = 3 ] || die "exit code $rc with failed points, expected 3"
  [ "$(grep -c 'FAILED after 0 periods: time integration stopped at t = ' a.log)" = 2 ] || die "the failure messages are missing"
  grep -q "Phases: failed 2$" a.log || die "summary does not count 2 failed points"
  "$PY" -c "
import h5py, sys
a = h5py.File('d/mu100000_sigma1.h5')['point'].attrs
st, msg = a['status'], a['message']
st = st.decode() if isinstance(st, bytes) else st
msg = msg.decode() if isinstance(msg, bytes) else msg
print('  point file: status', st, '| message:', msg[:80])
sys.exit(0 if st == 'failed' and 'integ_ts_max_steps' in msg else 1)" || die "point file does not record the failure"
  $RUN "$BIN" "${TWO[@]}" > b.log 2>&1
  rc=$?
  cat b.log
  [ $rc = 3 ] && [ "$(grep -c 'failed with 0 periods in .*, skipped$' b.log)" = 2 ] || die "rerun did not skip the failed points (exit $rc)"
  $RUN "$BIN" "${TWO[@]}" -sweep_retry_failed > c.log 2>&1 || { cat c.log; die "-sweep_retry_failed run failed"; }
  cat c.log
  grep -q "Phases: straight 2$" c.log || die "-sweep_retry_failed did not complete both points"
  ;;
batch)
  MPIEXEC=$(command -v mpiexec) || { echo "sweep_check: SKIP: no mpiexec"; exit 77; }
  ROOT=""; [ "$(id -u)" = 0 ] && ROOT=--allow-run-as-root
  $RUN "$BIN" "${GRID[@]}" -sweep_periods 6 -sweep_batch 3 -sweep_dir one > one.log 2>&1 || { cat one.log; die "batched 1-rank sweep failed"; }
  cat one.log
  grep -q "in ensembles of up to 3 points" one.log || die "the run header does not say the points run in ensembles"
  $MPIEXEC $ROOT -n 2 --oversubscribe $RUN "$BIN" "${GRID[@]}" -sweep_periods 6 -sweep_batch 3 -sweep_dir two > two.log 2>&1 || { cat two.log; die "batched 2-rank sweep failed"; }
  cat two.log
  for i in 0 1 2; do grep -q "^orbitsweep\[0\]: point $i " two.log || die "point $i (batch 0) did not run on rank 0"; done
  grep -q "^orbitsweep\[1\]: point 3 " two.log || die "point 3 (batch 1) did not run on rank 1"
  compare one two || fail=1
  $RUN "$BIN" "${GRID[@]}" -sweep_periods 6 -integ_frame lab -sweep_dir single > s.log 2>&1 || { cat s.log; die "unbatched sweep failed"; }
  "$PY" - << 'EOF2' || fail=1
import h5py, numpy as np, sys, glob, os
bad = 0
for p in sorted(glob.glob("single/mu*.h5")):
    a, b = h5py.File(p)["point"], h5py.File("one/" + os.path.basename(p))["point"]
    d = np.abs(a["positions"][()] - b["positions"][()]).max()
    same = a.attrs["phase"] == b.attrs["phase"] and a.attrs["phase_period"] == b.attrs["phase_period"]
    ok = d <= 1e-6 and same and (d == 0) == ("sigma1.5" in p)
    print(("  ok   " if ok else "  FAIL ") + f"{os.path.basename(p)}: batched vs alone max |dR| {d:.3e} (<= 1e-6; 0 for the batch of one), phase {b.attrs['phase']} == {a.attrs['phase']}")
    bad += not ok
sys.exit(1 if bad else 0)
EOF2
  $RUN "$BIN" "${GRID[@]}" -sweep_periods 8 -sweep_batch 3 -sweep_dir one > c.log 2>&1 || { cat c.log; die "batched extension to 8 periods failed"; }
  cat c.log
  [ "$(grep -c 'continuing from period 6 of' c.log)" = 4 ] || die "extension did not continue all 4 points from period 6"
  $RUN "$BIN" "${GRID[@]}" -sweep_periods 8 -sweep_batch 3 -sweep_dir fresh > f.log 2>&1 || { cat f.log; die "fresh batched 8-period run failed"; }
  compare one fresh || fail=1
  TWO=(-N 24 -sweep_points 1e4,0.75,1e6,0.75 -sweep_periods 3 -sweep_strobe 1 -sweep_batch 2 -integ_max_strain 0.05 -sweep_dir strain)
  $RUN "$BIN" "${TWO[@]}" > g.log 2>&1
  rc=$?
  cat g.log
  [ $rc = 3 ] || die "exit code $rc with a failed point, expected 3"
  grep -q "ensemble of 2 points stopped in period 1" g.log || die "the ensemble's stop is not reported"
  grep -q "point 1 (mu 1e+06, sigma 0.75) FAILED after 0 periods: ensemble integration stopped at t = .*: member 0 (mu 1e+06) has a bond strain" g.log || die "the soft point's failure message is missing"
  grep -q "point 0 (mu 10000., sigma 0.75): 3 periods" g.log || die "the stiff point did not complete"
  ;;
evolve)
  EVOLVE=${EVOLVE:?set EVOLVE to the orbitevolve program}
  $RUN "$EVOLVE" -N 24 -mu 4e5 -sigma 0.75 -periods 6 -strobe 2 -quiet -o e.h5 > e.log 2>&1 || { cat e.log; die "orbitevolve failed"; }
  $RUN "$BIN" -N 24 -sweep_points 4e5,0.75 -sweep_periods 6 -sweep_strobe 2 -sweep_dir d > s.log 2>&1 || { cat s.log; die "orbitsweep failed"; }
  "$PY" - << 'EOF2' || fail=1
import h5py, numpy as np, sys
e, p = h5py.File("e.h5")["trajectory"], h5py.File("d/mu400000_sigma0.75.h5")["point"]
bad = 0
for name, x, y in (("time", e["time"][()], p["time"][()]), ("curvature", e["curvature"][()], p["curvature"][()]),
                   ("positions at period ends", e["positions"][()][::2], p["positions"][()])):
    eq = x.shape == y.shape and np.array_equal(x, y)
    print(("  ok   " if eq else "  FAIL ") + f"{name} {x.shape}: orbitsweep == orbitevolve bitwise")
    bad += not eq
sys.exit(1 if bad else 0)
EOF2
  ;;
*) echo "sweep_check: unknown mode $mode"; exit 2 ;;
esac
[ $fail = 0 ] && echo "sweep_check $mode: OK"
exit $fail
