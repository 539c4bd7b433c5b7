#!/usr/bin/env bash
# newton_fd.sh: Newton's products D F^p v by forward against central frozen-step differences (-orbit_fd_type), and
# the forward step (-orbit_fd_h), on one scene: Newton and GMRES iterations, map evaluations, wall, and the
# leading multiplier of the converged orbit (always from central differences).
#   usage: [BIN=build] [SCENE=options/quickstart.opts] [HS="3e-5 1e-5 3e-6 1e-6 1e-8"] [EXTRA=..] bench/newton_fd.sh
case "${1:-}" in -h|--help) sed -n '2,/^[^#]/{/^#/s/^# \{0,1\}//p}' "$0"; exit 0;; esac
set -uo pipefail
here=$(cd "$(dirname "$0")/.." && pwd)
BIN=${BIN:-$here/build} SCENE=${SCENE:-$here/options/quickstart.opts} HS=${HS:-3e-5 1e-5 3e-6 1e-6 1e-8} EXTRA=${EXTRA:-}
out=$(mktemp -d)
echo "# $(date -u +%FT%TZ) $(git -C "$here" rev-parse --short HEAD) $(uname -n), BIN=$BIN SCENE=$SCENE EXTRA=$EXTRA"
one() { # one LABEL ARGS...
  local label=$1; shift
  "$BIN"/orbitfind -options_file "$SCENE" $EXTRA "$@" -stab_dense -o "$out/o.h5" -o_overwrite 2>&1 |
    awk -v l="$label" '/CONVERGED/ {sub(/^ +/, ""); c = $0} /leading \|m\|/ {match($0, /leading \|m\| = [0-9.e+-]+/); m = substr($0, RSTART, RLENGTH)}
                       END {printf "%-22s %s; %s\n", l, c, m}'
}
one "central h 1e-5" -orbit_fd_type central -orbit_fd_h 1e-5
for h in $HS; do one "forward h $h" -orbit_fd_type forward -orbit_fd_h "$h"; done
rm -rf "$out"
