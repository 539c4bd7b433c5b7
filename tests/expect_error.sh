#!/usr/bin/env bash
# expect_error.sh "MESSAGE" PROGRAM [ARGS...]: passes when PROGRAM exits non-zero and its output contains MESSAGE
# (fixed string). Also checks that no file named by "-o FILE" was created or damaged: FILE must not change.
set -u
msg=$1; shift
out=$(mktemp)
ofile=""; prev=""
for a in "$@"; do [ "$prev" = "-o" ] && ofile=$a; prev=$a; done
before=""; [ -n "$ofile" ] && [ -e "$ofile" ] && before=$(md5sum "$ofile" | cut -d' ' -f1)
"$@" > "$out" 2>&1
rc=$?
cat "$out"
status=0
if [ $rc -eq 0 ]; then echo "expect_error: FAIL: exit code 0, expected an error"; status=1; fi
if ! grep -qF -- "$msg" "$out"; then echo "expect_error: FAIL: message not found: $msg"; status=1; fi
if [ -n "$ofile" ]; then
  after=""; [ -e "$ofile" ] && after=$(md5sum "$ofile" | cut -d' ' -f1)
  if [ "$before" != "$after" ]; then echo "expect_error: FAIL: output file $ofile was created or changed"; status=1; fi
  if ls "$ofile".tmp.* > /dev/null 2>&1; then echo "expect_error: FAIL: temporary file left behind"; status=1; fi
fi
rm -f "$out"
[ $status -eq 0 ] && echo "expect_error: OK (exit $rc, message found)"
exit $status
