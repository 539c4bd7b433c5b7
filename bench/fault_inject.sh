#!/usr/bin/env bash
# fault_inject.sh BINDIR: what the programs do under faults, one line per case (bench/RESULTS.md, "Faults"):
#   kill     orbitevolve killed (SIGKILL) at 5 random times after its header with a flush every 0.05 s: is the file
#            valid, how many snapshots; orbitcont killed during its branch rewrites: is the branch file valid
#   full     orbitevolve: also the fallback file that took the snapshots of the flush that failed
#   full     a 2 MiB tmpfs that fills during orbitevolve (36 MB of output) and before orbitfind's write
#   readonly a read-only tmpfs as the output directory of orbitfind and orbitevolve
#   corrupt  -cont_restart from a branch file with 4 KiB of its middle overwritten
#   truncate -orbit_guess file: from an orbit file cut to half its size
# The mounts are made in a private mount namespace (unshare -m; root), so nothing outlives the script.
#   usage (root): bench/fault_inject.sh BINDIR
case "${1:-}" in -h|--help) sed -n '2,/^[^#]/{/^#/s/^# \{0,1\}//p}' "$0"; exit 0;; esac
set -u
bin=$(cd "$1" && pwd)
work=$(mktemp -d "${TMPDIR:-/tmp}/fault_inject.XXXXXX")
trap 'rm -rf "$work"' EXIT
cd "$work" || exit 1
rows() { h5dump -a /trajectory/time/rows "$1" 2> /dev/null | sed -n 's/^ *(0): \([0-9]*\)$/\1/p'; }
line() { printf '%-9s | %s\n' "$1" "$2"; }
last() { grep -v '^ ' "$1" | grep -vE '^(Filament|Integrator|Evolving|Orbit|Wrote|Done|Final)' | tail -1; }

# waitfor LOG PATTERN: until LOG matches (at most 60 s); the kill delays count from there, past the start (MPI, setup)
waitfor() { for _ in $(seq 1 1200); do grep -qE -- "$2" "$1" 2> /dev/null && return; sleep 0.05; done; }

# kill: orbitevolve
for s in 1 2 3 4 5; do
  d=$(awk -v s=$s 'BEGIN { srand(s); printf "%.2f", 0.3 + 1.5 * rand() }')
  "$bin/orbitevolve" -N 16 -periods 300 -strobe 10 -checkpoint_interval 0.05 -o k$s.h5 > k$s.log 2>&1 & pid=$!
  waitfor k$s.log "^Evolving"; sleep "$d"; kill -KILL $pid; wait $pid 2> /dev/null
  r=$(rows k$s.h5)
  if [ -n "$r" ] && "$bin/orbitevolve" -N 16 -periods 1 -quiet -init file:k$s.h5 -o kr$s.h5 > /dev/null 2>&1; then
    line kill "orbitevolve SIGKILL at $d s: file valid, $r of 3001 snapshots, restart from it runs"
  else line kill "orbitevolve SIGKILL at $d s: file NOT valid (rows '$r')"; fi
done
# kill: orbitcont (the branch file is rewritten after every point, temp + rename)
# (230 points in about 30 s; killed 2 s after its first point is in the file)
"$bin/orbitcont" -N 8 -mu 1e5 -orbit_guess straight -orbit_space curvature -cont_mu_max 1e7 -cont_ds_max 0.02 \
  -cont_max_steps 100000 -quiet -o kc.h5 > kc.log 2>&1 & pid=$!
for _ in $(seq 1 1200); do [ -e kc.h5 ] && break; sleep 0.05; done
sleep 2; kill -KILL $pid; wait $pid 2> /dev/null
if "$bin/orbitevolve" -N 8 -periods 1 -quiet -init file:kc.h5 -o kcr.h5 > /dev/null 2>&1; then
  line kill "orbitcont SIGKILL 2 s after its first point: branch file valid ($(h5dump -a /branch/points/rows kc.h5 | sed -n 's/^ *(0): //p') points), $(ls kc.h5.tmp.* 2> /dev/null | wc -l) temporary file left"
else line kill "orbitcont SIGKILL 2 s after its first point: branch file NOT valid"; fi

if [ "$(id -u)" = 0 ] && unshare -m true 2> /dev/null; then
  export -f rows line last; export bin
  unshare -m bash -c '
    mkdir full ro
    mount -t tmpfs -o size=2m tmpfs full; mount -t tmpfs -o ro,size=1m tmpfs ro
    "$bin/orbitevolve" -N 8 -periods 2000 -strobe 100 -quiet -checkpoint_interval 1 -o full/e.h5 > fe.log 2>&1; rc=$?
    r=$(rows full/e.h5)
    if [ -n "$r" ] && "$bin/orbitevolve" -N 8 -periods 1 -quiet -init file:full/e.h5 -o /dev/shm/fe_rb_$$.h5 > /dev/null 2>&1; then v="valid, $r snapshots, restart from it runs"; else v="NOT valid (rows $r)"; fi
    rm -f /dev/shm/fe_rb_$$.h5
    fb=$(ls e.h5.fallback-*.h5 2> /dev/null | head -1)
    if [ -n "$fb" ]; then
      fr=$(rows "$fb"); f0=$(h5dump -a /trajectory/time/first_row "$fb" 2> /dev/null | sed -n "s/^ *(0): \([0-9]*\)$/\1/p")
      v="$v; fallback $fb: $fr snapshots from row $f0"
    fi
    line full "orbitevolve, disk full mid-run: exit $rc, \"$(last fe.log)\"; file $v"
    rm -f full/*; dd if=/dev/zero of=full/filler bs=4k 2> /dev/null
    "$bin/orbitfind" -N 8 -mu 1e5 -quiet -o full/f.h5 > ff.log 2>&1; rc=$?
    line full "orbitfind, disk full at the write: exit $rc, \"$(grep -F "writing failed" ff.log | tail -1)\""
    "$bin/orbitfind" -N 8 -mu 1e5 -quiet -o ro/f.h5 > fr.log 2>&1; rc=$?
    line readonly "orbitfind: exit $rc, \"$(last fr.log)\""
    "$bin/orbitevolve" -N 8 -periods 2 -quiet -o ro/e.h5 > er.log 2>&1; rc=$?
    line readonly "orbitevolve: exit $rc, \"$(last er.log)\""'
else line full "skipped: needs root and mount namespaces for a tmpfs"; fi

# corrupt restart file
"$bin/orbitcont" -N 8 -mu 1e5 -orbit_guess straight -orbit_space curvature -cont_mu_max 1.2e5 -quiet -o b.h5 > /dev/null 2>&1
size=$(stat -c %s b.h5)
cp b.h5 bc.h5; dd if=/dev/urandom of=bc.h5 bs=4096 count=1 seek=$((size / 8192)) conv=notrunc 2> /dev/null
"$bin/orbitcont" -N 8 -orbit_space curvature -cont_restart bc.h5:1 -cont_mu_max 1.3e5 -quiet -o r.h5 > cr.log 2>&1; rc=$?
line corrupt "orbitcont -cont_restart (4 KiB of $size overwritten): exit $rc, \"$(last cr.log)\""
# truncated guess file
"$bin/orbitfind" -N 8 -mu 1e5 -stab 0 -quiet -o o.h5 > /dev/null 2>&1
head -c $(($(stat -c %s o.h5) / 2)) o.h5 > ot.h5
"$bin/orbitfind" -N 8 -mu 1e5 -quiet -orbit_guess file:ot.h5 > gt.log 2>&1; rc=$?
line truncate "orbitfind -orbit_guess file: (half the file): exit $rc, \"$(last gt.log)\""
