#!/usr/bin/env bash
# Georeferencing throughput side by side, in one run:
#   TMLS   write_point_cloud on a 24 M point paper-260m survey (read scan.las, every
#          point with its own pose, chainage tiles LAS 1.4 format 6 + chainage bytes);
#   CloudCompare  one static rigid transform of the same points (binary PLY in and
#          out: this Debian build of CloudCompare has no LAS support);
#   cp     of the scan's bytes: the I/O floor.
# Each is run 3 times, interleaved, after `sync`, page cache warm; the best of each
# is reported, with peak memory (/usr/bin/time). Also `tmls process` of the survey
# when the CLI has it.
#
# CloudCompare (Debian package `cloudcompare`) is a benchmark-only tool: nothing in
# TMLS builds, links or tests against it, and scripts/install-deps does not list it.
# Run headless: QT_QPA_PLATFORM=offscreen, -SILENT, -AUTO_SAVE OFF.
#
#   bash bench/cloudcompare_compare.sh [BUILD/bin/tmls]   (bench/run-all passes the tmls path)
#   TMLS_SCAN_BENCH_DATA=DIR keeps the prepared survey in DIR between runs.
set -euo pipefail
here=$(cd "$(dirname "$0")/.." && pwd)
tmls="${1:-$here/build/bin/tmls}"
bin=$(dirname "$tmls")
bench="$bin/scan_bench"
[ -x "$bench" ] || { echo "cloudcompare_compare: $bench is not built" >&2; exit 1; }
command -v /usr/bin/time >/dev/null || { echo "cloudcompare_compare: needs /usr/bin/time (package time)" >&2; exit 1; }
have_cc=1
command -v CloudCompare >/dev/null || { echo "cloudcompare_compare: CloudCompare not installed; TMLS and cp only" >&2; have_cc=0; }

if [ -n "${TMLS_SCAN_BENCH_DATA:-}" ]; then
  data="$TMLS_SCAN_BENCH_DATA"
  mkdir -p "$data"
else
  data=$(mktemp -d "${TMPDIR:-/tmp}/tmls-cc-compare.XXXXXX")
  trap 'rm -rf "$data"' EXIT
fi
if [ ! -f "$data/scan.ply" ] || [ ! -f "$data/survey/survey.toml" ]; then
  "$bench" prepare "$data" "${TMLS_SCAN_BENCH_POINTS_PER_PROFILE:-1800}"
fi
las="$data/survey/scan.las"
ply="$data/scan.ply"
work="$data/run"
export QT_QPA_PLATFORM=offscreen

warm() { cat "$las" "$ply" > /dev/null; }
# best_of VAR SECONDS: keeps the smaller.
best() { if [ -z "${!1}" ] || [ "$(echo "$2 < ${!1}" | bc -l)" = 1 ]; then printf -v "$1" '%s' "$2"; fi; }

tm_s=""; tm_mb=""; cc_s=""; cc_mb=""; cp_s=""; points=""
for round in 1 2 3; do
  rm -rf "$work"; mkdir -p "$work"; sync; warm
  t0=$(date +%s.%N); cp "$las" "$work/copy.las"; t1=$(date +%s.%N)
  best cp_s "$(echo "$t1 - $t0" | bc -l)"
  rm -f "$work/copy.las"; sync

  line=$(/usr/bin/time -f "TIME %e %M" "$bench" cloud "$data" "$work/tmls" 2>&1)
  points=$(echo "$line" | sed -n 's/^points \([0-9]*\) .*/\1/p')
  s=$(echo "$line" | sed -n 's/^points [0-9]* seconds \([0-9.]*\) .*/\1/p')
  mb=$(echo "$line" | sed -n 's/^TIME [0-9.]* \([0-9]*\)$/\1/p')
  best tm_s "$s"; tm_mb=$(( mb / 1024 ))
  rm -rf "$work/tmls"; sync

  if [ "$have_cc" = 1 ]; then
    ( cd "$work" && /usr/bin/time -f "TIME %e %M" CloudCompare -SILENT -AUTO_SAVE OFF -NO_TIMESTAMP -O "$ply" \
        -APPLY_TRANS "$data/matrix.txt" -C_EXPORT_FMT PLY -PLY_EXPORT_FMT BINARY_LE -SAVE_CLOUDS FILE "$work/cc.ply" \
        > "$work/cc.log" 2>&1 ) || { echo "CloudCompare failed:"; tail -5 "$work/cc.log"; exit 1; }
    s=$(sed -n 's/^TIME \([0-9.]*\) \([0-9]*\)$/\1/p' "$work/cc.log")
    mb=$(sed -n 's/^TIME \([0-9.]*\) \([0-9]*\)$/\2/p' "$work/cc.log")
    best cc_s "$s"; cc_mb=$(( mb / 1024 ))
    rm -f "$work/cc.ply"; sync
  fi
done

las_mb=$(( $(stat -c %s "$las") / 1000000 ))
ply_mb=$(( $(stat -c %s "$ply") / 1000000 ))
echo "georeferencing, ${points} points (paper-260m, $(nproc) cores), best of 3 interleaved runs"
printf '  %-34s %7.2f s  %6.2f M points/s  peak %5s MB\n' "TMLS point cloud (LAS ${las_mb} MB in)" \
  "$tm_s" "$(echo "$points / $tm_s / 1000000" | bc -l)" "$tm_mb"
if [ "$have_cc" = 1 ]; then
  printf '  %-34s %7.2f s  %6.2f M points/s  peak %5s MB\n' "CloudCompare -APPLY_TRANS (PLY ${ply_mb} MB)" \
    "$cc_s" "$(echo "$points / $cc_s / 1000000" | bc -l)" "$cc_mb"
fi
printf '  %-34s %7.2f s  %6.2f M points/s\n' "cp of scan.las (I/O floor)" "$cp_s" "$(echo "$points / $cp_s / 1000000" | bc -l)"
if [ "$have_cc" = 1 ]; then
  printf '  TMLS / CloudCompare speed: %.2fx\n' "$(echo "$cc_s / $tm_s" | bc -l)"
fi
printf '  TMLS time / cp time:       %.2fx\n' "$(echo "$tm_s / $cp_s" | bc -l)"

# The whole chain, when the CLI has it (the lead's pipeline).
if [ -x "$tmls" ] && "$tmls" process --help > /dev/null 2>&1; then
  rm -rf "$work/process"; sync; warm
  if out=$(/usr/bin/time -f "TIME %e %M" "$tmls" process "$data/survey" --out "$work/process" 2>&1); then
    s=$(echo "$out" | sed -n 's/^TIME \([0-9.]*\) \([0-9]*\)$/\1/p')
    mb=$(echo "$out" | sed -n 's/^TIME \([0-9.]*\) \([0-9]*\)$/\2/p')
    printf '  tmls process (whole chain): %.2f s, peak %s MB\n' "$s" "$(( mb / 1024 ))"
  else
    echo "  tmls process: failed (exit code $?); last lines:"; echo "$out" | tail -3
  fi
  rm -rf "$work/process"
else
  echo "  tmls process: not available in $tmls"
fi
rm -rf "$work"
