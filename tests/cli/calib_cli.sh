#!/usr/bin/env bash
# tmls calibrate: printed TOML, sigmas, residual tables, --apply, exit codes.
# Usage: bash calib_cli.sh TMLS_BINARY SOURCE_DIR BUILD_DIR
set -u
TMLS=$1
BUILD=${3:-/tmp}
WORK=$(mktemp -d "${TMPDIR:-/tmp}/tmls_calib_cli.XXXXXX")
trap 'rm -rf "$WORK"' EXIT
failures=0
fail() { echo "FAIL: $*"; failures=$((failures + 1)); }

# expect_exit CODE NAME -- command...
expect_exit() {
  local want=$1 name=$2; shift 3
  "$@" >"$WORK/out" 2>"$WORK/err"
  local got=$?
  [ "$got" = "$want" ] || { fail "$name: exit $got, expected $want"; cat "$WORK/err"; }
}

# toml_value FILE KEY INDEX: element INDEX (1-based) of the array KEY = [..] in FILE.
toml_value() {
  grep -E "^$2 = \[" "$1" | head -1 | sed -e 's/.*\[//' -e 's/\].*//' | awk -F',' -v i="$3" '{gsub(/ /, "", $i); print $i}'
}
# near A B TOL NAME
near() {
  awk -v a="$1" -v b="$2" -v t="$3" 'BEGIN { d = a - b; if (d < 0) d = -d; exit !(a != "" && d <= t) }' ||
    fail "$4: $1 is not within $3 of $2"
}

# 1. Simulated files (hidden option) and their truth.
expect_exit 0 simulate -- "$TMLS" calibrate --simulate-into "$WORK/cal" --seed 11
cp "$WORK/out" "$WORK/truth.toml"
for f in calibration_scanner.csv calibration_imu.csv calibration_inclinometer.csv; do
  [ -s "$WORK/cal/$f" ] || fail "simulate did not write $f"
done

# 2. Each kind: TOML lines first, sigma comment, residual table; values near the truth
#    (tolerances about 5 sigma of the default scene, docs/calibration.md).
expect_exit 0 scanner -- "$TMLS" calibrate scanner "$WORK/cal/calibration_scanner.csv"
cp "$WORK/out" "$WORK/scanner.out"
first=$(grep -v '^#' "$WORK/scanner.out" | head -1)
case "$first" in scanner_lever_arm_m\ =\ \[*) ;; *) fail "scanner: first TOML line is '$first'" ;; esac
grep -qE '^scanner_lever_arm_m = \[-?[0-9]+\.[0-9]{4}, -?[0-9]+\.[0-9]{4}, -?[0-9]+\.[0-9]{4}\]$' "$WORK/scanner.out" ||
  fail "scanner: lever arm line not in the SPEC 5 form"
grep -q '^#   sigma_m = \[' "$WORK/scanner.out" || fail "scanner: no sigma_m line"
grep -q '^#   sigma_deg = \[' "$WORK/scanner.out" || fail "scanner: no sigma_deg line"
grep -qE '^# W1 ' "$WORK/scanner.out" || fail "scanner: no residual row for W1"
grep -qE '^# T4 ' "$WORK/scanner.out" || fail "scanner: no residual row for T4"
for i in 1 2 3; do
  near "$(toml_value "$WORK/scanner.out" scanner_lever_arm_m $i)" "$(toml_value "$WORK/truth.toml" scanner_lever_arm_m $i)" 0.005 "lever arm $i"
  near "$(toml_value "$WORK/scanner.out" scanner_boresight_deg $i)" "$(toml_value "$WORK/truth.toml" scanner_boresight_deg $i)" 0.3 "boresight $i"
done
# Every non-comment line is a TOML key = value line.
if grep -v '^#' "$WORK/scanner.out" | grep -vqE '^[a-z_]+ = '; then fail "scanner: output is not TOML"; fi

expect_exit 0 imu -- "$TMLS" calibrate imu "$WORK/cal/calibration_imu.csv"
cp "$WORK/out" "$WORK/imu.out"
grep -q '^#   spread_deg = \[' "$WORK/imu.out" || fail "imu: no spread line"
grep -qE '^# S4 ' "$WORK/imu.out" || fail "imu: no row for setup S4"
for i in 1 2 3; do
  near "$(toml_value "$WORK/imu.out" imu_mounting_deg $i)" "$(toml_value "$WORK/truth.toml" imu_mounting_deg $i)" 0.25 "imu mounting $i"
