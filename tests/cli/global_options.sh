#!/usr/bin/env bash
# Global options (--quiet, --version) are accepted anywhere on the command line:
# before the subcommand, after it, between its options.
set -euo pipefail
tmls=$1
build=$3
work="$build/test-cli/global-options-$$"
rm -rf "$work"
mkdir -p "$work"
trap 'rm -rf "$work"' EXIT

for args in "--quiet simulate --no-scan --length 20 --out $work/a" \
            "simulate --no-scan --length 20 --out $work/b --quiet" \
            "simulate --no-scan -q --length 20 --out $work/c"; do
  # shellcheck disable=SC2086
  if ! "$tmls" $args >"$work/out.txt" 2>"$work/err.txt"; then
    echo "tmls $args: refused"; cat "$work/err.txt"; exit 1
  fi
  if [ -s "$work/err.txt" ]; then echo "tmls $args: --quiet still printed on stderr:"; cat "$work/err.txt"; exit 1; fi
done
[ -f "$work/b/survey/survey.toml" ] || { echo "no survey written with --quiet after the subcommand"; exit 1; }

"$tmls" simulate --version | grep -q '^tmls ' || { echo "--version after the subcommand"; exit 1; }
# An unknown option is still refused (exit code 2).
set +e
"$tmls" simulate --out "$work/e" --no-such-option >/dev/null 2>&1
code=$?
set -e
[ "$code" = 2 ] || { echo "unknown option: exit code $code, not 2"; exit 1; }
echo "global options ok"
