#!/usr/bin/env bash
# `tmls demo` end to end: simulate paper-260m with a light scan, process it,
# print the summary and the report path; the report is self-contained.
# Usage (from ctest): report_demo_Slow.sh TMLS SOURCE_DIR BINARY_DIR
set -euo pipefail
tmls=$1
out="$3/test-cli/report_demo"
rm -rf "$out"
mkdir -p "$out"
"$tmls" demo --out "$out/demo" --points-per-profile 800 > "$out/stdout.txt" 2> "$out/stderr.txt"
cat "$out/stdout.txt"
report="$out/demo/output/report.html"
grep -q "^report: .*report.html$" "$out/stdout.txt" || { echo "FAIL: no report path printed"; exit 1; }
grep -q "check targets: " "$out/stdout.txt" || { echo "FAIL: no check-target line"; exit 1; }
grep -q "M items/s" "$out/stdout.txt" || { echo "FAIL: no points/s"; exit 1; }
[ -s "$report" ] || { echo "FAIL: $report missing"; exit 1; }
[ -s "$out/demo/output/report.json" ] || { echo "FAIL: report.json missing"; exit 1; }
if grep -Eq "https?://" "$report"; then echo "FAIL: a URL in the report"; exit 1; fi
grep -q "<b>GOOD</b>\|<b>NOT GOOD</b>\|<b>NOT PROVEN</b>" "$report" || { echo "FAIL: no verdict"; exit 1; }
grep -q "as Table 5" "$report" || { echo "FAIL: no target table"; exit 1; }
echo "OK"
