#!/usr/bin/env bash
# The whole survey against the speed of the disk, in one paired run:
#   tmls process          the whole chain on a 24 M point paper-260m survey with its
#                         targets extracted from the scan, report included;
#   tmls process --no-html
#   CloudCompare          one static rigid transform of the same points (binary PLY in
#                         and out, its fastest path: this Debian build has no LAS);
#   cp                    of scan.las: the I/O floor.
# The commands run in turn, round after round (A B C D A B C D ...), page cache warm, so
# that a drift of the machine's speed hits all of them alike. Each figure is the
# minimum over the rounds (the least disturbed run), with the median beside it; the
# ratios are of the minima. Wall time, CPU time (user + sys) and peak memory are from
# /usr/bin/time. The machine's load (uptime) is printed before and after: on a busy
# machine read the CPU seconds and the ratios, not the wall times.
#
#   bash bench/cloudcompare_compare.sh [BUILD/bin/tmls]   (bench/run-all passes the tmls path)
#   TMLS_SCAN_BENCH_DATA=DIR   keeps the prepared survey in DIR between runs
#   TMLS_BENCH_ROUNDS=N        rounds (default 3)
#
# CloudCompare (Debian package `cloudcompare`) is a benchmark-only tool: nothing in
# TMLS builds, links or tests against it, and scripts/install-deps does not install it.
# Without it the comparison says so and runs TMLS and cp only. It runs headless:
# QT_QPA_PLATFORM=offscreen, -SILENT, -AUTO_SAVE OFF.
set -euo pipefail
here=$(cd "$(dirname "$0")/.." && pwd)
tmls="${1:-$here/build/bin/tmls}"
bin=$(dirname "$tmls")
bench="$bin/scan_bench"
rounds="${TMLS_BENCH_ROUNDS:-3}"
[ -x "$tmls" ] || { echo "cloudcompare_compare: $tmls is not built" >&2; exit 1; }
[ -x "$bench" ] || { echo "cloudcompare_compare: $bench is not built (it prepares the survey)" >&2; exit 1; }
[ -x /usr/bin/time ] || { echo "cloudcompare_compare: needs /usr/bin/time (Debian package time)" >&2; exit 1; }
have_cc=1
if ! command -v CloudCompare >/dev/null; then
  echo "cloudcompare_compare: CloudCompare is not installed (Debian package cloudcompare): TMLS and cp only" >&2
  have_cc=0
fi

# The runs' outputs go to a folder of this run's own, so that a kept data folder is
# only read (several runs may share it).
work=$(mktemp -d "${TMPDIR:-/tmp}/tmls-cc-compare-run.XXXXXX")
if [ -n "${TMLS_SCAN_BENCH_DATA:-}" ]; then
  data="$TMLS_SCAN_BENCH_DATA"
  mkdir -p "$data"
  trap 'rm -rf "$work"' EXIT
else
  data=$(mktemp -d "${TMPDIR:-/tmp}/tmls-cc-compare.XXXXXX")
  trap 'rm -rf "$work" "$data"' EXIT
fi
if [ ! -f "$data/scan.ply" ] || [ ! -f "$data/survey/survey.toml" ]; then
  "$bench" prepare "$data" "${TMLS_SCAN_BENCH_POINTS_PER_PROFILE:-1800}"
fi
las="$data/survey/scan.las"
ply="$data/scan.ply"
export QT_QPA_PLATFORM=offscreen
timing="$work/timing"

# run NAME COMMAND...: one timed run; appends "wall cpu peak_kb" to $work/NAME.runs.
run() {
  local name=$1
  shift
  rm -rf "$work/out"
  mkdir -p "$work/out"
  cat "$las" "$ply" > /dev/null 2>&1 || true  # page cache warm for everyone
  if ! /usr/bin/time -o "$timing" -f "%e %U %S %M" "$@" > "$work/$name.log" 2>&1; then
    echo "cloudcompare_compare: $name failed:" >&2
    tail -5 "$work/$name.log" >&2
    exit 1
  fi
  awk '{ printf "%s %.2f %s\n", $1, $2 + $3, $4 }' "$timing" >> "$work/$name.runs"
  rm -rf "$work/out"
}

# run_stats NAME COLUMN: "min median" of a column (1 wall, 2 cpu, 3 peak kB) over the runs.
run_stats() {
  sort -g -k"$2","$2" "$work/$1.runs" | awk -v c="$2" '{ v[NR] = $c } END {
    m = (NR % 2) ? v[(NR + 1) / 2] : (v[NR / 2] + v[NR / 2 + 1]) / 2; print v[1], m }'
}

