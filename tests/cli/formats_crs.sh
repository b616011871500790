#!/usr/bin/env bash
# tmls process with a CRS (docs/formats.md#crs, #trajectory-sbet): the sample survey
# with crs = "EPSG:32650" gets PROJ's WKT in every tile, the CRS name in report.json,
# a trajectory.sbet of one 136-byte record per trajectory.csv epoch whose latitudes
# and longitudes are cs2cs's; an unknown CRS is exit 2.
# Called by ctest as: bash formats_crs.sh TMLS_BINARY SOURCE_DIR BUILD_DIR
set -euo pipefail
tmls=$1
source_dir=$2
build_dir=$3
work=$(mktemp -d "$build_dir/formats_crs.XXXXXX")
trap 'rm -rf "$work"' EXIT
fail() { echo "FAIL: $*" >&2; exit 1; }

cp -r "$source_dir/tests/data/samples/sample40/survey" "$work/s"
chmod -R u+w "$work/s"
sed -i 's/^crs = .*/crs = "EPSG:32650"/' "$work/s/survey.toml"
grep -q '^crs = "EPSG:32650"' "$work/s/survey.toml" || fail "could not set crs in the copy"
"$tmls" process "$work/s" --out "$work/out" >"$work/log" 2>&1 || { cat "$work/log" >&2; fail "process exited $?"; }

tiles=$(ls "$work/out/cloud/"*.las | wc -l)
[ "$tiles" -gt 0 ] || fail "no tiles"
for t in "$work/out/cloud/"*.las; do
  grep -qa 'PROJCS\["WGS 84 / UTM zone 50N"' "$t" || fail "$t has no WKT 1 of EPSG:32650"
done
grep -q '"crs_name": *"WGS 84 / UTM zone 50N"' "$work/out/report.json" || fail "report.json does not name the CRS"

epochs=$(($(grep -vc '^#' "$work/out/trajectory.csv") - 1))
size=$(stat -c %s "$work/out/trajectory.sbet")
[ "$size" -eq $((epochs * 136)) ] || fail "trajectory.sbet has $size bytes, expected $epochs x 136"

# Every 500th epoch: latitude and longitude against cs2cs on trajectory.csv's E, N.
node - "$work/out/trajectory.csv" "$work/out/trajectory.sbet" <<'JS' || fail "sbet disagrees with cs2cs"
const fs = require('fs');
const { execFileSync } = require('child_process');
const lines = fs.readFileSync(process.argv[2], 'utf8').split('\n').filter((l) => l && !l.startsWith('#'));
const names = lines[0].split(',');
const col = (r, n) => parseFloat(r.split(',')[names.indexOf(n)]);
const rows = lines.slice(1);
const data = fs.readFileSync(process.argv[3]);
const picks = [];
for (let k = 0; k < rows.length; k += 500) picks.push(k);
const text = picks.map((k) => `${col(rows[k], 'east_m')} ${col(rows[k], 'north_m')} ${col(rows[k], 'height_m')}\n`).join('');
const out = execFileSync('cs2cs', ['-f', '%.12f', 'EPSG:32650', 'EPSG:4326'], { input: text }).toString().split('\n');
const rad = (d) => (d * Math.PI) / 180;
picks.forEach((k, i) => {
  const [lat, lon] = out[i].trim().split(/\s+/).map(parseFloat);
  const t = data.readDoubleLE(136 * k), la = data.readDoubleLE(136 * k + 8), lo = data.readDoubleLE(136 * k + 16);
  // trajectory.csv rounds E/N to 0.1 mm: 2e-11 rad is 0.13 mm.
  if (Math.abs(la - rad(lat)) > 2e-11 || Math.abs(lo - rad(lon)) > 2e-11) {
    console.error(`epoch ${k}: sbet ${la} ${lo} vs cs2cs ${rad(lat)} ${rad(lon)}`);
    process.exit(1);
  }
  if (Math.abs(t - col(rows[k], 'time_s')) > 1e-6) {
    console.error(`epoch ${k}: time ${t}`);
    process.exit(1);
  }
});
JS

# Unknown CRS: exit 2, naming survey.toml and the key.
sed -i 's/^crs = .*/crs = "EPSG:99999"/' "$work/s/survey.toml"
set +e
"$tmls" process "$work/s" --out "$work/out2" >"$work/log2" 2>&1
code=$?
set -e
[ "$code" -eq 2 ] || { cat "$work/log2" >&2; fail "unknown CRS: exit $code, expected 2"; }
grep -q 'survey.toml.*crs.*EPSG:99999' "$work/log2" || { cat "$work/log2" >&2; fail "the message does not name the CRS"; }
echo "formats_crs: ok ($tiles tiles, $epochs epochs)"
