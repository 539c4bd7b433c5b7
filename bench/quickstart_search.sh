#!/usr/bin/env bash
# Search for a quick-start scene: a buckled orbit that is a true periodic orbit of the filament (shape unknowns,
# orientation returns), found by orbitfind's default path in about a minute on 2 cores.
# Usage: bench/quickstart_search.sh [BUILD_DIR] > table.txt
# Each line: N sigma mu p guess | status, Newton, maps, seconds, max |kappa|, net rotation over p periods.
set -u
case "${1:-}" in -h|--help) sed -n '2,/^[^#]/{/^#/s/^# \{0,1\}//p}' "$0"; exit 0;; esac
B=${1:-build}
printf '%-4s %-5s %-8s %-2s %-10s | %-14s %-6s %-5s %-7s %-10s %s\n' N sigma mu p guess status newton maps sec kappa_max rotation
while read -r N sigma mu p guess; do
  [ -z "$N" ] && continue
  out=$(timeout 300 "$B/orbitfind" -N "$N" -sigma "$sigma" -mu "$mu" -p "$p" -orbit_guess "$guess" -orbit_space shape \
        -stab 0 -orbit_error_budget 0 2>&1)
  st=$(printf '%s\n' "$out" | grep -oE '^  (NOT )?CONVERGED' | head -1 | tr -d ' ' )
  nw=$(printf '%s\n' "$out" | grep -oE 'after [0-9]+ Newton' | grep -oE '[0-9]+')
  mp=$(printf '%s\n' "$out" | grep -oE '[0-9]+ map evaluations' | grep -oE '[0-9]+')
  sec=$(printf '%s\n' "$out" | grep -oE 'map evaluations, [0-9.]+ s' | grep -oE '[0-9.]+ s' | tr -d ' s')
  kap=$(printf '%s\n' "$out" | grep -oE 'max \|kappa\| [0-9.e+-]+' | awk '{print $3}')
  rot=$(printf '%s\n' "$out" | grep -oE 'net rotation over [0-9]+ periods [0-9.e+-]+' | awk '{print $NF}')
  printf '%-4s %-5s %-8s %-2s %-10s | %-14s %-6s %-5s %-7s %-10s %s\n' "$N" "$sigma" "$mu" "$p" "$guess" "${st:-ERROR}" \
    "${nw:--}" "${mp:--}" "${sec:--}" "${kap:--}" "${rot:--}"
done <<'LIST'
32 0.75 4e5 3 evolve:20
32 0.75 5e5 3 evolve:20
32 0.75 2e5 1 evolve:20
32 0.5 4e5 1 evolve:20
32 0.5 6e5 1 evolve:20
32 1.0 6e5 1 evolve:20
48 0.75 4e5 1 evolve:20
48 0.75 6e5 1 evolve:20
64 0.5 6.44e5 2 evolve:20
64 0.75 4e5 1 evolve:20
LIST
