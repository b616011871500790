#!/usr/bin/env bash
# The output folder holds exactly one run's complete output, old or new: reruns with
# other options leave nothing of the earlier run, a failing run leaves the folder as
# it was, and `kill -9` at random moments over 20 runs never leaves a mixed or partial
# folder (nor staging folders after the next run). Also --unreferenced.
# Called by ctest as: bash hostile_output_Slow.sh TMLS_BINARY SOURCE_DIR BUILD_DIR
set -uo pipefail
tmls=$1
source_dir=$2
build_dir=$3
sample="$source_dir/tests/data/samples/sample40/survey"
work=$(mktemp -d "$build_dir/hostile_output.XXXXXX")
trap 'rm -rf "$work"' EXIT
failures=0
fail() { echo "FAIL: $*" >&2; failures=$((failures + 1)); }
out="$work/out"
runs=${TMLS_KILL_RUNS:-20}

# What a folder holds: relative file names with the checksum of the deterministic ones
# (report.json and report.html carry stage times).
listing() {
  (cd "$1" && find . -type f | LC_ALL=C sort | while read -r f; do
    case "$f" in
      ./report.json | ./report.html) echo "$f" ;;
      *) echo "$f $(md5sum <"$f" | cut -c1-32)" ;;
    esac
  done)
}
points_out() { grep -o '"out": *[0-9]*' "$1/report.json" | head -1 | grep -o '[0-9]*$'; }

start=$(date +%s.%N)
"$tmls" -q process "$sample" --out "$out" || fail "first run exited $?"
duration=$(echo "$(date +%s.%N) - $start" | bc)
echo "one run: $duration s"
listing "$out" >"$work/full.list"
points=$(points_out "$out")

# Rerun with other tiles: no tile of the earlier run is left, the points are not doubled.
"$tmls" -q process "$sample" --out "$out" --tile-length 10 || fail "run with 10 m tiles exited $?"
tiles10=$(ls "$out/cloud" | wc -l)
"$tmls" -q process "$sample" --out "$out" || fail "rerun exited $?"
tiles50=$(ls "$out/cloud" | wc -l)
[ "$tiles50" -lt "$tiles10" ] || fail "rerun with 50 m tiles: $tiles50 tiles, the 10 m run had $tiles10"
sum=0
for f in "$out"/cloud/*.las; do
  n=$(od -An -t u8 -j 247 -N 8 "$f" | tr -d ' ')
  sum=$((sum + n))
done
[ "$sum" = "$points" ] || fail "rerun: the tiles hold $sum points, one run writes $points"
echo "rerun: $tiles10 tiles of 10 m, then $tiles50 of 50 m holding $sum points (one run: $points)"
# --no-cloud --no-html: no cloud and no report.html of the earlier run remain.
"$tmls" -q process "$sample" --out "$out" --no-cloud --no-html || fail "rerun --no-cloud exited $?"
[ -e "$out/cloud" ] && fail "rerun --no-cloud: the earlier cloud is still there"
[ -e "$out/report.html" ] && fail "rerun --no-html: the earlier report.html is still there"

# A run that fails half-way (here: before writing) leaves the output as it was.
"$tmls" -q process "$sample" --out "$out" || fail "run exited $?"
listing "$out" >"$work/before_fail.list"
mkdir -p "$work/broken"
cp "$sample"/* "$work/broken/" 2>/dev/null
chmod -R u+w "$work/broken"
sed -i -E 's/,control$/,check/' "$work/broken/targets.csv"
"$tmls" -q process "$work/broken" --out "$out" 2>/dev/null
[ $? -eq 2 ] || fail "the failing run did not exit 2"
listing "$out" >"$work/after_fail.list"
cmp -s "$work/before_fail.list" "$work/after_fail.list" || fail "a failing run changed the output folder"

# kill -9 at random moments: the folder is always the previous complete output or a
# new complete one (same input, so the same files and checksums).
RANDOM=11
for k in $(seq 1 "$runs"); do
  delay=$(echo "scale=3; $duration * $((RANDOM % 1000)) / 1000" | bc)
  "$tmls" -q process "$sample" --out "$out" >/dev/null 2>&1 &
  pid=$!
  sleep "$delay"
  kill -9 "$pid" 2>/dev/null
  wait "$pid" 2>/dev/null
  listing "$out" >"$work/now.list"
  if ! cmp -s "$work/full.list" "$work/now.list"; then
    fail "kill -9 after $delay s (run $k): the output folder is not one complete run"
    diff "$work/full.list" "$work/now.list" | head -5 >&2
  fi
done
echo "kill -9: $runs runs checked"
"$tmls" -q process "$sample" --out "$out" || fail "run after the kills exited $?"
left=$(ls -A "$work" | grep -c '^\.out\.' || true)
[ "$left" -eq 0 ] || fail "$left staging folder(s) left beside the output after a complete run"
[ -n "$(find "$out" -name '.*tmp*')" ] && fail "temporary files left in the output"

# --unreferenced: accepted with a warning in report.json, refused without.
mkdir -p "$work/nocontrol"
cp "$sample"/* "$work/nocontrol/" 2>/dev/null
chmod -R u+w "$work/nocontrol"
sed -i -E 's/,control$/,check/' "$work/nocontrol/targets.csv"
"$tmls" -q process "$work/nocontrol" --out "$work/unref" --no-cloud --no-html 2>/dev/null
[ $? -eq 2 ] || fail "no control: not refused"
"$tmls" -q process "$work/nocontrol" --out "$work/unref" --no-cloud --no-html --unreferenced ||
  fail "--unreferenced exited $?"
grep -q "unreferenced output" "$work/unref/report.json" || fail "--unreferenced: no warning in report.json"

if [ "$failures" -gt 0 ]; then echo "$failures failure(s)"; exit 1; fi
echo "hostile_output: all passed"
