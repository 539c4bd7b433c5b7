#!/usr/bin/env bash
# stream_full_check.sh BINDIR: a streamed orbitevolve run whose file hits a size limit (the disk-full case, without
# root: prlimit lowers the running process's RLIMIT_FSIZE to 1 MB once it has started, past MPI's own files; the
# program itself ignores SIGXFSZ). N = 8, 300 periods x 100 snapshots (5.5 MB of output), a flush every 0.05 s. Checks:
#   - the run stops non-zero (not a crash: exit 67, PETSc's file write error) with one error line that names -o, the
#     file and the number of snapshots kept;
#   - the file opens with h5py, holds exactly that number of rows in every dataset (time, positions, curvature and
#     their "rows" attributes), 0 < rows < 30001, and its rows are bitwise the first rows of an unlimited run;
#   - its size is within the limit, and -init file: continues from its last snapshot;
#   - the snapshots of the failed flush are not lost: the message names the fallback file that took them (m > 0
#     rows from row n); it holds rows n .. n+m-1 of the unlimited run bitwise in every dataset, with attributes
#     first_row = n and rows = m and the model's N, and -init file: continues from it;
#   - a run whose first flush meets the limit stops the same way and leaves neither the file nor its temporary:
#     the flush of a full buffer (600 periods, 4 MiB of positions at 32768 snapshots, no checkpoint before) and the
#     final one (300 periods, all in the buffer). The limit binds the fallback files too (it is the process's): the
#     message says they failed and the snapshots are lost, and no fallback file or temporary is left.
set -u
bin=$1
PY=/usr/bin/python3
command -v prlimit > /dev/null || { echo "prlimit not found: skipped"; exit 77; }
$PY -c 'import h5py, numpy' 2> /dev/null || { echo "h5py not found: skipped"; exit 77; }
work=$(mktemp -d "${TMPDIR:-/tmp}/stream_full_check.XXXXXX")
trap 'rm -rf "$work"' EXIT
cd "$work" || exit 1
fail=0
limit=1000000
RUN=(-N 8 -periods 300 -strobe 100 -checkpoint_interval 0.05)

