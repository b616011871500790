# Sourced by the command-line tests that read TMLS's files with the npm packages of
# tests/npm (laz-perf, copc): defines fail() and $cache (the npm packages' folder),
# after checking that node is there and the packages are installed. Needs $source_dir.
fail() { echo "FAIL: $*" >&2; exit 1; }
command -v node >/dev/null || fail "node is not installed (scripts/install-deps installs it)"
"$source_dir/scripts/test-npm-deps" || fail "cannot install the npm test readers (scripts/test-npm-deps)"
cache="${TMLS_NPM_CACHE:-$source_dir/.cache/npm}"
