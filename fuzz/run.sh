#!/usr/bin/env bash
# fuzz/run.sh BIN_DIR SECONDS [NAME...]: runs each harness fuzz_NAME for SECONDS on a
# working copy of its seeds (fuzz/corpus/NAME stays as committed), then prints one
# line per harness: executions, edges covered (libFuzzer "cov"), corpus size, result.
# Exit 1 when a harness finds a crash, a hang (-timeout), a leak or a sanitizer report;
# the reproducer is kept in BIN_DIR/fuzz-findings/NAME/.
set -u
bin_dir=$1
seconds=$2
shift 2
here=$(cd "$(dirname "$0")" && pwd)
names=("$@")
if [ ${#names[@]} -eq 0 ]; then
  for d in "$here"/corpus/*/; do names+=("$(basename "$d")"); done
fi
status=0
for name in "${names[@]}"; do
  exe="$bin_dir/fuzz_$name"
  [ -x "$exe" ] || { echo "fuzz $name: $exe not built"; status=1; continue; }
  work="$bin_dir/fuzz-corpus/$name"
  findings="$bin_dir/fuzz-findings/$name"
  log="$bin_dir/fuzz-$name.log"
  mkdir -p "$work" "$findings"
  ASAN_OPTIONS=detect_leaks=1:allocator_may_return_null=1 UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1 \
    "$exe" -max_total_time="$seconds" -timeout=10 -rss_limit_mb=2048 -max_len=65536 -print_final_stats=1 \
    -artifact_prefix="$findings/" "$work" "$here/corpus/$name" >"$log" 2>&1
  rc=$?
  execs=$(grep -o 'stat::number_of_executed_units: *[0-9]*' "$log" | grep -o '[0-9]*$' | tail -1)
  cov=$(grep -o 'cov: [0-9]*' "$log" | tail -1 | grep -o '[0-9]*')
  corpus=$(ls "$work" | wc -l)
  if [ $rc -eq 0 ]; then
    result=ok
  else
    result="FAILED (exit $rc; log $log, reproducer in $findings)"
    status=1
    grep -m5 -E 'ERROR|SUMMARY|==[0-9]+==' "$log"
  fi
  printf 'fuzz %-12s %4ss  executions %-10s edges %-6s corpus %-5s %s\n' "$name" "$seconds" "${execs:-?}" \
    "${cov:-?}" "$corpus" "$result"
done
exit $status
