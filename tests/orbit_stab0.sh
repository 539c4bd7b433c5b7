#!/usr/bin/env bash
# orbit_stab0.sh ORBITFIND [ARGS...]: -stab 0 computes nothing after the orbit. Runs ORBITFIND ARGS with -stab 0
# and with -stab 1 (both through run_checked.sh, with -log_view) and checks: -stab 0 prints no "Floquet
# multipliers" and its total of filament right-hand-side evaluations (the FilRHS event of -log_view) equals the
# integrator total in the orbit report (nothing integrated after the orbit); -stab 1 prints the multipliers and
# evaluates more right-hand sides than its orbit report.
set -u
here=$(cd "$(dirname "$0")" && pwd)
status=0
declare -A log rep
for s in 0 1; do
  out=$(mktemp)
  "$here/run_checked.sh" "$@" -stab $s -log_view > "$out" 2>&1
  rc=$?
  grep -vE '^(#|\||  *\||-{5})' "$out" | sed -n '/^Orbit (/,/^------/p' | head -40
  [ $rc -eq 0 ] || { echo "orbit_stab0: FAIL: -stab $s exited with $rc"; tail -30 "$out"; status=1; }
  log[$s]=$(awk '$1 == "FilRHS" {print $2}' "$out")
  rep[$s]=$(sed -n 's/.*integrator totals: [0-9]* steps, \([0-9]*\) RHS.*/\1/p' "$out")
  if grep -q "Floquet multipliers" "$out"; then fl=1; else fl=0; fi
  echo "orbit_stab0: -stab $s: Floquet report printed: $fl; RHS evaluations: $(printf %s "${log[$s]}") in total, $(printf %s "${rep[$s]}") at the orbit report"
  [ "$fl" = "$s" ] || { echo "orbit_stab0: FAIL: -stab $s and Floquet report printed = $fl"; status=1; }
  rm -f "$out"
done
if [ -z "${log[0]}" ] || [ -z "${rep[0]}" ] || [ -z "${log[1]}" ] || [ -z "${rep[1]}" ]; then
  echo "orbit_stab0: FAIL: could not read the FilRHS count (-log_view) or the integrator totals line"; exit 1
fi
[ "${log[0]}" -eq "${rep[0]}" ] || { echo "orbit_stab0: FAIL: -stab 0 evaluated ${log[0]} RHS, ${rep[0]} by the orbit report: something ran after it"; status=1; }
[ "${log[1]}" -gt "${rep[1]}" ] || { echo "orbit_stab0: FAIL: -stab 1 evaluated no RHS after the orbit report (${log[1]} vs ${rep[1]})"; status=1; }
[ "${log[0]}" -lt "${log[1]}" ] || { echo "orbit_stab0: FAIL: -stab 0 did not evaluate fewer RHS (${log[0]}) than -stab 1 (${log[1]})"; status=1; }
[ $status -eq 0 ] && echo "orbit_stab0: OK (-stab 0: ${log[0]} RHS; -stab 1: ${log[1]} RHS, $((log[1] - rep[1])) of them for the multipliers)"
exit $status
