#!/usr/bin/env bash
# Independent decoder: LAZ files written by TMLS (by the gtest LazIndependentReader.Export)
# are decoded by the npm package laz-perf, LASzip's own codec, and every point record
# must equal the LAS file written from the same points.
# Called by ctest as: bash io_lazperf_readback.sh TMLS_BINARY SOURCE_DIR BUILD_DIR
set -euo pipefail
source_dir=$2
build_dir=$3
# fail() and $cache; node and the npm readers checked
source "$source_dir/tests/cli/lib/npm_readers.sh"
tests="$build_dir/bin/tmls_io_tests"
[ -x "$tests" ] || fail "$tests is not built"
work=$(mktemp -d "$build_dir/io_lazperf.XXXXXX")
trap 'rm -rf "$work"' EXIT
TMLS_LAZ_EXPORT_DIR="$work" "$tests" --gtest_filter=LazIndependentReader.Export >"$work/gtest.log" 2>&1 ||
  { cat "$work/gtest.log" >&2; fail "the export test failed"; }
[ -f "$work/cloud.laz" ] || fail "no cloud.laz written"
node "$source_dir/tests/io/lazperf_readback.mjs" "$cache" "$work/cloud.laz" "$work/cloud.las" "$work/varied.laz" "$work/varied.las"
