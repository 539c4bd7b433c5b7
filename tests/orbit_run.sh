#!/usr/bin/env bash
# orbit_run.sh [-e CODE] [-r REGEX]... [-x REGEX]... -- PROGRAM [ARGS...]: runs PROGRAM through run_checked.sh (fails
# on unused options) and passes when it exits CODE (0 unless -e), its output matches every -r REGEX and no -x REGEX
# (grep -E).
set -u
here=$(cd "$(dirname "$0")" && pwd)
req=(); forbid=(); code=0
while [ $# -gt 0 ] && [ "$1" != "--" ]; do
  case $1 in
    -e) code=$2; shift 2 ;;
    -r) req+=("$2"); shift 2 ;;
    -x) forbid+=("$2"); shift 2 ;;
    *) echo "orbit_run: unknown argument $1"; exit 2 ;;
  esac
done
shift
out=$(mktemp)
"$here/run_checked.sh" "$@" > "$out" 2>&1
rc=$?
cat "$out"
status=0
[ $rc -eq "$code" ] || { echo "orbit_run: FAIL: exit code $rc, expected $code"; status=1; }
for r in "${req[@]+"${req[@]}"}"; do
  if grep -qE -- "$r" "$out"; then echo "orbit_run: found     /$r/"; else echo "orbit_run: FAIL: missing /$r/"; status=1; fi
done
for r in "${forbid[@]+"${forbid[@]}"}"; do
  if grep -qE -- "$r" "$out"; then echo "orbit_run: FAIL: found forbidden /$r/"; status=1; else echo "orbit_run: absent    /$r/"; fi
done
rm -f "$out"
[ $status -eq 0 ] && echo "orbit_run: OK"
exit $status
