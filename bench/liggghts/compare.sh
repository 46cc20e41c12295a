#!/usr/bin/env bash
# PowderBed vs LIGGGHTS, side by side on this machine (not part of CI).
#
# Runs `powderbed bench` (1 and 2 OpenMP threads) and LIGGGHTS (1 and 2 MPI processes) back to
# back on the same case: the paper's spreading bed, 4500 particles settled once by PowderBed (its
# bench cache, exported by export_settled.py), dt 4e-8 s, 20000 steps, the bed at rest and the
# blade moving at 100 mm/s (bench.in). Each repeat runs PowderBed's four timings (1 thread: both
# cases, then 2 threads), then LIGGGHTS' four (1 process, then 2), so both codes see the same
# machine load. Prints the medians and the ratio ours/LIGGGHTS and writes
# results/liggghts-compare.json. Speeds are particle-steps per wall-clock second of the timed loop;
# the CPU seconds of each whole process (both cases, setup included) are reported too, a figure
# less sensitive to the other jobs on a shared machine. Builds nothing: it uses the existing
# build/powderbed (or --powderbed PATH) and installs Debian's liggghts (and openmpi-bin for mpirun) with apt-get only if
# they are missing.
#
# usage: bench/liggghts/compare.sh [--repeats N] [--steps N] [--powderbed PATH] [--json PATH]
#                                  [--idle passive|spin] [--split y|x] [--keep DIR]
#   --repeats  runs per case and worker count, the median is reported (default 3)
#   --steps    timed steps per run (default 20000)
#   --idle     passive (default): idle workers sleep instead of spinning, OMP_WAIT_POLICY=passive
#              for PowderBed and `--mca mpi_yield_when_idle 1` for Open MPI. On a shared machine a
#              spinning thread or rank that waits for a descheduled partner burns the core the
#              partner needs, and both codes then run 2 workers several times slower than 1.
#              spin: both codes' defaults (fine on an otherwise idle machine).
#   --split    how LIGGGHTS cuts the box for 2 processes: y (default; the periodic width, half the
#              bed each) or x (LIGGGHTS' own choice for this box: one process gets ~all particles)
#   --keep     run in DIR and keep the run folders there (default: a temporary folder, deleted)
set -euo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
root="$(cd "$here/../.." && pwd)"

repeats=3
steps=20000
powderbed="$root/build/powderbed"
json="$root/results/liggghts-compare.json"
idle=passive
split=y
keep=""
while [ $# -gt 0 ]; do
  case "$1" in
    --repeats) repeats="$2"; shift 2 ;;
    --steps) steps="$2"; shift 2 ;;
    --powderbed) powderbed="$2"; shift 2 ;;
    --json) json="$2"; shift 2 ;;
    --idle) idle="$2"; shift 2 ;;
    --split) split="$2"; shift 2 ;;
    --keep) keep="$2"; shift 2 ;;
    -h|--help) sed -n '2,/^set -euo/p' "$0" | sed '$d; s/^# \{0,1\}//'; exit 0 ;;
    *) echo "compare.sh: unknown option $1 (see --help)" >&2; exit 2 ;;
  esac
done
case "$idle" in passive|spin) ;; *) echo "compare.sh: --idle passive|spin" >&2; exit 2 ;; esac
case "$split" in x|y) ;; *) echo "compare.sh: --split y|x" >&2; exit 2 ;; esac

# --- tools: Debian's liggghts and mpirun, installed only when missing ---------------------------
apt_install() {
  local sudo=""
  [ "$(id -u)" -eq 0 ] || sudo="sudo"
  echo "compare.sh: installing $* with apt-get"
  $sudo apt-get update -qq
  DEBIAN_FRONTEND=noninteractive $sudo apt-get install -y -qq "$@"
}
command -v liggghts >/dev/null || apt_install liggghts
command -v mpirun >/dev/null || apt_install openmpi-bin
command -v python3 >/dev/null || { echo "compare.sh: needs python3" >&2; exit 1; }
[ -x "$powderbed" ] || { echo "compare.sh: no $powderbed (build PowderBed first)" >&2; exit 1; }

mpi=(mpirun --bind-to none)
[ "$(id -u)" -ne 0 ] || mpi+=(--allow-run-as-root)
if [ "$idle" = passive ]; then
  export OMP_WAIT_POLICY=passive
  mpi+=(--mca mpi_yield_when_idle 1)
fi

# --- the settled bed: PowderBed's bench cache, settled once if missing -------------------------
# Its name ends in the fingerprint of the geometry it was settled in (apps/cmd_bench.cpp):
# settled-4500-seed1-dt40000ps-HASH.bin. The walls written here are geometry.py's, so the binary
# must use the cache with geometry.py's fingerprint.
cache_dir="$(dirname "$(readlink -f "$powderbed")")/bench-cache"
cache_name="$(python3 "$here/geometry.py" cache-name --particles 4500 --seed 1 --dt 4e-8)"
cache="$cache_dir/$cache_name"
if ! python3 "$here/geometry.py" check "$root/studies/spreading_geometry.hpp"; then
  echo "compare.sh: warning: bench/liggghts/geometry.py differs from studies/spreading_geometry.hpp" \
       "(update geometry.py); going on only if $powderbed was built with geometry.py's geometry" >&2
fi
if [ -n "$keep" ]; then
  mkdir -p "$keep" && work="$(cd "$keep" && pwd)"
  rm -rf "$work"/liggghts-* "$work"/ours-*
