#!/usr/bin/env sh
# plot_check.sh SRC BRANCH.h5 [MORE.h5 ...]: examples/plot_branch.py draws the branch files, and reads the same branch
# from its tools/branch_table.py table (the form bench/ keeps) with the same points, branches and special points.
# Exit 77 (skipped) without Debian's python3-h5py and python3-matplotlib.
set -eu
src=$1; shift
py=/usr/bin/python3
$py -c 'import h5py, matplotlib' 2>/dev/null || exit 77
$py "$src/examples/plot_branch.py" "$@" -o branch.png
test -s branch.png
$py "$src/tools/branch_table.py" "$1" > plot_check.txt
a=$($py "$src/examples/plot_branch.py" "$1" -o plot_check_h5.png | grep " points, " | cut -d: -f2)
b=$($py "$src/examples/plot_branch.py" plot_check.txt -o plot_check_txt.png | grep " points, " | cut -d: -f2)
echo "from $1:$a"
echo "from its table:$b"
case $a in *" 0 special points") echo "plot_check: FAIL: $1 has no special point to compare"; exit 1 ;; esac
[ "$a" = "$b" ] || { echo "plot_check: FAIL: the table gives other counts"; exit 1; }
echo "plot_check: OK"
