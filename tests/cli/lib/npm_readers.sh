# Sourced by the command-line tests that read TMLS's files with the npm packages of
# tests/npm (laz-perf, copc): defines fail() and $cache (the npm packages' folder),
# after checking that node is there and the packages are installed, and the helpers
# below. Needs $source_dir and $build_dir.
fail() { echo "FAIL: $*" >&2; exit 1; }
command -v node >/dev/null || fail "node is not installed (scripts/install-deps installs it)"
"$source_dir/scripts/test-npm-deps" || fail "cannot install the npm test readers (scripts/test-npm-deps)"
cache="${TMLS_NPM_CACHE:-$source_dir/.cache/npm}"

# scratch_folder NAME: sets $work to a new folder in $build_dir, removed on exit.
scratch_folder() {
  work=$(mktemp -d "$build_dir/$1.XXXXXX")
  trap 'rm -rf "$work"' EXIT
}

# export_files VARIABLE DIR FILTER: runs the io tests FILTER names with VARIABLE=DIR,
# the folder they write their files to for the npm readers; fails with their log.
export_files() {
  local tests="$build_dir/bin/tmls_io_tests"
  [ -x "$tests" ] || fail "$tests is not built"
  env "$1=$2" "$tests" --gtest_filter="$3" >"$work/gtest.log" 2>&1 ||
    { cat "$work/gtest.log" >&2; fail "the export tests ($3) failed"; }
}
