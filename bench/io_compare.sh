#!/usr/bin/env bash
# LAS write/read throughput (bench/io_bench) beside `cp` of the same file, the I/O
# floor, and CSV rows/s. Wall-clock rates, page cache warm.
#   bash bench/io_compare.sh [BUILD/bin/tmls]      (bench/run-all passes the tmls path)
set -euo pipefail
here=$(cd "$(dirname "$0")/.." && pwd)
bin=$(dirname "${1:-$here/build/bin/tmls}")
bench="$bin/io_bench"
[ -x "$bench" ] || { echo "io_compare: $bench is not built" >&2; exit 1; }
dir=$(mktemp -d "${TMPDIR:-/tmp}/tmls-io-compare.XXXXXX")
trap 'rm -rf "$dir"' EXIT
export TMLS_BENCH_DIR="$dir"

# Median of 3 repetitions of each benchmark.
"$bench" --benchmark_repetitions=3 --benchmark_report_aggregates_only=true --benchmark_color=false \
  >"$dir/bench.txt" 2>/dev/null
rate() {  # rate NAME -> items per second in millions
  awk -v name="$1_median" '$1 == name {
    for (i = 2; i <= NF; ++i) if ($i ~ /^items_per_second=/) {
      v = $i; sub(/^items_per_second=/, "", v); sub(/\/s$/, "", v)
      m = 1; if (v ~ /k$/) m = 1e-3; if (v ~ /G$/) m = 1e3; if (v ~ /M$/) m = 1
      sub(/[kMG]$/, "", v); printf "%.2f", v * m }
  }' "$dir/bench.txt"
}

# cp of the LAS file io_bench wrote (4 M points, format 6), best of 3.
las="$dir/scan.las"
points=4000000
size=$(stat -c %s "$las")
best_ns=0
for _ in 1 2 3; do
  rm -f "$dir/copy.las"
  t0=$(date +%s%N)
  cp "$las" "$dir/copy.las"
  t1=$(date +%s%N)
  ns=$((t1 - t0))
  if [ "$best_ns" -eq 0 ] || [ "$ns" -lt "$best_ns" ]; then best_ns=$ns; fi
done

echo "io throughput, wall clock, median of 3 ($((points / 1000000)) M points, $((size / 1000000)) MB LAS 1.4 format 6, page cache warm)"
printf '  CSV  CsvReader, 4 numeric columns  %8s M rows/s\n' "$(rate BM_CsvReaderRows/real_time)"
printf '  CSV  read_imu_csv (checks, radians) %7s M rows/s\n' "$(rate BM_ReadImuCsv/real_time)"
printf '  LAS  write                          %8s M points/s\n' "$(rate BM_LasWrite/chainage:0/real_time)"
printf '  LAS  write + chainage extra bytes   %8s M points/s\n' "$(rate BM_LasWrite/chainage:1/real_time)"
printf '  LAS  read                           %8s M points/s\n' "$(rate BM_LasRead/real_time)"
printf '  CSV  write_trajectory_csv (13 columns) %6s M rows/s\n' "$(rate BM_WriteTrajectoryCsv/real_time)"
awk -v p="$points" -v s="$size" -v ns="$best_ns" \
  'BEGIN { printf "  cp   of the same file (best of 3)   %8.2f M points/s (%.0f MB/s)\n", p / ns * 1e3, s / ns * 1e3 }'
