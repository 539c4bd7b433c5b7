#!/usr/bin/env bash
# cont_explore.sh: continuation runs at small N (bifurcation structure for the orbitcont tests and RESULTS.md) and
# the stability/Newton time ratio of a period-2 orbit, in parallel (one process each) on a many-core machine.
#   usage: OUT=dir bench/cont_explore.sh     needs the bundle (.bundle/bundle.tar.xz with bin/orbitcont, orbitfind)
case "${1:-}" in -h|--help) sed -n '2,/^[^#]/{/^#/s/^# \{0,1\}//p}' "$0"; exit 0;; esac
set -u
out=${OUT:-$PWD/cont-out}; mkdir -p "$out"
[ -x unpacked/bundle/run.sh ] || { mkdir -p unpacked && tar -C unpacked -xJf .bundle/bundle.tar.xz; }
B=$PWD/unpacked/bundle
# programs newer than the bundle (same libraries): .gpubin/<program> replaces the packed one
for p in .gpubin/orbitcont .gpubin/orbitfind .gpubin/orbitevolve .gpubin/orbitsweep; do [ -x "$p" ] && cp "$p" "$B/bin/"; done
lim=${LIMIT:-560}
job() { local name=$1; shift; ( cd "$out" && /usr/bin/time -v timeout $lim $B/run.sh "$@" > $name.log 2>&1; echo "exit $?" >> $name.log ) & }
common="-stab_dense -cont_monitor -quiet -o_overwrite"
# buckled period-1 branch at N = 32 upward from 2e5 (period doubling towards the period-2 orbit at 1.2e6?), with switching
[ -n "${EXPLORE:-}" ] && job up32 orbitcont -N 32 -mu 2e5 -orbit_guess evolve:30 -cont_ds 0.05 -cont_ds_max 0.2 -cont_max_steps 60 -cont_mu_max 3e6 -cont_switch $common -o up32.h5
# the strongly buckled period-1 branch at N = 32 from 0.84e6 up (period-2 orbits exist at 1.2e6)
[ -n "${EXPLORE:-}" ] && job pd32 orbitcont -N 32 -mu 0.84e6 -orbit_guess evolve:20 -cont_ds 0.1 -cont_ds_max 0.3 -cont_max_steps 40 -cont_mu_max 2e6 -cont_switch $common -o pd32.h5
# the same at N = 24 (a cheaper test case?), both directions
[ -n "${EXPLORE:-}" ] && job up24 orbitcont -N 24 -mu 2e5 -orbit_guess evolve:30 -cont_ds 0.05 -cont_ds_max 0.2 -cont_max_steps 40 -cont_mu_max 3e6 -cont_switch $common -o up24.h5
[ -n "${EXPLORE:-}" ] && job down24 orbitcont -N 24 -mu 2e5 -orbit_guess evolve:30 -cont_direction -1 -cont_ds 0.2 -cont_ds_max 0.3 -cont_max_steps 20 $common -o down24.h5
# straight branch at N = 32 through its branch point (~1.96e5 from the buckled branch) with switching
[ -n "${EXPLORE:-}" ] && job straight32 orbitcont -N 32 -mu 1.5e5 -orbit_guess straight -cont_ds 0.05 -cont_ds_max 0.1 -cont_max_steps 12 -cont_mu_max 3e5 -cont_switch $common -o straight32.h5
# period-2 orbit at N = 64, mu = 0.84e6 (the headline's parameters, smaller N): Newton vs stability time
job p2n64 orbitfind -N 64 -mu 0.84e6 -p 2 -orbit_guess evolve:20 -o p2n64.h5 -o_overwrite
job p2n48 orbitfind -N 48 -mu 0.84e6 -p 2 -orbit_guess evolve:20 -o p2n48.h5 -o_overwrite
# the multi-rank GPU path (issue 9): 2 ranks sharing the one GPU vs 1 rank on the CPU, the same small sweep
if [ -x "$B/bin/orbitsweep" ]; then
  ( cd "$out" && . $B/env.sh && timeout $lim mpiexec --allow-run-as-root --oversubscribe -n 2 orbitsweep -options_file $OLDPWD/options/sweep-small.opts -mobility_type cuda -info :sys -sweep_dir sweep-gpu2 > sweep-gpu2.log 2>&1; echo "exit $?" >> sweep-gpu2.log ) &
  ( cd "$out" && timeout $lim $B/run.sh orbitsweep -options_file $OLDPWD/options/sweep-small.opts -mobility_type cpu -integ_frame lab -sweep_dir sweep-cpu1 > sweep-cpu1.log 2>&1; echo "exit $?" >> sweep-cpu1.log ) &
fi
# the paper's Fig. 2 panels at reduced N (FIG2_N, default 128) alongside, through a wrapper that runs the bundled orbitsweep
if [ -n "${FIG2_N-128}" ] && [ -x "$B/bin/orbitsweep" ]; then
  printf '#!/bin/sh\nexec %s/run.sh orbitsweep "$@"\n' "$B" > "$out/orbitsweep.sh"; chmod +x "$out/orbitsweep.sh"
  ( OUT=$out/fig2 BIN=$out/orbitsweep.sh N=${FIG2_N:-128} TIMEOUT=$lim CKPT=60 bash bench/phase_fig2.sh > $out/fig2.log 2>&1 ) &
fi
wait
nproc > "$out/machine.txt"; grep -m1 "model name" /proc/cpuinfo >> "$out/machine.txt"
