#!/usr/bin/env bash
# tmls info on the sample survey of tests/data (exit 0, expected lines) and on broken
# copies of it (exit 2, the message names the file, line and column).
# Called by ctest as: bash io_info.sh TMLS_BINARY SOURCE_DIR BUILD_DIR
set -euo pipefail
tmls=$1
source_dir=$2
build_dir=$3
survey="$source_dir/tests/data/samples/sample40/survey"
work=$(mktemp -d "$build_dir/io_info.XXXXXX")
trap 'rm -rf "$work"' EXIT
fail() { echo "FAIL: $*" >&2; exit 1; }

out=$("$tmls" info "$survey") || fail "tmls info exited $? on the sample survey"
expect() { grep -qE -- "$1" <<<"$out" || { echo "$out" >&2; fail "missing line: $1"; }; }
expect '^survey sample40'
expect '^  imu +13225 samples +200\.0 Hz'
expect '^  odometer +6613 samples +100\.0 Hz'
expect '^  inclinometer +3307 samples +50\.0 Hz'
expect '^static spans \(odometer within 2 mm for 3 s or more\): 2$'
expect '^targets: 3 control, 2 check'
expect '^    points 685404  profiles 964 '
expect 'covered by the imu and odometer'
"$tmls" info "$survey/survey.toml" >/dev/null || fail "the toml path is not accepted"

# A broken copy: a non-numeric value in imu.csv.
cp -r "$survey" "$work/broken"
chmod -R u+w "$work/broken"
sed -i '101s/^\([^,]*\),[^,]*,/\1,abc,/' "$work/broken/imu.csv"
set +e
err=$("$tmls" info "$work/broken" 2>&1 >/dev/null)
rc=$?
set -e
[ "$rc" -eq 2 ] || fail "exit code $rc on a broken imu.csv, expected 2 ($err)"
grep -q "imu.csv:101: column 'heading_deg': 'abc' is not a number" <<<"$err" || fail "message: $err"

# A truncated scan.
cp "$survey/scan.las" "$work/broken/scan.las"
chmod u+w "$work/broken/scan.las"
cp "$survey/imu.csv" "$work/broken/imu.csv"
truncate -s -1000 "$work/broken/scan.las"
set +e
err=$("$tmls" info "$work/broken" 2>&1 >/dev/null)
rc=$?
set -e
[ "$rc" -eq 2 ] || fail "exit code $rc on a truncated scan.las, expected 2 ($err)"
grep -q "scan.las: truncated point data" <<<"$err" || fail "message: $err"

# A damaged LAZ scan: LAStools' format 1 file of tests/data/laz-perf with 8000 bytes
# of its one chunk overwritten, then cut short by 3000 bytes.
sed -i 's/^scan = \["scan.las"\]$/scan = ["scan.laz"]/' "$work/broken/survey.toml"
cp "$source_dir/tests/data/laz-perf/1815.laz" "$work/broken/scan.laz"
chmod u+w "$work/broken/scan.laz"
head -c 8000 /dev/zero | tr '\0' '\377' | dd of="$work/broken/scan.laz" bs=1 seek=4000 conv=notrunc status=none
set +e
err=$("$tmls" info "$work/broken" 2>&1 >/dev/null)
rc=$?
set -e
[ "$rc" -eq 2 ] || fail "exit code $rc on a damaged scan.laz, expected 2 ($err)"
grep -q "scan.laz: LAZ chunk 1 of 1 (points 1 to 1247) is damaged" <<<"$err" || fail "message: $err"
truncate -s -3000 "$work/broken/scan.laz"
set +e
err=$("$tmls" info "$work/broken" 2>&1 >/dev/null)
rc=$?
set -e
[ "$rc" -eq 2 ] || fail "exit code $rc on a truncated scan.laz, expected 2 ($err)"
grep -q "scan.laz: broken LAZ chunk table" <<<"$err" || fail "message: $err"

# A missing survey.
set +e
err=$("$tmls" info "$work/none" 2>&1 >/dev/null)
rc=$?
set -e
[ "$rc" -eq 2 ] || fail "exit code $rc on a missing survey, expected 2"
grep -q "none" <<<"$err" || fail "message: $err"
echo "io_info: ok"
