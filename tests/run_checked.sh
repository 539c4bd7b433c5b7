#!/usr/bin/env bash
# run_checked.sh PROGRAM [ARGS...]: runs a PETSc program with -options_left and fails if any option was unused
# (a misspelt option would otherwise be ignored silently) or if the program fails.
set -u
out=$(mktemp)
"$@" -options_left > "$out" 2>&1
rc=$?
cat "$out"
if grep -q "Option left:" "$out"; then
  echo "run_checked: FAIL: unused options (see 'Option left' above)"
  rm -f "$out"; exit 1
fi
rm -f "$out"
exit $rc
