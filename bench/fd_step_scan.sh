#!/usr/bin/env bash
# fd_step_scan.sh: how the accuracy of Newton's products D F^p v depends on their finite-difference step and type at a
# strongly unstable orbit (issue #7: the N = 64, sigma 0.75 period-2 orbit past its fold, |m| up to 8.3, whose GMRES
# solves broke down at the default step). One Newton iteration of orbitfind at mu = 4.19e5 from the orbit at
# 4.179195e5 (tests/data/p2-n64-4.18e5.h5) per setting, with -orbit_fd_h_min equal to the step (no refinement).
# Table: type, relative step h, GMRES iterations, GMRES's own last residual and the true one |(D F - I) dx + F|,
# both relative to |F|, and the KSP reason. A linear operator has both equal; the gap is the products' inconsistency.
#   usage: [PROG=build/orbitfind] bench/fd_step_scan.sh > table.txt
case "${1:-}" in -h|--help) sed -n '2,/^[^#]/{/^#/s/^# \{0,1\}//p}' "$0"; exit 0;; esac
set -uo pipefail
here=$(cd "$(dirname "$0")/.." && pwd)
PROG=${PROG:-$here/build/orbitfind}
export OPENBLAS_CORETYPE=${OPENBLAS_CORETYPE:-Haswell} # the kernels of the tests and timings (docs/accuracy.md)
echo "# $(date -u +%FT%TZ) $(git -C "$here" rev-parse --short HEAD 2>/dev/null) $(uname -n) $(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2)"
echo "# orbitfind -N 64 -sigma 0.75 -p 2 -orbit_space shape -mu 4.19e5 -orbit_guess file:tests/data/p2-n64-4.18e5.h5 -snes_max_it 1"
echo "# type h gmres_its own_residual_rel true_residual_rel ksp_reason"
for type in forward central; do
  for h in 1e-3 1e-4 1e-5 3e-6 1e-6 1e-7 1e-8; do
    out=$("$PROG" -N 64 -sigma 0.75 -p 2 -orbit_space shape -mu 4.19e5 -orbit_guess "file:$here/tests/data/p2-n64-4.18e5.h5" \
      -stab 0 -orbit_adapt_tol 0 -orbit_error_budget 0 -snes_max_it 1 -orbit_fd_type $type -orbit_fd_h $h -orbit_fd_h_min $h \
      -ksp_monitor_true_residual -ksp_converged_reason 2>&1)
    echo "$out" | awk -v t=$type -v h=$h '
      /KSP preconditioned resid norm/ { if (b == "") b = $6; it = $1; own = $6; tru = $10 }
      /Linear solve/ && r == "" { r = $0; sub(/.* due to /, "", r); sub(/ iterations.*/, "", r) }
      END { printf "%s %s %d %.2e %.2e %s\n", t, h, it, own / b, tru / b, r }'
  done
done