else
  work="$(mktemp -d)"
  trap 'rm -rf "$work"' EXIT
fi
# Ask the binary which cache it uses (a 1-step bench; it settles the bed first if it is missing).
[ -f "$cache" ] || echo "compare.sh: no settled bed $cache yet: powderbed bench settles it (minutes)"
"$powderbed" bench --steps 1 --repeats 1 --threads 1 --cache "$cache_dir" \
    --json "$work/probe.json" > "$work/probe.txt" || { cat "$work/probe.txt"; exit 1; }
used="$(sed -n 's/^bench: settled bed from cache \(.*\)$/\1/p; s/^bench: settling .*(cached in \(.*\))$/\1/p' \
        "$work/probe.txt" | head -1)"
if [ "$(basename "$used")" != "$cache_name" ] || [ ! -f "$cache" ]; then
  echo "compare.sh: $powderbed uses the settled bed ${used:-?}, not $cache_name: its geometry" \
       "(or powder) is not bench/liggghts/geometry.py's; update geometry.py or use another build" >&2
  exit 1
fi
python3 "$here/export_settled.py" "$cache" "$work/settled.data"
python3 "$here/make_meshes.py" "$work" >/dev/null

lig_version="$(cd "$work" && liggghts -log none -h 2>/dev/null | sed -n 's/^LIGGGHTS (Version \(.*\)).*/\1/p' | head -1 || true)"
python3 - "$work/meta.json" <<EOF
import json, os, platform, subprocess, sys, datetime
def sh(cmd):
    try:
        return subprocess.run(cmd, shell=True, capture_output=True, text=True).stdout.strip()
    except Exception:
        return ""
meta = {
  "benchmark": "paper spreading bed (Table 1): powderbed bench vs LIGGGHTS bench/liggghts/bench.in",
  "date": datetime.datetime.now().astimezone().isoformat(timespec="seconds"),
  "machine": sh("lscpu | sed -n 's/^Model name: *//p' | head -1"),
  "cpus": os.cpu_count(),
  "kernel": platform.release(),
  "powderbed": "$powderbed",
  "powderbed_git": sh("git -C '$root' describe --always --dirty"),
  "powderbed_binary_sha256": sh("sha256sum '$powderbed' | cut -c1-16"),
  "powderbed_binary_mtime": datetime.datetime.fromtimestamp(os.path.getmtime("$powderbed")).isoformat(timespec="seconds"),
  "liggghts": "$lig_version",
  "mpirun": sh("mpirun --version | head -1"),
  "settled_bed": "$cache",
  "geometry_fingerprint": "$(python3 "$here/geometry.py" fingerprint)",
  "particles": int(open("$work/settled.data").read().split("\n")[2].split()[0]),
  "steps": $steps, "timestep_s": 4e-8, "blade_speed_m_s": 0.1,
  "repeats": $repeats, "workers": [1, 2],
  "idle_policy": "$idle", "liggghts_split_2_procs": "$split",
  "liggghts_walls": "make_meshes.py: planes and the tables' rounded edges as primitive walls "
                    "(zplane, xplane, ycylinder), flat faces and the blade as STL meshes, the "
                    "blade's rounded edges 32 facets per quarter circle",
}
json.dump(meta, open(sys.argv[1], "w"), indent=2)
EOF

# --- the runs ------------------------------------------------------------------------------------
TIMEFORMAT="%R %U %S"
run_liggghts() {  # CASE BLADE_SPEED PROCS REPEAT
  local dir="$work/liggghts-$1-np$3-r$4" ysplit=0
  [ "$split" = y ] && ysplit=1
  mkdir -p "$dir"
  ln -sf "$work"/*.stl "$work/walls.in" "$work/settled.data" "$dir/"
  cut -d' ' -f1 /proc/loadavg > "$dir/load.txt"
  ( cd "$dir" && { time "${mpi[@]}" -np "$3" liggghts -in "$here/bench.in" -log log.lammps \
      -var blade "$2" -var steps "$steps" -var oracle "$here/oracle" -var ysplit "$ysplit" \
      > screen.txt 2>&1 ; } 2> time.txt ) || {
    echo "compare.sh: LIGGGHTS failed, see $dir/screen.txt" >&2; tail -20 "$dir/screen.txt" >&2; exit 1; }
  echo "  LIGGGHTS  $1 np$3: $(grep -o 'Loop time of [^ ]*' "$dir/screen.txt" | awk '{print $4}') s"
}
for r in $(seq 1 "$repeats"); do
  echo "== repeat $r/$repeats (load $(cut -d' ' -f1-3 /proc/loadavg))"
  for t in 1 2; do
    { time "$powderbed" bench --steps "$steps" --repeats 1 --threads "$t" --cache "$cache_dir" \
        --json "$work/ours-$r-t$t.json" > "$work/ours-$r-t$t.txt" ; } 2> "$work/ours-$r-t$t.time"
    sed -n 's/^\(bed_at_rest\|blade_100mm\)/  PowderBed \1/p' "$work/ours-$r-t$t.txt"
  done
  for p in 1 2; do
    run_liggghts bed_at_rest 0.0 "$p" "$r"
    run_liggghts blade_100mm 0.1 "$p" "$r"
  done
done

python3 "$here/summarize.py" "$work" "$json"
[ -z "$keep" ] || echo "run folders kept in $work"
