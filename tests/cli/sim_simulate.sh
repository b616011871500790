#!/usr/bin/env bash
# tmls simulate: a small survey from a scenario file, read back by tmls info;
# determinism by seed; bad input exits 2.
# Usage: bash sim_simulate.sh TMLS_BINARY SOURCE_DIR BUILD_DIR
set -u
TMLS=$1
SRC=$2
WORK=$(mktemp -d "${TMPDIR:-/tmp}/tmls_sim_cli.XXXXXX")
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

# A short survey: the example scenario, 60 m, light scan.
cat >"$WORK/small.toml" <<EOF
[scenario]
base = "paper-260m"
name = "cli-small"
[motion]
travel_length_m = 60.0
static_start_s = 20.0
static_end_s = 20.0
[[targets]]
id = "C1"
chainage_m = 10.0
side = "left"
[[targets]]
id = "K1"
chainage_m = 30.0
side = "right"
role = "check"
[[targets]]
id = "C2"
chainage_m = 50.0
side = "right"
EOF

expect_exit 0 simulate -- "$TMLS" simulate --config "$WORK/small.toml" --out "$WORK/a" --seed 5 \
  --profiles-per-s 5 --points-per-profile 500
for f in survey/survey.toml survey/imu.csv survey/odometer.csv survey/inclinometer.csv survey/scan.las \
  survey/targets.csv survey/target_observations.csv survey/reference.csv truth/trajectory.csv \
  truth/targets.csv truth/params.toml; do
  [ -s "$WORK/a/$f" ] || fail "simulate did not write $f"
done
grep -q "expected\|scan points" "$WORK/err" || grep -q "scan points" "$WORK/out" || fail "no size estimate printed"
grep -q "^seed = 5$" "$WORK/a/truth/params.toml" || fail "params.toml does not hold the seed"

expect_exit 0 info -- "$TMLS" info "$WORK/a/survey"
grep -q "control: C1 C2" "$WORK/out" || fail "tmls info does not list the control targets"
grep -q "static spans" "$WORK/out" || fail "tmls info shows no static spans"

# Same seed, same files; --no-scan still writes a readable (empty) scan.
expect_exit 0 again -- "$TMLS" simulate --config "$WORK/small.toml" --out "$WORK/b" --seed 5 \
  --profiles-per-s 5 --points-per-profile 500
cmp -s "$WORK/a/survey/imu.csv" "$WORK/b/survey/imu.csv" || fail "same seed gave another imu.csv"
cmp -s "$WORK/a/survey/scan.las" "$WORK/b/survey/scan.las" || fail "same seed gave another scan.las"
expect_exit 0 no-scan -- "$TMLS" simulate --config "$WORK/small.toml" --out "$WORK/c" --no-scan
expect_exit 0 info-no-scan -- "$TMLS" info "$WORK/c/survey"

# The documented example file is valid.
expect_exit 0 estimate -- "$TMLS" simulate --config "$SRC/scenarios/example.toml" --out "$WORK/e" --estimate
grep -q "scan points" "$WORK/out" || fail "--estimate printed no size"
[ ! -e "$WORK/e" ] || fail "--estimate wrote files"
expect_exit 0 realistic -- "$TMLS" simulate --config "$SRC/scenarios/realistic-trolley.toml" --out "$WORK/r" --estimate
expect_exit 0 heading-step -- "$TMLS" simulate --config "$SRC/scenarios/heading-step.toml" --out "$WORK/h" --estimate
printf '[trolley]\nmodel = "wobbly"\n' >"$WORK/trolley.toml"
expect_exit 2 trolley-model -- "$TMLS" simulate --config "$WORK/trolley.toml" --out "$WORK/x"
grep -q "trolley.model" "$WORK/err" || fail "the error does not name trolley.model: $(cat "$WORK/err")"

# Bad input: exit code 2 with the file, line and key.
expect_exit 2 unknown-scenario -- "$TMLS" simulate --scenario nowhere --out "$WORK/x"
printf '[motion]\nspeeed = 2\n' >"$WORK/bad.toml"
expect_exit 2 unknown-key -- "$TMLS" simulate --config "$WORK/bad.toml" --out "$WORK/x"
grep -q "bad.toml" "$WORK/err" && grep -q "speeed" "$WORK/err" || fail "the error does not name file and key: $(cat "$WORK/err")"
printf '[[alignment.horizontal]]\ntype = "arc"\nlength_m = 500\nradius_m = 150\n' >"$WORK/tight.toml"
expect_exit 2 metro-limit -- "$TMLS" simulate --config "$WORK/tight.toml" --out "$WORK/x"

[ "$failures" = 0 ] && echo "sim_simulate: all passed"
exit $((failures > 0))