done

expect_exit 0 inclinometer -- "$TMLS" calibrate inclinometer "$WORK/cal/calibration_inclinometer.csv"
cp "$WORK/out" "$WORK/incl.out"
for i in 1 2; do
  near "$(toml_value "$WORK/incl.out" inclinometer_zero_deg $i)" "$(toml_value "$WORK/truth.toml" inclinometer_zero_deg $i)" 0.01 "inclinometer zero $i"
done

# 3. Bad input: exit 2 with the file named.
expect_exit 2 "missing file" -- "$TMLS" calibrate scanner "$WORK/nothing.csv"
expect_exit 2 "unknown kind" -- "$TMLS" calibrate lidar "$WORK/cal/calibration_scanner.csv"
expect_exit 2 "no file" -- "$TMLS" calibrate scanner
{ echo "id,frame,x_m,y_m,z_m"; echo "P1,station,1,2,3"; echo "P1,theodolite,1,2,3"; } >"$WORK/badframe.csv"
expect_exit 2 "bad frame" -- "$TMLS" calibrate scanner "$WORK/badframe.csv"
grep -q "badframe.csv:3" "$WORK/err" || fail "bad frame: error does not name file and line: $(cat "$WORK/err")"
grep -vE '^(W1|W2|W3|W4),scanner' "$WORK/cal/calibration_scanner.csv" >"$WORK/few.csv"
expect_exit 2 "too few wall reflectors" -- "$TMLS" calibrate scanner "$WORK/few.csv"
grep -q "few.csv" "$WORK/err" || fail "too few: error does not name the file"
grep -q "wall reflectors" "$WORK/err" || fail "too few: error does not say which reflectors"
grep -v '^reverse' "$WORK/cal/calibration_inclinometer.csv" >"$WORK/oneface.csv"
expect_exit 2 "one face" -- "$TMLS" calibrate inclinometer "$WORK/oneface.csv"
{ echo "setup,a_east_m,a_north_m,a_height_m,b_east_m,b_north_m,b_height_m,c_east_m,c_north_m,c_height_m,heading_deg,pitch_deg,roll_deg"
  echo "S1,0,1,0,0,0,0,0.5,0.5,0,0,0,0"; } >"$WORK/right.csv"
expect_exit 2 "C on the right" -- "$TMLS" calibrate imu "$WORK/right.csv"
grep -q "right" "$WORK/err" || fail "C on the right: message $(cat "$WORK/err")"

# 4. Warnings: a single setup.
head -3 "$WORK/cal/calibration_imu.csv" >"$WORK/single.csv"
expect_exit 0 "single setup" -- "$TMLS" calibrate imu "$WORK/single.csv"
grep -q "single setup" "$WORK/err" || fail "single setup: no warning"

# 5. --apply: values into survey.toml, previous file kept.
mkdir -p "$WORK/survey"
cat >"$WORK/survey/survey.toml" <<'TOML'
[survey]
name = "calib-cli"

[files]
imu = "imu.csv"
odometer = "odometer.csv"
scan = ["scan.las"]
targets = "targets.csv"

[calibration]
imu_mounting_deg = [1.0, 1.0, 1.0]
TOML
cp "$WORK/survey/survey.toml" "$WORK/original.toml"
expect_exit 0 "apply imu" -- "$TMLS" calibrate imu "$WORK/cal/calibration_imu.csv" --apply "$WORK/survey"
backup=$(ls "$WORK/survey"/survey.toml.bak-* 2>/dev/null | head -1)
[ -n "$backup" ] || fail "apply: no backup"
[ -n "$backup" ] && { cmp -s "$backup" "$WORK/original.toml" || fail "apply: backup differs from the original"; }
for i in 1 2 3; do
  near "$(toml_value "$WORK/survey/survey.toml" imu_mounting_deg $i)" "$(toml_value "$WORK/imu.out" imu_mounting_deg $i)" 0.00011 "applied imu $i"
done
expect_exit 2 "apply to a missing survey" -- "$TMLS" calibrate imu "$WORK/cal/calibration_imu.csv" --apply "$WORK/nosurvey"

if [ "$failures" -gt 0 ]; then echo "$failures failure(s)"; exit 1; fi
echo "calib_cli: all passed"
