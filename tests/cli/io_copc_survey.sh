#!/usr/bin/env bash
# Independent reader of `tmls copc`: the tiles of an output folder (written by the
# gtest CopcIndependentReader.ExportTiles) made into one COPC file by the command, read
# back node by node with the npm package copc and compared with the tiles; the same
# bytes from a second run; bad input is exit 2 naming the file.
# Called by ctest as: bash io_copc_survey.sh TMLS_BINARY SOURCE_DIR BUILD_DIR
set -euo pipefail
tmls=$1
source_dir=$2
build_dir=$3
# fail(), $cache, scratch_folder, export_files; node and the npm readers checked
source "$source_dir/tests/cli/lib/npm_readers.sh"
scratch_folder io_copc_survey
export_files TMLS_COPC_EXPORT_DIR "$work/run" CopcIndependentReader.ExportTiles

"$tmls" --quiet copc "$work/run" || fail "tmls copc failed"
[ -f "$work/run/cloud.copc.laz" ] || fail "no cloud.copc.laz written"
node "$source_dir/tests/io/copc_survey_readback.mjs" "$cache" "$work/run/cloud.copc.laz" "$work/run/cloud"

"$tmls" --quiet copc "$work/run" -o "$work/again.copc.laz" || fail "second run failed"
cmp -s "$work/run/cloud.copc.laz" "$work/again.copc.laz" || fail "the same tiles gave different bytes"

# Bad input: exit 2, the message naming the file.
expect_error() {  # expect_error WHAT_IN_MESSAGE ARGS...
  local want=$1
  shift
  set +e
  "$tmls" --quiet copc "$@" 2>"$work/err"
  local code=$?
  set -e
  [ "$code" -eq 2 ] || fail "tmls copc $*: exit $code, expected 2 ($(cat "$work/err"))"
  grep -qF -- "$want" "$work/err" || fail "tmls copc $*: '$want' not in: $(cat "$work/err")"
}
expect_error "no such folder" "$work/none"
mkdir -p "$work/empty"
expect_error "no cloud/ folder" "$work/empty"
expect_error "cannot go into cloud/" "$work/run" -o "$work/run/cloud/all.laz"
head -c 2000 "$work/run/cloud/K0+010.las" >"$work/run/cloud/K0+010.tmp" && mv "$work/run/cloud/K0+010.tmp" "$work/run/cloud/K0+010.las"
expect_error "K0+010.las" "$work/run" -o "$work/bad.copc.laz"
[ ! -e "$work/bad.copc.laz" ] || fail "a COPC file was left after an error"
echo "io_copc_survey: ok"
