#!/usr/bin/env bash
# Independent decoder: LAZ files written by TMLS (by the gtests LazIndependentReader.Export,
# format 6, and LazIndependentReader.ExportPointWise, formats 1 and 3) are decoded by the
# npm package laz-perf, LASzip's own codec, and every point record must equal the LAS
# file written from the same points. So must the LAStools files of tests/data/laz-perf,
# which the gtest LazPointWiseFile.FilesFromLastoolsDecodeToTheirLasOriginals decodes
# with TMLS's reader to the same records.
# Called by ctest as: bash io_lazperf_readback.sh TMLS_BINARY SOURCE_DIR BUILD_DIR
set -euo pipefail
source_dir=$2
build_dir=$3
# fail(), $cache, scratch_folder, export_files; node and the npm readers checked
source "$source_dir/tests/cli/lib/npm_readers.sh"
scratch_folder io_lazperf
export_files TMLS_LAZ_EXPORT_DIR "$work" 'LazIndependentReader.Export*'
pairs=()
for name in cloud varied format1 format3 format3-small-chunks; do
  [ -f "$work/$name.laz" ] || fail "no $name.laz written"
  pairs+=("$work/$name.laz" "$work/$name.las")
done
for name in 1815 extrabytes; do
  pairs+=("$source_dir/tests/data/laz-perf/$name.laz" "$source_dir/tests/data/laz-perf/$name.las")
done
node "$source_dir/tests/io/lazperf_readback.mjs" "$cache" "${pairs[@]}"
