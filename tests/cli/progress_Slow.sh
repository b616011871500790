#!/usr/bin/env bash
# Progress: a stage longer than a second prints plain progress lines
# on stderr when it is not a terminal (here: a file), and nothing with --quiet.
set -euo pipefail
tmls=$1
build=$3
work="$build/test-cli/progress-$$"
rm -rf "$work"
mkdir -p "$work"
trap 'rm -rf "$work"' EXIT

# A scan long enough for its stage to last over a second.
"$tmls" simulate --scenario paper-260m --out "$work/a" --points-per-profile 1500 >/dev/null 2>"$work/err.txt"
if ! grep -Eq '^scan: [0-9]+/[0-9]+ \(100\.0%\)' "$work/err.txt"; then
  echo "no final plain progress line for the scan stage:"; cat "$work/err.txt"; exit 1
fi
if grep -q $'\r' "$work/err.txt"; then echo "carriage returns on a non-terminal"; exit 1; fi

"$tmls" --quiet simulate --scenario paper-260m --out "$work/b" --points-per-profile 1500 >/dev/null 2>"$work/quiet.txt"
if [ -s "$work/quiet.txt" ]; then echo "--quiet still printed:"; cat "$work/quiet.txt"; exit 1; fi
echo "progress ok"
