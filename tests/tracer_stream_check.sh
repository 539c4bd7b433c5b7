#!/usr/bin/env bash
# tracer_stream_check.sh BINDIR: orbitevolve runs with tracers stream their output like the trajectory.
#   memory   1000 tracers (N = 16, 20 snapshots a period): 20 and 80 periods write 9.6 and 38.4 MB of tracer rows;
#            PETSc's maximum process memory (-memory_view) of the longer run exceeds the shorter's by < 4 MB (the
#            in-memory writer grew by 68 MB)
#   layout   /tracers/positions and /tracers/time are chunked with unlimited rows, 1601 rows after 80 periods
#   flushes  a flush after every snapshot (-checkpoint_interval 1e-9) and a single one at the end give the same
#            file: every dataset bitwise, tracers and probe
#   sigterm  the 80-period run stopped by SIGTERM: exit 143, its tracer times are its trajectory's (bitwise), and a
#            restart from its last snapshot gives the uninterrupted run's tracer rows bitwise
# Needs /usr/bin/python3 with h5py (else skipped).
set -u
bin=$1
PY=/usr/bin/python3
$PY -c 'import h5py, numpy' 2> /dev/null || { echo "h5py not found: skipped"; exit 77; }
work=$(mktemp -d "${TMPDIR:-/tmp}/tracer_stream_check.XXXXXX")
trap 'rm -rf "$work"' EXIT
cd "$work" || exit 1
fail=0
TR=(-N 16 -tracers_circles 10 -tracers_per_circle 100 -strobe 20)
maxmem() { sed -n 's/^Maximum (over computational time) process memory: *total \([0-9.e+]*\).*/\1/p' "$1"; }

# under AddressSanitizer (tests/sanitize.sh) its quarantine of freed blocks would grow with the run: off for these two
asan=${ASAN_OPTIONS:+$ASAN_OPTIONS:}quarantine_size_mb=0:thread_local_quarantine_size_kb=0
for p in 20 80; do
  ASAN_OPTIONS=$asan "$bin/orbitevolve" "${TR[@]}" -periods $p -quiet -memory_view -o m$p.h5 > m$p.log 2>&1 ||
    { cat m$p.log; echo "FAIL: $p periods"; exit 1; }
done
a=$(maxmem m20.log); b=$(maxmem m80.log)
[ -n "$a" ] && [ -n "$b" ] || { echo "FAIL: no maximum memory line from -memory_view"; exit 1; }
awk -v a="$a" -v b="$b" 'BEGIN { d = (b - a) / 1e6; printf "memory: 20 periods %.1f MB, 80 periods %.1f MB: +%.2f MB for 28.8 MB more tracer rows (limit 4)\n", a / 1e6, b / 1e6, d; exit !(d < 4) }' ||
  { echo "FAIL: memory grows with the run length"; fail=1; }

base=(-N 16 -mu 3e5 -sigma 1.5 -quiet -tracers_circles 3 -tracers_per_circle 8 -tracers_probe 0,0.5,0.1 -tracers_start_period 1 -periods 3 -strobe 4)
"$bin/orbitevolve" "${base[@]}" -o once.h5 || { echo "FAIL: run once.h5"; exit 1; }
"$bin/orbitevolve" "${base[@]}" -checkpoint_interval 1e-9 -o every.h5 -info :sys 2> /dev/null | grep -c "IOStreamFlush" > every.flushes
echo "every.h5: $(cat every.flushes) flushes"

# SIGTERM 2 s into the 80-period run
"$bin/orbitevolve" "${TR[@]}" -periods 80 -o k.h5 > k.log 2>&1 &
pid=$!
for _ in $(seq 1 200); do grep -q "^Evolving" k.log && break; sleep 0.05; done
sleep 2
kill -TERM $pid
wait $pid; rc=$?
grep "error" k.log | sed 's/^/  [k.log] /'
[ $rc -eq 143 ] || { echo "FAIL: SIGTERM: exit $rc, expected 143"; fail=1; }
r=$($PY -c 'import h5py; print(h5py.File("k.h5", "r")["trajectory/time"].shape[0])' 2> /dev/null)
if [ -z "$r" ] || [ "$r" -lt 2 ] || [ "$r" -ge 1601 ]; then echo "FAIL: k.h5 has '$r' snapshots after SIGTERM"; exit 1; fi
left=$((1601 - r)); per=$(( (left + 19) / 20 ))
"$bin/orbitevolve" "${TR[@]}" -periods $per -quiet -init file:k.h5 -o kr.h5 || { echo "FAIL: restart from k.h5"; fail=1; }

$PY - "$r" "$(cat every.flushes)" << 'PYEOF' || fail=1
import sys, h5py, numpy as np
r, nflush = int(sys.argv[1]), int(sys.argv[2])
fails = 0
def ok(c, m):
    global fails
    print(("  ok   " if c else "  FAIL ") + m); fails += not c
with h5py.File("m80.h5", "r") as f:
    for d in ("positions", "time"):
        x = f["tracers/" + d]
        ok(x.chunks is not None and x.maxshape[0] is None and x.shape[0] == 1601 and x.attrs["rows"] == 1601,
           f"/tracers/{d}: chunks {x.chunks}, maxshape {x.maxshape}, {x.shape[0]} rows (1601)")
def same(a, b, path=""):
    bad = []
    for k in a:
        if isinstance(a[k], h5py.Group): bad += same(a[k], b[k], path + "/" + k)
        elif k not in b or not np.array_equal(a[k][...], b[k][...]): bad.append(path + "/" + k)
    return bad
with h5py.File("once.h5", "r") as a, h5py.File("every.h5", "r") as b:
    bad = same(a, b)
    n = sum(1 for g in ("trajectory", "tracers") for k in a[g])
    ok(not bad and nflush >= 13, f"flush after every snapshot ({nflush} flushes, >= 13) = one flush: {n} datasets bitwise" + (f"; differ: {bad}" if bad else ""))
with h5py.File("m80.h5", "r") as u, h5py.File("k.h5", "r") as k, h5py.File("kr.h5", "r") as c:
    kt, kx = k["tracers/time"][:, 0], k["tracers/positions"]
    ok(np.array_equal(kt, k["trajectory/time"][:, 0]) and kx.shape[0] == r,
       f"SIGTERM at snapshot {r - 1}: tracer times = trajectory times ({kt.shape[0]} rows, positions {kx.shape[0]})")
    ok(np.array_equal(kx[...], u["tracers/positions"][:r]), f"its tracer rows = the uninterrupted run's first {r}, bitwise")
    cx, m = c["tracers/positions"], 1601 - (r - 1)
    ok(cx.shape[0] >= m and np.array_equal(cx[:m], u["tracers/positions"][r - 1:]) and np.array_equal(c["tracers/time"][:m], u["tracers/time"][r - 1:]),
       f"restart from its last snapshot: tracer rows {r - 1} .. 1600 bitwise ({m} rows)")
sys.exit(1 if fails else 0)
PYEOF
[ $fail -eq 0 ] && echo "tracer_stream_check: OK"
exit $fail
