#!/usr/bin/env bash
# tmls sections and tmls compare from the command line: a small simulated survey with a
# squatted ring range, processed, sectioned with a design and an envelope; bad design,
# alignment and envelope files and chainages outside the survey exit 2 naming file and line.
# Usage: bash analysis_sections.sh TMLS_BINARY SOURCE_DIR BUILD_DIR
set -u
TMLS=$1
WORK=$(mktemp -d "${TMPDIR:-/tmp}/tmls_sections_cli.XXXXXX")
trap 'rm -rf "$WORK"' EXIT
failures=0
fail() { echo "FAIL: $*"; failures=$((failures + 1)); }

# expect_exit CODE NAME -- command...
expect_exit() {
  local want=$1 name=$2; shift 3
  "$@" >"$WORK/out.txt" 2>"$WORK/err.txt"
  local got=$?
  [ "$got" = "$want" ] || { fail "$name: exit $got, expected $want"; cat "$WORK/err.txt"; }
}
expect_err() {  # NAME TEXT: stderr of the last command contains TEXT
  grep -qF -- "$2" "$WORK/err.txt" || { fail "$1: stderr lacks '$2'"; cat "$WORK/err.txt"; }
}

cat >"$WORK/small.toml" <<'SCENARIO'
[scenario]
base = "paper-260m"
name = "cli-sections"
[motion]
travel_length_m = 30.0
static_start_s = 6.0
static_end_s = 6.0
[tunnel]
[[tunnel.deformations]]
from_chainage_m = 10.0
to_chainage_m = 14.0
amplitude_m = 0.005
axis_angle_deg = 0.0
[[targets]]
id = "C1"
chainage_m = 2.0
side = "left"
[[targets]]
id = "C2"
chainage_m = 15.0
side = "right"
[[targets]]
id = "C3"
chainage_m = 28.0
side = "left"
SCENARIO
expect_exit 0 simulate -- "$TMLS" -q simulate --config "$WORK/small.toml" --out "$WORK/sim" --seed 3 \
  --profiles-per-s 10 --points-per-profile 1500
expect_exit 0 process -- "$TMLS" -q process "$WORK/sim/survey" --out "$WORK/out"

printf '[design]\nradius_m = 2.7\naxis_height_m = 1.75\n' >"$WORK/design.toml"
printf 'across_m,above_rail_m\n-1.6,0.2\n1.6,0.2\n1.6,3.3\n-1.6,3.3\n' >"$WORK/envelope.csv"
expect_exit 0 sections -- "$TMLS" sections "$WORK/out" --every 2 --design "$WORK/design.toml" --envelope "$WORK/envelope.csv"
for f in sections.csv section_status.csv sections.dxf sections.json design.csv deviation_map.csv clearance.csv \
  clearance_violations.csv envelope.csv points/K0+012.000.csv; do
  [ -s "$WORK/out/sections/$f" ] || fail "sections did not write $f"
done
head -1 "$WORK/out/sections/sections.csv" | grep -qx "chainage_m,points,centre_across_m,centre_up_m,radius_m,horizontal_diameter_m,vertical_diameter_m,semi_major_m,semi_minor_m,major_axis_deg,ovality,rms_m,max_residual_m" \
  || fail "sections.csv header"
# The squatted ring: horizontal diameter 5.410 m at K0+012 (within 2 mm on this light scan).
awk -F, '$1=="12.000" { d=$6-5.410; if (d<0) d=-d; ok=(d<0.002) } END { exit !ok }' "$WORK/out/sections/sections.csv" \
  || fail "horizontal diameter at K0+012: $(grep '^12.000' "$WORK/out/sections/sections.csv")"
grep -q "Tunnel sections" "$WORK/out/report.html" || fail "report.html has no sections"
grep -q "LWPOLYLINE" "$WORK/out/sections/sections.dxf" || fail "sections.dxf has no polylines"
# Same input => same files.
cp "$WORK/out/sections/sections.csv" "$WORK/first.csv"
expect_exit 0 sections-again -- "$TMLS" -q sections "$WORK/out" --every 2 --design "$WORK/design.toml" --envelope "$WORK/envelope.csv" --no-report
cmp -s "$WORK/first.csv" "$WORK/out/sections/sections.csv" || fail "sections.csv differs between two runs"
if ls -a "$WORK/out" | grep -q "tmp-\|old-"; then fail "a staging folder is left in OUT"; fi

# Outside the survey.
expect_exit 2 outside -- "$TMLS" sections "$WORK/out" --at 5,K0+400
expect_err outside "K0+400.000 is outside the survey"
expect_exit 2 bad-at -- "$TMLS" sections "$WORK/out" --at 5,abc
expect_err bad-at "expected a chainage"
# Bad design, alignment and envelope files: file, line, what was expected.
printf '[design]\nradius_m = 2.7\naxis_height_m = "high"\n' >"$WORK/bad_design.toml"
expect_exit 2 bad-design -- "$TMLS" sections "$WORK/out" --design "$WORK/bad_design.toml"
expect_err bad-design "bad_design.toml:3"
expect_err bad-design "expected a number"
printf '[design]\nradius_m = 2.7\naxis_height_m = 1.75\nalignment = "a.xml"\n' >"$WORK/design_xml.toml"
printf '<LandXML><Alignments><Alignment name="A"><CoordGeom>\n<Line><Start>0 0</Start></Line>\n</CoordGeom></Alignment></Alignments></LandXML>\n' >"$WORK/a.xml"
expect_exit 2 bad-alignment -- "$TMLS" sections "$WORK/out" --design "$WORK/design_xml.toml"
expect_err bad-alignment "a.xml:2"
expect_err bad-alignment "expected a <End> point"
printf 'across_m,above_rail_m\n-1,0.2\n1,0.2\nx,3\n' >"$WORK/bad_envelope.csv"
expect_exit 2 bad-envelope -- "$TMLS" sections "$WORK/out" --envelope "$WORK/bad_envelope.csv"
expect_err bad-envelope "bad_envelope.csv:4"

# Compare the survey with itself: no change.
expect_exit 0 compare -- "$TMLS" compare "$WORK/out" "$WORK/out" --out "$WORK/cmp"
{ [ -s "$WORK/cmp/compare.csv" ] && [ -s "$WORK/cmp/compare.html" ] && [ -s "$WORK/cmp/compare_map.csv" ]; } || fail "compare files"
awk -F, '!/^#/ && $2=="ok" { d=$5; if (d<0) d=-d; if (d>1e-9) bad=1 } END { exit bad }' "$WORK/cmp/compare.csv" || fail "self-compare is not zero"
expect_exit 2 compare-missing -- "$TMLS" compare "$WORK/out" "$WORK/sim"
expect_err compare-missing 'run `tmls sections`'

[ "$failures" = 0 ] && echo "analysis_sections: all passed"
exit "$failures"
