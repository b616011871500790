#!/usr/bin/env bash
# Hostile input on copies of the sample survey: each case is refused with exit 2 and a
# message naming the file (and line) and why, before any output folder appears; the
# inputs are never changed. Output paths that cannot be written are exit 2 naming the
# path. Called by ctest as: bash hostile_input.sh TMLS_BINARY SOURCE_DIR BUILD_DIR
set -uo pipefail
tmls=$1
source_dir=$2
build_dir=$3
sample="$source_dir/tests/data/samples/sample40/survey"
work=$(mktemp -d "$build_dir/hostile_input.XXXXXX")
trap 'chmod -R u+w "$work" 2>/dev/null; rm -rf "$work"' EXIT
failures=0
fail() { echo "FAIL: $*" >&2; failures=$((failures + 1)); }

# A fresh copy of the survey in $work/NAME (the 20 MB scan linked, not copied).
fresh() {
  local dir="$work/$1"
  rm -rf "$dir"
  mkdir -p "$dir"
  for f in "$sample"/*; do
    case "$(basename "$f")" in
      *.las) ln -s "$(readlink -f "$f")" "$dir/$(basename "$f")" ;;
      *) cp "$f" "$dir/" ;;
    esac
  done
  chmod -R u+w "$dir"
  echo "$dir"
}

# expect_refusal NAME REGEX -- COMMAND...: exit 2, stderr matches REGEX, no output folder.
expect_refusal() {
  local name=$1 regex=$2
  shift 3
  local err rc
  if [ -n "${TMLS_HOSTILE_TABLE:-}" ]; then
    err=$( (ulimit -v 4000000; timeout 30 "$@") 2>&1 >/dev/null)  # bounded: another binary may hang
  else
    err=$("$@" 2>&1 >/dev/null)
  fi
  rc=$?
  if [ -n "${TMLS_HOSTILE_TABLE:-}" ]; then  # a table of what happens, for another binary
    printf '%s\t%s\t%s\t%s\n' "$name" "$rc" "$([ -e "$work/out" ] && echo "output written" || echo "-")" \
      "$(grep -m1 -E 'error|warning' <<<"$err" | head -c 200)"
    rm -rf "$work/out"
    return
  fi
  if [ "$rc" -ne 2 ]; then
    fail "$name: exit $rc, expected 2 ($err)"
  elif ! grep -qE -- "$regex" <<<"$err"; then
    fail "$name: message does not match /$regex/: $err"
  else
    echo "ok: $name: $(grep -m1 -E -- "$regex" <<<"$err" | head -c 300)"
  fi
  if [ -e "$work/out" ]; then
    fail "$name: an output folder was written"
    rm -rf "$work/out"
  fi
}

# set_key FILE KEY VALUE: replaces `KEY = ...` in a survey.toml.
set_key() { sed -i "s|^$2 = .*|$2 = $3|" "$1"; }

# Numbers that size the work.
s=$(fresh chainage); set_key "$s/survey.toml" start_chainage_m 1e20
expect_refusal "start chainage 1e20" "survey.toml:[0-9]+: key 'survey.start_chainage_m': 1e\+20 is out of range" -- \
  "$tmls" process "$s" --out "$work/out"
s=$(fresh tile)
expect_refusal "tile length 1e-9" "tile length 1e-09 m is out of range" -- "$tmls" process "$s" --out "$work/out" --tile-length 1e-9

# Inputs that never end.
s=$(fresh devzero); set_key "$s/survey.toml" imu '"/dev/zero"'
expect_refusal "imu = /dev/zero (process)" "/dev/zero: is not a regular file" -- "$tmls" process "$s" --out "$work/out"
expect_refusal "imu = /dev/zero (info)" "/dev/zero: is not a regular file" -- "$tmls" info "$s"
s=$(fresh fifo); mkfifo "$s/fifo.csv"; set_key "$s/survey.toml" odometer '"fifo.csv"'
expect_refusal "odometer = a FIFO" "fifo.csv: is not a regular file" -- "$tmls" process "$s" --out "$work/out"

# The output folder may not be (inside) the survey.
s=$(fresh self)
sum_before=$(cat "$s"/*.csv "$s/survey.toml" | md5sum)
expect_refusal "--out = survey folder" "the output folder is the survey folder" -- "$tmls" process "$s" --out "$s"
expect_refusal "--out inside the survey" "the output folder is inside the survey folder" -- \
  "$tmls" process "$s" --out "$s/out"
[ "$(cat "$s"/*.csv "$s/survey.toml" | md5sum)" = "$sum_before" ] || fail "--out = survey: an input changed"
[ -e "$s/out" ] && fail "--out inside the survey: a folder was created"
mkdir -p "$work/holder"
s2=$(fresh holder/survey)
expect_refusal "--out holds the survey" "the output folder holds the input" -- "$tmls" process "$s2" --out "$work/holder"

# Odometer: millimetres, a jump, negated.
s=$(fresh odo_mm); awk -F, 'NR==1{print;next}{printf "%s,%.3f\n",$1,$2*1000}' "$sample/odometer.csv" >"$s/odometer.csv"
expect_refusal "odometer in mm" "odometer.csv:[0-9]+: column 'distance_m': .*faster than a trolley" -- \
  "$tmls" process "$s" --out "$work/out"
s=$(fresh odo_jump); awk -F, 'NR==1{print;next}{d=$2; if (NR>=3000) d+=1.0; printf "%s,%.5f\n",$1,d}' \
  "$sample/odometer.csv" >"$s/odometer.csv"
expect_refusal "odometer 1 m jump" "odometer.csv:30[0-9][0-9]: column 'distance_m': the distance changes by 1" -- \
  "$tmls" process "$s" --out "$work/out"
s=$(fresh odo_neg); awk -F, 'NR==1{print;next}{printf "%s,%.5f\n",$1,-$2}' "$sample/odometer.csv" >"$s/odometer.csv"
expect_refusal "odometer negated" "odometer.csv: column 'distance_m': the distance falls by .* negated" -- \
  "$tmls" process "$s" --out "$work/out"

# Angles out of range.
s=$(fresh heading); awk -F, 'BEGIN{OFS=","} NR==50{$2="1e308"} {print}' "$sample/imu.csv" >"$s/imu.csv"
expect_refusal "heading 1e308" "imu.csv:50: column 'heading_deg': 1e\+308 deg is outside \[-360, 360\]" -- \
  "$tmls" process "$s" --out "$work/out"
s=$(fresh roll); awk -F, 'BEGIN{OFS=","} NR==70{$4="400"} {print}' "$sample/imu.csv" >"$s/imu.csv"
expect_refusal "roll 400" "imu.csv:70: column 'roll_deg': 400 deg is outside" -- "$tmls" process "$s" --out "$work/out"
s=$(fresh incl); awk -F, 'BEGIN{OFS=","} NR==20{$2="95"} {print}' "$sample/inclinometer.csv" >"$s/inclinometer.csv"
expect_refusal "inclinometer roll 95" "inclinometer.csv:20: column 'roll_deg'" -- "$tmls" process "$s" --out "$work/out"

# Calibration values out of a plausible range; a missing [calibration].
s=$(fresh lever); set_key "$s/survey.toml" scanner_lever_arm_m "[0.05, -0.02, 1e6]"
expect_refusal "lever arm 1e6 m" "key 'calibration.scanner_lever_arm_m': z (1e\+06|1000000) m is out of the plausible range" -- \
  "$tmls" process "$s" --out "$work/out"
s=$(fresh mount); set_key "$s/survey.toml" imu_mounting_deg "[0.12, 95, 0.35]"
expect_refusal "mounting pitch 95" "'calibration.imu_mounting_deg': pitch 95 deg" -- "$tmls" process "$s" --out "$work/out"
s=$(fresh zero); set_key "$s/survey.toml" inclinometer_zero_deg "[1e308, 0]"
expect_refusal "inclinometer zero 1e308" "'calibration.inclinometer_zero_deg': roll" -- "$tmls" process "$s" --out "$work/out"
s=$(fresh nocal); sed -i '/^\[calibration\]/,/^$/d' "$s/survey.toml"
expect_refusal "no [calibration]" "survey.toml: section \[calibration\] is missing" -- "$tmls" process "$s" --out "$work/out"

# Scans: no GPS time, listed twice, overlapping.
small="$source_dir/fuzz/corpus/las/sample40_8points.las"
s=$(fresh format0); rm "$s/scan.las"; cp "$small" "$s/scan.las"; chmod u+w "$s/scan.las"
printf '\x00' | dd of="$s/scan.las" bs=1 seek=104 conv=notrunc status=none
expect_refusal "scan of format 0" "scan.las: point data record format 0 holds no GPS time" -- \
  "$tmls" process "$s" --out "$work/out"
s=$(fresh twice); set_key "$s/survey.toml" scan '["scan.las", "./scan.las"]'
expect_refusal "scan listed twice" "'files.scan': './scan.las' is listed twice" -- "$tmls" process "$s" --out "$work/out"
s=$(fresh overlap); cp "$small" "$s/a.las"; cp "$small" "$s/b.las"; set_key "$s/survey.toml" scan '["a.las", "b.las"]'
expect_refusal "two scans overlapping" "b.las|a.las: its times .* overlap those of" -- "$tmls" process "$s" --out "$work/out"
s=$(fresh offset); set_key "$s/survey.toml" scanner_time_offset_s 1000.0
expect_refusal "scan time offset 1000 s" "scan.las: its points span .* outside the trajectory" -- \
  "$tmls" process "$s" --out "$work/out"

# Time columns in ms or ns, or not rising.
s=$(fresh ms)
for f in imu odometer inclinometer reference; do
  awk -F, 'BEGIN{OFS=","} NR==1{print;next}{$1=sprintf("%.3f",$1*1000); print}' "$sample/$f.csv" >"$s/$f.csv"
done
expect_refusal "times in ms" "imu.csv: column 'time_s': the times rise by 5 per sample .*milliseconds" -- \
  "$tmls" process "$s" --out "$work/out"
s=$(fresh ns)
for f in imu odometer inclinometer reference; do
  awk -F, 'BEGIN{OFS=","} NR==1{print;next}{$1=sprintf("%.0f",$1*1e9); print}' "$sample/$f.csv" >"$s/$f.csv"
done
expect_refusal "times in ns" "imu.csv: column 'time_s': the times span .* days" -- "$tmls" process "$s" --out "$work/out"
s=$(fresh odo_ms)
awk -F, 'BEGIN{OFS=","} NR==1{print;next}{$1=sprintf("%.1f",$1*1000); print}' "$sample/odometer.csv" >"$s/odometer.csv"
expect_refusal "odometer alone in ms" "odometer.csv: column 'time_s': its times .* hardly overlap" -- \
  "$tmls" process "$s" --out "$work/out"
s=$(fresh notrising); awk 'NR==41{held=$0; next} NR==42{print; print held; next} {print}' "$sample/odometer.csv" >"$s/odometer.csv"
expect_refusal "times not rising" "odometer.csv:42: column 'time_s': time .* is not after" -- \
  "$tmls" process "$s" --out "$work/out"

# Text that is not UTF-8; a file separated by ';'.
s=$(fresh utf8); sed -i 's/^C02,/C\xff2,/' "$s/targets.csv"
expect_refusal "id not UTF-8" "targets.csv:3: column 'id': 'C\\\\xFF2' is not UTF-8" -- "$tmls" process "$s" --out "$work/out"
s=$(fresh semicolon); tr ',' ';' <"$sample/odometer.csv" >"$s/odometer.csv"
expect_refusal "';' separated" "this file seems to use ';' between fields" -- "$tmls" process "$s" --out "$work/out"

# Fewer than 2 usable controls.
s=$(fresh controls); sed -i -E 's/^(C0[23],.*),control$/\1,check/' "$s/targets.csv"
expect_refusal "one control" "targets.csv: 1 usable control target\(s\), at least 2 .* --unreferenced" -- \
  "$tmls" process "$s" --out "$work/out" --no-cloud --no-html
s=$(fresh nocontrols); sed -i -E 's/,control$/,check/' "$s/targets.csv"
expect_refusal "no control" "0 usable control target.*lists no target with role 'control'" -- \
  "$tmls" process "$s" --out "$work/out" --no-cloud --no-html

# Two controls that disagree beyond their bound: a 5 cm height typo in C03 (C02 is not
# seen in the sample's scan, so C01 and C03 are the only controls). Neither can be
# singled out, so neither is used, and the run is refused rather than tilted onto the typo.
s=$(fresh pair); awk -F, 'BEGIN{OFS=","} $1=="C03"{$4=sprintf("%.4f",$4+0.05)}1' "$sample/targets.csv" >"$s/targets.csv"
expect_refusal "two controls that disagree" \
  "0 usable control target.*C01 rejected: disagrees with control C03: .*chi-square [0-9.]+ > [0-9.]+; with two controls neither can be singled out.*C03 rejected: disagrees with control C01" -- \
  "$tmls" process "$s" --out "$work/out" --no-cloud --no-html
"$tmls" process "$s" --out "$work/unref" --no-cloud --no-html --unreferenced --quiet 2>/dev/null ||
  fail "two controls that disagree, --unreferenced: exit $?"
if grep -qE '^C0[13],control,used' "$work/unref/targets.csv" 2>/dev/null; then
  fail "two controls that disagree: listed as used in targets.csv"
fi
rm -rf "$work/unref"

# Output paths that cannot be written: exit 2 naming the path and the reason.
s=$(fresh outputs)
touch "$work/afile"
expect_refusal "--out is a file" "cannot write /.*/afile: a file is in the way" -- "$tmls" process "$s" --out "$work/afile"
expect_refusal "--out under /dev/null" "cannot write /dev/null: .*Not a directory" -- "$tmls" process "$s" --out /dev/null/out
mkdir -p "$work/keep" && echo precious >"$work/keep/notes.txt"
expect_refusal "--out a folder of other files" "keep: the folder is not empty and holds no earlier output" -- \
  "$tmls" process "$s" --out "$work/keep"
[ "$(cat "$work/keep/notes.txt")" = precious ] || fail "a foreign folder was changed"

# A full disk: a 12 MB file system (tmpfs in a private mount namespace) holds a first run
# without cloud; a second run with the cloud fills it. The second is exit 2 naming the
# tile in the output folder (not the staging folder) and the reason, and the first run's
# output is left exactly as it was, with no staging folder beside it.
if unshare --mount true 2>/dev/null; then ns=(unshare --mount)
elif unshare --user --map-root-user --mount true 2>/dev/null; then ns=(unshare --user --map-root-user --mount)
else ns=(); fi
if [ ${#ns[@]} -gt 0 ]; then
  mkdir -p "$work/small"
  disk_log=$("${ns[@]}" bash -c '
    set -u
    mount -t tmpfs -o size=12m tmpfs "$2" || { echo "mount failed"; exit 3; }
    "$1" process "$3" --out "$2/out" --no-cloud --no-html --quiet || { echo "first run: exit $?"; exit 3; }
    before=$(cd "$2/out" && find . -type f | sort | xargs md5sum)
    err=$("$1" process "$3" --out "$2/out" --no-html --quiet 2>&1 >/dev/null); rc=$?
    echo "rc=$rc"
    echo "err=$err"
    [ "$(cd "$2/out" && find . -type f | sort | xargs md5sum)" = "$before" ] && echo "unchanged" || echo "changed"
    ls -A "$2"
  ' _ "$tmls" "$work/small" "$s" 2>&1)
  grep -q '^rc=2$' <<<"$disk_log" || fail "full disk: not exit 2: $disk_log"
  grep -qE "^err=error: cannot write (.*/)?$work/small/out/cloud/.*: No space left on device; (.*/)?$work/small/out is left as it was" \
    <<<"$disk_log" || fail "full disk: message: $disk_log"
  grep -q '^unchanged$' <<<"$disk_log" || fail "full disk: the earlier output was changed: $disk_log"
  grep -q 'staging' <<<"$disk_log" && fail "full disk: a staging folder was left: $disk_log"
  grep -q '^rc=2$' <<<"$disk_log" && echo "ok: full disk: $(grep '^err=' <<<"$disk_log" | head -c 300)"
else
  echo "SKIP: full disk: no private mount namespace on this machine (unshare --mount refused)"
fi

# calibrate --apply never writes a value the reader refuses.
s=$(fresh apply)
printf 'face,roll_deg,pitch_deg\nforward,0.1,0.2\nforward,1e308,0.2\nreverse,-0.1,-0.2\nreverse,-0.1,-0.2\n' >"$work/incl.csv"
toml_before=$(md5sum <"$s/survey.toml")
expect_refusal "calibrate reading 1e308" "incl.csv:3: column 'roll_deg': 1e\+308 deg is outside \[-90, 90\]" -- \
  "$tmls" calibrate inclinometer "$work/incl.csv" --apply "$s"
printf 'face,roll_deg,pitch_deg\nforward,40,0.2\nforward,40,0.2\nreverse,-10,-0.2\nreverse,-10,-0.2\n' >"$work/incl.csv"
expect_refusal "calibrate zero 15 deg" "survey.toml: not changed: the calibration determined is not plausible" -- \
  "$tmls" calibrate inclinometer "$work/incl.csv" --apply "$s"
[ "$(md5sum <"$s/survey.toml")" = "$toml_before" ] || fail "calibrate --apply changed survey.toml"
ls "$s"/survey.toml.bak-* "$s"/.survey.toml.* >/dev/null 2>&1 && fail "calibrate --apply left a backup or candidate"

# Messages: unknown command, symlink loop, path too long, evaluate --step 0.
expect_refusal "unknown command" "unknown command 'proces'; the commands are info, simulate, process" -- "$tmls" proces "$s"
s=$(fresh loop); ln -s loop2.csv "$s/loop1.csv"; ln -s loop1.csv "$s/loop2.csv"; set_key "$s/survey.toml" imu '"loop1.csv"'
expect_refusal "symlink loop" "loop1.csv: symbolic link loop" -- "$tmls" process "$s" --out "$work/out"
s=$(fresh long); set_key "$s/survey.toml" imu "\"$(printf 'a%.0s' {1..300}).csv\""
expect_refusal "path too long" "path too long" -- "$tmls" process "$s" --out "$work/out"
expect_refusal "evaluate --step 0" "--step: 0 is not a positive number of metres" -- "$tmls" evaluate "$work" --reference "$sample/reference.csv" --step 0

if [ "$failures" -gt 0 ]; then echo "$failures failure(s)"; exit 1; fi
echo "hostile_input: all passed"
