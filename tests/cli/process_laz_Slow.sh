#!/usr/bin/env bash
# tmls process --format laz: the same simulated survey processed to LAS and to LAZ
# tiles; every LAZ tile, decoded by the npm package laz-perf (LASzip's codec), holds
# exactly the point records of the LAS tile of the same chainage; the LAZ tiles take
# at most 25 % of the LAS ones; the report is written from the LAZ tiles and tmls
# sections cuts them. The 60 m survey passes one control only, so both runs take
# --unreferenced: the comparison is of the tile encoding, not of the georeferencing.
# Usage: bash process_laz_Slow.sh TMLS_BINARY SOURCE_DIR BUILD_DIR
set -euo pipefail
tmls=$1
source_dir=$2
build_dir=$3
# fail(), $cache, scratch_folder, export_files; node and the npm readers checked
source "$source_dir/tests/cli/lib/npm_readers.sh"
scratch_folder process_laz

"$tmls" --quiet simulate --scenario paper-260m --length 60 --points-per-profile 1500 --out "$work/sim" >/dev/null 2>"$work/sim.err" ||
  { cat "$work/sim.err" >&2; fail "simulate failed"; }
"$tmls" --quiet process "$work/sim/survey" --out "$work/las" --no-html --unreferenced >/dev/null 2>"$work/las.err" ||
  { cat "$work/las.err" >&2; fail "process --format las (default) failed"; }
"$tmls" --quiet process "$work/sim/survey" --out "$work/laz" --format laz --unreferenced >/dev/null 2>"$work/laz.err" ||
  { cat "$work/laz.err" >&2; fail "process --format laz failed"; }

ls "$work/laz/cloud" | grep -q '\.laz$' || fail "no .laz tiles in cloud/"
! ls "$work/laz/cloud" | grep -q '\.las$' || fail ".las tiles written with --format laz"
[ -f "$work/laz/report.html" ] || fail "no report.html from the LAZ tiles"
pairs=()
las_bytes=0
laz_bytes=0
for las in "$work/las/cloud/"*.las; do
  name=$(basename "$las" .las)
  laz="$work/laz/cloud/$name.laz"
  [ -f "$laz" ] || fail "no $name.laz beside $name.las"
  pairs+=("$laz" "$las")
  las_bytes=$((las_bytes + $(stat -c %s "$las")))
  laz_bytes=$((laz_bytes + $(stat -c %s "$laz")))
done
[ "$(ls "$work/laz/cloud" | wc -l)" -eq "$(ls "$work/las/cloud" | wc -l)" ] || fail "tile counts differ"
node "$source_dir/tests/io/lazperf_readback.mjs" "$cache" "${pairs[@]}" | tail -1
pct=$((100 * laz_bytes / las_bytes))
echo "LAZ tiles: $laz_bytes bytes = $pct % of the LAS tiles ($las_bytes bytes)"
[ $((4 * laz_bytes)) -le "$las_bytes" ] || fail "LAZ tiles are $pct % of LAS, more than 25 %"
"$tmls" --quiet sections "$work/laz" --every 10 >/dev/null 2>"$work/sections.err" ||
  { cat "$work/sections.err" >&2; fail "tmls sections on LAZ tiles failed"; }
rows=$(grep -vc '^#' "$work/laz/sections/sections.csv")
[ "$rows" -ge 4 ] || fail "tmls sections cut $((rows - 1)) sections from the LAZ tiles"
echo "PASS"
