#!/usr/bin/env bash
# cont_n256.sh: issue #7's N = 256, sigma = 0.75 diagram on the CPU (corotating frame, the default there), one branch
# family per call. straight, second, second-up and probe run in curvature unknowns (-orbit_space curvature, the
# paper's reset map: bench/RESULTS.md section 4; shape unknowns stall on the straight family, docs/limits.md);
# shape-probe and shape-branch in shape unknowns. Each call writes OUT/<what>.h5 (rewritten after every point, so a
# run stopped early keeps its points) and OUT/<what>.log. Tables: tools/branch_table.py OUT/<what>.h5 --nmult 3.
#   straight: the straight orbit from mu = 1e5 up to 1e6 by arclength continuation, SLEPc multipliers at every point,
#             special points located, then (-cont_switch) the branch out of the first branch point
#   second:   the second stable buckled orbit (free evolution from the default start at 3.64e5 lands on it), followed
#             downwards to find where it ends
#   second-up FILE:K: the same orbit followed upwards from point K of the 'second' run's file
#   probe MU: the period-1 orbit Newton finds from 15 periods of free evolution at MU, with its multipliers
#   shape-probe MU: the filament's period-1 orbit (shape unknowns: it must not turn) from 300 periods of free evolution
#             at MU, with its multipliers (bench/RESULTS.md: curvature fixed points that turn are not the filament's)
#   shape-branch FILE DIR: the filament's buckled branch in shape unknowns from the orbit in FILE (a shape-probe's),
#             DIR 1 up or -1 down in mu
#   usage: [PROG=build/orbitcont] [OUT=.] bench/cont_n256.sh straight|second|second-up FILE:K|probe MU|shape-probe MU|shape-branch FILE DIR [extra options]
case "${1:-}" in -h|--help) sed -n '2,/^[^#]/{/^#/s/^# \{0,1\}//p}' "$0"; exit 0;; esac
set -euo pipefail
what=${1:?straight, second, second-up FILE:K or probe MU}; shift
out=${OUT:-.}
mkdir -p "$out"
here=$(cd "$(dirname "$0")/.." && pwd)
prog=${PROG:-$here/build/orbitcont}
common=(-N 256 -sigma 0.75 -cont_monitor)
case $what in
straight)
  args=(-orbit_space curvature -mu 1e5 -orbit_guess straight -orbit_adapt_tol 0 -cont_ds 0.05 -cont_ds_max 0.12 -cont_switch
        -cont_max_branches 2 -cont_mu_max 1e6 -cont_max_steps 40 -stab_eps_nev 3 -stab_eps_ncv 12 -stab_eps_tol 1e-7)
  tag=straight ;;
second)
  args=(-orbit_space curvature -mu 3.64e5 -orbit_guess evolve:15 -cont_direction -1 -cont_ds 0.3 -cont_ds_max 0.8 -cont_mu_min 2.5e5
        -cont_max_steps 30 -stab_eps_nev 2 -stab_eps_ncv 10 -stab_eps_tol 1e-6 -snes_monitor)
  tag=second ;;
second-up)
  start=${1:?second-up needs FILE:K}; shift
  common=(-cont_monitor)
  args=(-orbit_space curvature -cont_restart "$start" -cont_reverse -cont_ds 0.4 -cont_ds_max 0.8 -cont_mu_max 1e6 -cont_max_steps 30
        -stab_eps_nev 2 -stab_eps_ncv 10 -stab_eps_tol 1e-6 -snes_monitor)
  tag=second-up ;;
probe)
  mu=${1:?probe needs a mu}; shift
  prog=${PROG:-$here/build/orbitfind}
  common=(-N 256 -sigma 0.75)
  args=(-orbit_space curvature -mu "$mu" -orbit_guess evolve:15 -stab 1 -stab_eps_nev 3 -stab_eps_ncv 12 -stab_eps_tol 1e-6 -snes_monitor)
  tag=probe-$mu ;;
shape-probe)
  mu=${1:?shape-probe needs a mu}; shift
  prog=${PROG:-$here/build/orbitfind}
  common=(-N 256 -sigma 0.75)
  args=(-mu "$mu" -orbit_space shape -orbit_guess evolve:300 -stab 1 -stab_eps_nev 3 -stab_eps_ncv 12 -stab_eps_tol 1e-6 -snes_monitor)
  tag=shape-probe-$mu ;;
shape-branch)
  file=${1:?shape-branch needs FILE DIR}; dir=${2:?shape-branch needs FILE DIR}; shift 2
  mu=$(/usr/bin/python3 -c "import h5py,sys; print(repr(float(h5py.File(sys.argv[1],'r')['/orbit'].attrs['mu'])))" "$file")
  common=(-N 256 -sigma 0.75 -cont_monitor)
  args=(-mu "$mu" -orbit_space shape -orbit_guess "file:$file" -cont_direction "$dir" -cont_ds 0.2 -cont_ds_max 0.6 -cont_mu_min 2.5e5
        -cont_mu_max 1e6 -cont_max_steps 40 -stab_eps_nev 3 -stab_eps_ncv 12 -stab_eps_tol 1e-6)
  tag=shape-branch$dir ;;
*) echo "cont_n256.sh: unknown '$what' (straight, second, second-up FILE:K, probe MU, shape-probe MU, shape-branch FILE DIR)" >&2; exit 2 ;;
esac
export OPENBLAS_CORETYPE=${OPENBLAS_CORETYPE:-Haswell} # the kernels of the tests and timings (docs/accuracy.md)
/usr/bin/time -f "wall %e s" "$prog" "${common[@]}" "${args[@]}" "$@" -o "$out/$tag.h5" -o_overwrite 2>&1 | tee "$out/$tag.log"
