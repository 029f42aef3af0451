#!/usr/bin/env bash
# Side-by-side timing of seeddem and LIGGGHTS-PUBLIC 3.8 on the same settled
# bed (issue 22; docs/benchmarks.md, "Side by side with LIGGGHTS 3.8"):
# seeddem_bench's case (a), 10 000 spheres of 5 mm settled in a 100 x 100 mm
# box of plane walls, exported once, then STEPS steps of it timed in each
# program on one core, the two programs alternated REPEATS times.
#
#   apt-get install -y liggghts          # Debian 12: LIGGGHTS-PUBLIC 3.8.0
#   docs/benchmarks/liggghts/run_side_by_side.sh [BENCH [WORK]]
#
# BENCH: the seeddem_bench binary (default build/metering/seeddem_bench),
# WORK: a scratch folder (default /tmp/seeddem_liggghts; the settled state is
# cached there, so a second call skips the 0.15 s settling). Environment:
# STEPS (default 20000), REPEATS (default 3), LIGGGHTS (default liggghts).
# Runs one program at a time; prints one row per run and the ratios.
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
bench=${1:-build/metering/seeddem_bench}
work=${2:-/tmp/seeddem_liggghts}
steps=${STEPS:-20000}
repeats=${REPEATS:-3}
lig=${LIGGGHTS:-liggghts}
export OMP_NUM_THREADS=1
mkdir -p "$work"
command -v "$lig" >/dev/null || { echo "no $lig: apt-get install -y liggghts" >&2; exit 2; }
[ -x "$bench" ] || { echo "no seeddem_bench at $bench" >&2; exit 2; }
[ -x /usr/bin/time ] || { echo "no /usr/bin/time: apt-get install -y time" >&2; exit 2; }

# 1. Settle (or load the cached state) and export the bed.
"$bench" --only spheres_10k_d5mm --state-cache "$work/cache" --threads 1 --steps 1 \
  --export-liggghts "$work/bed.data" | tee "$work/export.log"
dt=$(head -1 "$work/bed.data" | sed -n 's/.*, dt \([^ ]*\) s.*/\1/p')
atoms=$(awk '$2 == "atoms" {print $1; exit}' "$work/bed.data")
echo "bed: $atoms spheres, dt $dt s, $steps steps per run, $repeats runs of each program"

# LIGGGHTS' setup (start, read_data, first neighbour list) in CPU seconds:
# a 0-step run, subtracted from each run's process CPU to get its loop's.
/usr/bin/time -f "%e %U %S" -o "$work/lig0.time" \
  "$lig" -in "$here/bed.in" -var data "$work/bed.data" -var dt "$dt" -var steps 0 -log "$work/lig0.log" \
  >/dev/null
lig_setup=$(awk '{print $2 + $3}' "$work/lig0.time")
echo "LIGGGHTS setup (0-step run): $lig_setup s cpu"

rows="$work/runs.txt"
: >"$rows"
for r in $(seq 1 "$repeats"); do
  load=$(cut -d' ' -f1-3 /proc/loadavg)
  echo "run $r: LIGGGHTS, load average before: $load"
  log="$work/lig$r.log"
  /usr/bin/time -f "%e %U %S" -o "$work/lig$r.time" \
    "$lig" -in "$here/bed.in" -var data "$work/bed.data" -var dt "$dt" -var steps "$steps" -log "$log" >/dev/null
  # thermo rows: Step Atoms KinEng erot ketot pairs walls contacts CPU
  awk -v run="$r" -v load="$load" -v steps="$steps" -v setup="$lig_setup" -v tf="$work/lig$r.time" '
    BEGIN { getline t < tf; split(t, a, " "); wall = a[1]; cpu = a[2] + a[3] - setup }
    $1 == "Step" { on = 1; next }
    /^Loop time/ { loop = $4; on = 0 }
    on && $1 ~ /^[0-9]+$/ { n++; c += $8; p += $6; w += $7; atoms = $2; if (n == 1) ke0 = $5; ke = $5 }
    END { c /= n; printf "%s LIGGGHTS %s | %d | %.2f | %.2f (process %.2f) | %.0f | %.0f | %.0f (%.0f pairs + %.0f walls) | %.1f | %.3g -> %.3g\n",
          run, load, atoms, cpu, loop, wall, steps / cpu, steps / loop, c, p / n, w / n, 1e9 * cpu / (c * steps), ke0, ke }' \
    "$log" | tee -a "$rows"

  load=$(cut -d' ' -f1-3 /proc/loadavg)
  echo "run $r: seeddem, load average before: $load"
  log="$work/seeddem$r.log"
  /usr/bin/time -f "%e %U %S" -o "$work/seeddem$r.time" \
    "$bench" --only spheres_10k_d5mm --state-cache "$work/cache" --threads 1 --steps "$steps" >"$log"
  awk -v run="$r" -v load="$load" -v steps="$steps" -v tf="$work/seeddem$r.time" '
    BEGIN { getline t < tf; split(t, a, " "); pwall = a[1] }
    /spheres_10k_d5mm:/ { atoms = $4; for (i = 1; i <= NF; i++) if ($i == "KE") ke0 = $(i + 1) }
    /thread\(s\):.*steps\/s/ { rate = $3; c = $(NF - 1); sub(/^\(/, "", c) }
    /thread\(s\):.*cpu/ { cpu = $4; ke = $(NF - 1) }
    END { wall = steps / rate
          printf "%s seeddem %s | %d | %.2f | %.2f (process %.2f) | %.0f | %.0f | %.0f | %.1f | %.3g -> %.3g\n",
          run, load, atoms, cpu, wall, pwall, steps / cpu, rate, c, 1e9 * cpu / (c * steps), ke0, ke }' \
    "$log" | tee -a "$rows"
done

echo
# cpu: CPU seconds of the timed steps (seeddem_bench's cpu line; LIGGGHTS:
# user + sys of the process less its 0-step setup); wall: the timed loop
# (seeddem_bench's steps/s; LIGGGHTS' "Loop time"), the whole process in ().
echo "| run | program | load (1, 5, 15 min) | spheres | cpu s | wall s | steps per cpu-s | steps/s (wall) | contacts/step | ns cpu per contact-step | KE before -> after [J] |"
echo "|---|---|---|---|---|---|---|---|---|---|---|"
awk '{ run = $1; prog = $2; load = $3 ", " $4 ", " $5; $1 = $2 = $3 = $4 = $5 = ""; sub(/^ *\| */, "");
       print "| " run " | " prog " | " load " | " $0 " |" }' "$rows"
awk '$2 == "LIGGGHTS" { split($0, f, "|"); l[$1] = f[3] + 0; lw[$1] = f[4] + 0 }
     $2 == "seeddem"  { split($0, f, "|"); s[$1] = f[3] + 0; sw[$1] = f[4] + 0 }
     END { for (r in l) printf "run %s: seeddem / LIGGGHTS cpu %.2f, wall %.2f\n", r, s[r] / l[r], sw[r] / lw[r] }' "$rows" | sort
