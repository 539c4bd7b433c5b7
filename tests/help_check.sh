#!/usr/bin/env sh
# help_check.sh SRC: every Python script of the repository answers --help through argparse (exit 0, a "usage:"
# line, and nothing run), and every bench/*.sh answers --help with exit 0 and a description. Exit 77 (skipped)
# without Debian's python3-h5py, python3-numpy and python3-matplotlib, which the scripts import.
set -u
src=$1
py=/usr/bin/python3
$py -c 'import h5py, numpy, matplotlib' 2>/dev/null || exit 77
cd "$src" || exit 1
if git rev-parse --git-dir > /dev/null 2>&1; then
  pys=$(git ls-files '*.py'); shs=$(git ls-files 'bench/*.sh')
else
  pys=$(find examples bench tools tests -name '*.py' | sort); shs=$(ls bench/*.sh)
fi
fail=0; n=0
for f in $pys; do
  n=$((n + 1))
  out=$(MPLBACKEND=Agg timeout 60 $py "$f" --help 2>&1); rc=$?
  if [ $rc -ne 0 ] || ! printf '%s\n' "$out" | grep -q '^usage:'; then
    echo "FAIL $f --help: exit $rc"; printf '%s\n' "$out" | tail -3; fail=1
  elif ! grep -q argparse "$f"; then
    echo "FAIL $f: does not take its options through argparse"; fail=1
  fi
done
for f in $shs; do
  n=$((n + 1))
  out=$(timeout 60 bash "$f" --help 2>&1); rc=$?
  if [ $rc -ne 0 ] || [ -z "$out" ]; then echo "FAIL $f --help: exit $rc"; printf '%s\n' "$out" | tail -3; fail=1; fi
done
[ $fail -eq 0 ] && echo "help_check: $n scripts answer --help: OK"
exit $fail