"$bin/orbitevolve" "${RUN[@]}" -quiet -o A.h5 || { echo "FAIL: the unlimited run A"; exit 1; }
"$bin/orbitevolve" "${RUN[@]}" -o B.h5 > B.log 2>&1 &
pid=$!
for _ in $(seq 1 200); do grep -q "^Evolving" B.log && break; sleep 0.05; done
prlimit --fsize=$limit --pid $pid || { echo "FAIL: prlimit"; kill $pid; exit 1; }
wait $pid; rc=$?
grep -v '^ ' B.log | grep -vE '^(Filament|Integrator|Evolving)' | sed 's/^/  [B.log] /'
[ $rc -eq 67 ] || { echo "FAIL: exit $rc, expected 67 (a file write error)"; fail=1; }
errs=$(grep -c "error" B.log)
[ "$errs" -eq 1 ] || { echo "FAIL: $errs lines with 'error', expected one"; fail=1; }
re='^orbitevolve: error: -o B\.h5: cannot write the next \([0-9]*\) snapshots (File too large): the run stops; the file keeps'
re="$re"' the \([0-9]*\) snapshots flushed before, intact; these \1 snapshots (rows \2 \.\. [0-9]* of the run) were written to'
re="$re"' \(\./B\.h5\.fallback-[0-9]*\.h5\) instead$'
n=$(sed -n "s|$re|\2|p" B.log)
m=$(sed -n "s|$re|\1|p" B.log)
fb=$(sed -n "s|$re|\3|p" B.log)
[ -n "$n" ] || { echo "FAIL: no 'cannot write the next m ... keeps the n snapshots ... written to FALLBACK instead' line"; exit 1; }
[ -s "$fb" ] || { echo "FAIL: the fallback file $fb named in the message is missing"; fail=1; }
ls B.h5.tmp.* 2> /dev/null && { echo "FAIL: a temporary file is left"; fail=1; }
size=$(stat -c %s B.h5)
[ "$size" -le $limit ] || { echo "FAIL: B.h5 has $size bytes, over the limit $limit"; fail=1; }
$PY - "$n" "$m" "$fb" << 'PYEOF' || fail=1
import sys, h5py, numpy as np
n, m, fb = int(sys.argv[1]), int(sys.argv[2]), sys.argv[3]
with h5py.File("A.h5", "r") as a, h5py.File("B.h5", "r") as b:
    ok = 0 < n < 30001
    if not ok: print("FAIL: %d snapshots kept, expected 0 < n < 30001" % n)
    for d in ("time", "positions", "curvature"):
        x, y = a["trajectory/" + d], b["trajectory/" + d]
        if y.shape[0] != n or y.attrs["rows"] != n:
            print("FAIL: %s has %d rows (attribute %d), expected %d" % (d, y.shape[0], y.attrs["rows"], n)); ok = False
        elif not np.array_equal(x[:n], y[:n]):
            print("FAIL: %s differs from the unlimited run's first %d rows" % (d, n)); ok = False
    print("B.h5: %d snapshots, bitwise the first %d of A.h5 (%d), status '%s'"
          % (n, n, a["trajectory/time"].shape[0], b["trajectory"].attrs["status"].decode()))
    with h5py.File(fb, "r") as f:
        if m <= 0 or n + m > a["trajectory/time"].shape[0]:
            print("FAIL: the fallback took %d snapshots from row %d" % (m, n)); ok = False
        if f["trajectory"].attrs["N"] != 8:
            print("FAIL: the fallback's /trajectory has N = %s, expected 8" % f["trajectory"].attrs["N"]); ok = False
        for d in ("time", "positions", "curvature"):
            x, y = a["trajectory/" + d], f["trajectory/" + d]
            if y.shape[0] != m or y.attrs["rows"] != m or y.attrs["first_row"] != n:
                print("FAIL: fallback %s has %d rows (attributes rows %d, first_row %d), expected %d from row %d"
                      % (d, y.shape[0], y.attrs["rows"], y.attrs["first_row"], m, n)); ok = False
            elif not np.array_equal(x[n:n + m], y[:]):
                print("FAIL: fallback %s differs from rows %d .. %d of the unlimited run" % (d, n, n + m - 1)); ok = False
        print("%s: %d snapshots, bitwise rows %d .. %d of A.h5" % (fb, m, n, n + m - 1))
    sys.exit(0 if ok else 1)
PYEOF
"$bin/orbitevolve" -N 8 -periods 1 -strobe 100 -quiet -init file:B.h5 -o C.h5 ||
  { echo "FAIL: -init file:B.h5 does not continue"; fail=1; }
"$bin/orbitevolve" -N 8 -periods 1 -strobe 100 -quiet -init "file:$fb" -o F.h5 ||
  { echo "FAIL: -init file:$fb does not continue"; fail=1; }

# the first flush meets the limit: nothing was in the file yet
for p in 600 300; do
  "$bin/orbitevolve" -N 8 -periods $p -strobe 100 -checkpoint_interval 1000 -o D$p.h5 > D$p.log 2>&1 &
  pid=$!
  for _ in $(seq 1 200); do grep -q "^Evolving" D$p.log && break; sleep 0.05; done
  prlimit --fsize=$limit --pid $pid || { echo "FAIL: prlimit"; kill $pid; exit 1; }
  wait $pid; rc=$?
  grep "error" D$p.log | sed "s/^/  [D$p.log] /"
  [ $rc -eq 67 ] || { echo "FAIL: first flush, $p periods: exit $rc, expected 67"; fail=1; }
  re="^orbitevolve: error: -o D$p\.h5: cannot write the first ([0-9]+) snapshots \(File too large\): the run stops, and no file"
  re="$re is left; the fallback files \./D$p\.h5\.fallback-$pid\.h5, .*/D$p\.h5\.fallback-$pid\.h5 failed too \(File too large\):"
  re="$re these [0-9]+ snapshots are lost$"
  grep -qE "$re" D$p.log ||
    { echo "FAIL: first flush, $p periods: no 'cannot write the first n snapshots ... fallback files ... failed too' line"; fail=1; }
  left=$(ls D$p.h5* "${TMPDIR:-/tmp}"/D$p.h5.fallback-$pid.h5* 2> /dev/null)
  [ -z "$left" ] || { echo "FAIL: first flush, $p periods: left $left"; fail=1; }
done
[ $fail -eq 0 ] && echo "stream_full_check: OK"
exit $fail
