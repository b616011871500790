#!/usr/bin/env bash
# tmls process --trajectory-rate HZ: trajectory.csv holds every k-th IMU epoch (k = IMU
# rate / HZ, and the last), each row the same as at the full rate.
set -euo pipefail
tmls=$1
src=$2
build=$3
work="$build/test-cli/trajectory-rate-$$"
rm -rf "$work"
mkdir -p "$work"
trap 'rm -rf "$work"' EXIT
survey="$src/tests/data/samples/sample40/survey"

"$tmls" --quiet process "$survey" --out "$work/full" --no-cloud --no-html
"$tmls" --quiet process "$survey" --out "$work/10hz" --no-cloud --no-html --trajectory-rate 10
grep -v '^#' "$work/full/trajectory.csv" | tail -n +2 >"$work/full.rows"
grep -v '^#' "$work/10hz/trajectory.csv" | tail -n +2 >"$work/10hz.rows"
n=$(wc -l <"$work/full.rows")
m=$(wc -l <"$work/10hz.rows")
# sample40's IMU runs at 200 Hz: k = 20.
if [ "$m" -lt $((n / 20)) ] || [ "$m" -gt $((n / 20 + 2)) ]; then
  echo "--trajectory-rate 10: $m rows of $n at the IMU rate, expected about $((n / 20))"; exit 1
fi
if grep -Fvxq -f "$work/full.rows" "$work/10hz.rows"; then
  echo "--trajectory-rate 10: rows that are not those of the full rate:"; grep -Fvx -f "$work/full.rows" "$work/10hz.rows" | head -3; exit 1
fi
[ "$(tail -1 "$work/10hz.rows")" = "$(tail -1 "$work/full.rows")" ] || { echo "the last IMU epoch is missing"; exit 1; }
# Below 10 Hz the rows are too far apart to georeference the cloud from: refused.
set +e
"$tmls" --quiet process "$survey" --out "$work/2hz" --no-cloud --no-html --trajectory-rate 2 2>"$work/2hz.err"
rc=$?
set -e
[ "$rc" -eq 2 ] || { echo "--trajectory-rate 2: exit $rc, expected 2"; exit 1; }
grep -q "10 Hz or more" "$work/2hz.err" || { echo "--trajectory-rate 2: no clear message:"; cat "$work/2hz.err"; exit 1; }
[ ! -e "$work/2hz" ] || { echo "--trajectory-rate 2: an output folder was left"; exit 1; }
echo "trajectory rate ok"
