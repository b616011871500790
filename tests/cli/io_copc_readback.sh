#!/usr/bin/env bash
# Independent reader: a LAS file written by TMLS (by the gtest
# LasIndependentReader.Export) is read back by the npm package copc and compared
# point by point. Called by ctest as: bash io_copc_readback.sh TMLS_BINARY SOURCE_DIR BUILD_DIR
set -euo pipefail
source_dir=$2
build_dir=$3
# fail(), $cache, scratch_folder, export_files; node and the npm readers checked
source "$source_dir/tests/cli/lib/npm_readers.sh"
scratch_folder io_copc
export_files TMLS_LAS_EXPORT_DIR "$work" LasIndependentReader.Export
[ -f "$work/cloud.las" ] || fail "no cloud.las written"
node "$source_dir/tests/io/copc_readback.mjs" "$cache" "$work"