names="process no_html cp"
[ "$have_cc" = 1 ] && names="process no_html cloudcompare cp"
load_before=$(uptime)
for ((round = 1; round <= rounds; ++round)); do
  run process "$tmls" --quiet process "$data/survey" --out "$work/out/process"
  run no_html "$tmls" --quiet process "$data/survey" --out "$work/out/process" --no-html
  if [ "$have_cc" = 1 ]; then
    run cloudcompare sh -c "cd '$work/out' && exec CloudCompare -SILENT -AUTO_SAVE OFF -NO_TIMESTAMP -O '$ply' \
      -APPLY_TRANS '$data/matrix.txt' -C_EXPORT_FMT PLY -PLY_EXPORT_FMT BINARY_LE -SAVE_CLOUDS FILE '$work/out/cc.ply'"
  fi
  run cp cp "$las" "$work/out/copy.las"
done
load_after=$(uptime)

# Stages of one more run (report.json), for the report's share of the run.
"$tmls" --quiet process "$data/survey" --out "$work/stages" > /dev/null 2>&1
points=$(awk '/"points": \{/ { on = 1 } on && /"in":/ { gsub(/[^0-9]/, "", $2); print $2; exit }' "$work/stages/report.json")

echo "the whole survey, $(( $(stat -c %s "$las") / 1000000 )) MB scan.las, ${points:-?} points (paper-260m), $(nproc) cores"
echo "  before: $load_before"
echo "  after:  $load_after"
echo "  $rounds rounds, commands in turn; min (median) of the rounds"
printf '  %-32s %16s %16s %14s\n' "" "wall s" "cpu s" "peak MB"
for n in $names; do
  read -r w_min w_med < <(run_stats "$n" 1)
  read -r c_min c_med < <(run_stats "$n" 2)
  read -r m_min _ < <(run_stats "$n" 3)
  case $n in
    process) label="tmls process (report)" ;;
    no_html) label="tmls process --no-html" ;;
    cloudcompare) label="CloudCompare -APPLY_TRANS (PLY)" ;;
    cp) label="cp scan.las" ;;
  esac
  printf '  %-32s %7.2f (%6.2f) %7.2f (%6.2f) %14d\n' "$label" "$w_min" "$w_med" "$c_min" "$c_med" $((m_min / 1024))
done
ratio() {  # ratio A B COLUMN
  local a b
  a=$(run_stats "$1" "$3" | cut -d' ' -f1)
  b=$(run_stats "$2" "$3" | cut -d' ' -f1)
  awk -v a="$a" -v b="$b" 'BEGIN { if (b > 0) printf "%.2fx", a / b; else print "n/a" }'
}
echo "  ratios of the minima (wall; goals in brackets):"
if [ "$have_cc" = 1 ]; then
  echo "    tmls process / CloudCompare transform:   $(ratio process cloudcompare 1)   [<= 0.25x]"
  echo "    tmls process --no-html / CloudCompare:   $(ratio no_html cloudcompare 1)"
fi
echo "    tmls process / cp:                       $(ratio process cp 1)   [<= 5x]"
echo "    tmls process --no-html / cp:             $(ratio no_html cp 1)   [<= 3x]"
echo "  stages of one run (report.json): wall s, share of the run, cpu s, cores busy (cpu / wall)"
awk '
  /"stages": \[/ { on = 1; next }
  on && /^  \]/ { on = 0 }
  on && /\{/ { name = ""; sec = 0; cpu = 0 }
  on && /"name":/ { name = $0; sub(/^[^:]*: *"/, "", name); sub(/",? *$/, "", name) }
  on && /"seconds":/ && !/cpu_seconds/ { v = $2; gsub(/,/, "", v); sec = v }
  on && /"cpu_seconds":/ { v = $2; gsub(/,/, "", v); cpu = v }
  on && /\}/ { ++n; nm[n] = name; t[n] = sec; c[n] = cpu; total += sec }
  END { for (i = 1; i <= n; ++i)
          printf "    %-24s %8.3f s %5.1f %%  %8.3f s  %4.2f\n", nm[i], t[i], 100 * t[i] / total, c[i], (t[i] > 0 ? c[i] / t[i] : 0) }
' "$work/stages/report.json"
rm -rf "$work"
