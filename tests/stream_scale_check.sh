#!/usr/bin/env bash
# stream_scale_check.sh BINDIR: orbitevolve's streamed output scales with the run. Runs S and L, N = 8, 100 and 400
# periods x 100 snapshots (10 001 and 40 001, 1.9 and 7.4 MB), a checkpoint every 0.05 s. Checks:
#   - memory: PETSc's maximum process memory (-memory_view) of L exceeds S's by less than half of what L's file holds
#     more (about 5.5 MB; a writer that keeps the trajectory in memory grows by all of it);
#   - a checkpoint costs O(snapshots since the last one): the bytes L has written (wchar of /proc/PID/io, sampled
#     every 0.05 s while it runs, once 20 flushes have passed) are at most 1.5 times its file's size at that sample
#     + 256 KiB per flush + 1 MB. A flush also rewrites the last, partly filled 64 KiB chunk of each of the 3 tables
#     and the index and headers: a constant per flush. Rewriting the file at each checkpoint writes about half the
#     number of flushes times its size (about 450 MB here, against a limit of about 45 MB);
#   - the write is fast: in a run W of 100 periods at the default checkpoint interval, the flushes' own time (-info:
#     "flushed n snapshots in t s"), scaled to the 200 001 snapshots of -periods 2000 -strobe 100, is at most 5 s
#     (the viewer's write per snapshot took 300 s);
#   - -progress prints a line every 5 s, not one per period: at most 1 + wall/5 lines.
set -u
bin=$1
work=$(mktemp -d "${TMPDIR:-/tmp}/stream_scale_check.XXXXXX")
trap 'rm -rf "$work"' EXIT
cd "$work" || exit 1
fail=0
RUN=(-N 8 -strobe 100 -checkpoint_interval 0.05 -memory_view)
# under AddressSanitizer (tests/sanitize.sh) its quarantine of freed blocks would grow with the run: off here
export ASAN_OPTIONS=${ASAN_OPTIONS:+$ASAN_OPTIONS:}quarantine_size_mb=0:thread_local_quarantine_size_kb=0
maxmem() { sed -n 's/^Maximum (over computational time) process memory: *total \([0-9.e+]*\) .*/\1/p' "$1"; }

"$bin/orbitevolve" "${RUN[@]}" -periods 100 -quiet -o S.h5 > S.log 2>&1 || { echo "FAIL: run S"; cat S.log; exit 1; }
start=$(date +%s.%N)
"$bin/orbitevolve" "${RUN[@]}" -periods 400 -progress -o L.h5 -info :sys > L.log 2>&1 &
pid=$!
wchar=0; size=0; flushes=0
while kill -0 $pid 2> /dev/null; do
  w=$(sed -n 's/^wchar: //p' /proc/$pid/io 2> /dev/null)
  s=$(stat -c %s L.h5 2> /dev/null)
  n=$(grep -c "flushed" L.log)
  if [ -n "$w" ] && [ -n "$s" ] && [ "$n" -ge 20 ]; then wchar=$w; size=$s; flushes=$n; fi
  sleep 0.05
done
wait $pid || { echo "FAIL: run L exited $?"; grep -v "^\[" L.log | tail -5; exit 1; }
wall=$(echo "$(date +%s.%N) - $start" | bc)

a=$(maxmem S.log); b=$(maxmem L.log)
grow=$(($(stat -c %s L.h5) - $(stat -c %s S.h5)))
[ -n "$a" ] && [ -n "$b" ] || { echo "FAIL: no maximum memory line from -memory_view"; exit 1; }
awk -v a="$a" -v b="$b" -v g="$grow" 'BEGIN {
  printf "memory: S %.1f MB, L %.1f MB: +%.2f MB for +%.2f MB of file (limit %.2f MB)\n",
         a / 1e6, b / 1e6, (b - a) / 1e6, g / 1e6, g / 2e6
  exit !(b - a < g / 2) }' || { echo "FAIL: memory grows with the run"; fail=1; }

if [ "$size" -gt 0 ]; then
  awk -v w="$wchar" -v s="$size" -v n="$flushes" 'BEGIN {
    lim = 1.5 * s + n * 262144 + 1e6
    printf "I/O: %.2f MB written for a file of %.2f MB after %d flushes (limit %.2f MB)\n",
           w / 1e6, s / 1e6, n, lim / 1e6
    exit !(w <= lim) }' || { echo "FAIL: the checkpoints rewrite the file"; fail=1; }
else echo "FAIL: no sample of L's I/O after 20 flushes"; fail=1; fi

# the write at the default checkpoint interval (60 s: the run's 10 001 snapshots go in its final flush)
"$bin/orbitevolve" -N 8 -strobe 100 -periods 100 -quiet -o W.h5 -info :sys > W.log 2>&1 ||
  { echo "FAIL: run W"; exit 1; }
awk '{ for (i = 4; i <= NF; i++)
         if ($i == "in" && $(i - 1) == "snapshots" && $(i - 3) == "flushed") { t += $(i + 1); r += $(i - 2); n++ } }
  END { printf "write: %d flushes, %d snapshots in %.3f s; for 200001 snapshots %.2f s (limit 5 s)\n",
               n, r, t, t * 200001 / r
        exit !(n > 0 && r == 10001 && t * 200001 / r <= 5) }' W.log ||
  { echo "FAIL: the flushes are slow or miss rows"; fail=1; }

lines=$(grep -c "^orbitevolve: period [0-9]* of 400" L.log)
awk -v l="$lines" -v w="$wall" 'BEGIN { m = 1 + int(w / 5); printf "progress: %d lines in %.1f s (limit %d)\n", l, w, m
  exit !(l <= m) }' ||
  { echo "FAIL: -progress prints more than a line every 5 s"; fail=1; }
[ $fail -eq 0 ] && echo "stream_scale_check: OK"
exit $fail
