#!/usr/bin/env bash
# Independent reader: a LAS file written by TMLS (by the gtest
# LasIndependentReader.Export) is read back by the npm package copc and compared
# point by point. Called by ctest as: bash io_copc_readback.sh TMLS_BINARY SOURCE_DIR BUILD_DIR
set -euo pipefail
source_dir=$2
build_dir=$3
# fail() and $cache; node and the npm readers checked
source "$source_dir/tests/cli/lib/npm_readers.sh"
tests="$build_dir/bin/tmls_io_tests"
[ -x "$tests" ] || fail "$tests is not built"
work=$(mktemp -d "$build_dir/io_copc.XXXXXX")
trap 'rm -rf "$work"' EXIT
TMLS_LAS_EXPORT_DIR="$work" "$tests" --gtest_filter=LasIndependentReader.Export >"$work/gtest.log" 2>&1 ||
  { cat "$work/gtest.log" >&2; fail "the export test failed"; }
[ -f "$work/cloud.las" ] || fail "no cloud.las written"
node "$source_dir/tests/io/copc_readback.mjs" "$cache" "$work"
