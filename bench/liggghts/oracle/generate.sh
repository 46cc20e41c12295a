#!/usr/bin/env bash
# Regenerates tests/data/liggghts/*.txt, the LIGGGHTS reference trajectories of
# tests/test_liggghts_oracle.cpp. Needs liggghts (Debian package liggghts 3.8.0) and python3.
# Usage: bench/liggghts/oracle/generate.sh [output-dir]   (default: tests/data/liggghts)
set -euo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
root="$(cd "$here/../../.." && pwd)"
out="${1:-$root/tests/data/liggghts}"
mkdir -p "$out"
work="$(mktemp -d)"
trap 'rm -rf "$work"' EXIT
cp "$here"/*.in "$here"/*.data "$work"/
cd "$work"

version="$(liggghts -in /dev/null 2>&1 | sed -n 's/^LIGGGHTS (Version \(.*\)).*/\1/p' | head -1)"
echo "using LIGGGHTS: $version"

# run CASE INPUT DATAFILE EVERY KEY=VALUE... [-- extra liggghts args]
run() {
  local case="$1" input="$2" data="$3" every="$4"
  shift 4
  local meta=() extra=()
  while [ $# -gt 0 ]; do
    if [ "$1" = "--" ]; then shift; extra=("$@"); break; fi
    meta+=("$1"); shift
  done
  echo "== $case: liggghts -in $input ${extra[*]:-}"
  liggghts -in "$input" -log "$case.log" -screen none -var out "$case" "${extra[@]}"
  python3 "$here/convert.py" "$case" "$data" "$case.dump" "$out/$case.txt" "$every" \
    "liggghts=$version" "${meta[@]}"
}

run case_a_pair case_a_pair.in case_a_pair.data 10 dt=1e-8 steps=600 cohesion=sjkr \
  "gravity=0 0 0" wall=none
run case_d_pair_sjkr2 case_a_pair.in case_a_pair.data 10 dt=1e-8 steps=600 cohesion=sjkr2 \
  "gravity=0 0 0" wall=none -- -var coh sjkr2
run case_b_wall case_b_wall.in case_b_wall.data 1000 dt=1e-8 steps=200000 cohesion=sjkr \
  "gravity=0 0 -9.81" wall=zplane0
run case_e_wall_sjkr2 case_b_wall.in case_b_wall.data 1000 dt=1e-8 steps=100000 cohesion=sjkr2 \
  "gravity=0 0 -9.81" wall=zplane0 -- -var coh sjkr2 -var steps 100000
run case_c_cluster case_c_cluster.in case_c_cluster.data 20 dt=1e-8 steps=800 cohesion=sjkr \
  "gravity=0 0 0" wall=none
ls -l "$out"
