#!/bin/sh
# fuzz.sh — runs the libFuzzer targets of tests/fuzz (docs/reliability.md).
#
#   scripts/fuzz.sh [-t SECONDS] [TARGET...]     (default: 600 s each, every target)
#   scripts/fuzz.sh -r RUNS TARGET...             (CI: RUNS inputs from seed 1, nothing ignored)
#
# Builds build-fuzz with clang (ASan + UBSan + libFuzzer), runs each target on a working copy
# of its corpus for SECONDS, then merges what raised coverage back into tests/fuzz/corpus/
# (commit it). Logs: build-fuzz/fuzz-logs/TARGET.log; crashes: build-fuzz/fuzz-crashes/TARGET/.
set -eu
cd "$(dirname "$0")/.."
seconds=600 runs=""
if [ "${1:-}" = "-t" ]; then seconds=$2; shift 2; fi
# -r RUNS: a bounded, repeatable run for CI (seed 1, RUNS inputs, nothing ignored, the corpus
# not merged): a crash, a timeout or an out-of-memory fails it
if [ "${1:-}" = "-r" ]; then runs=$2; shift 2; fi
targets=${*:-"text_samples config color batch server_json cli_options hdf5"}

./scripts/install-deps.sh
cmake -S . -B build-fuzz -DCMAKE_C_COMPILER=clang -DRSV_FUZZ=ON -DCMAKE_BUILD_TYPE=RelWithDebInfo >/dev/null
for t in $targets; do cmake --build build-fuzz -j "$(nproc)" --target "fuzz_$t" >/dev/null; done

export ASAN_OPTIONS=detect_leaks=1:allocator_may_return_null=1
export LSAN_OPTIONS=suppressions=$PWD/tests/lsan.supp:print_suppressions=0
export UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1
status=0
for t in $targets; do
    work=build-fuzz/fuzz-work/$t crashes=build-fuzz/fuzz-crashes/$t log=build-fuzz/fuzz-logs/$t.log
    mkdir -p "$work" "$crashes" "$(dirname "$log")"
    cp tests/fuzz/corpus/"$t"/* "$work"/
    if [ -n "$runs" ]; then echo "fuzz_$t: $runs runs from seed 1 ..."; else echo "fuzz_$t: $seconds s ..."; fi
    # The HDF5 library hangs or crashes on some corrupted files (its bugs, not ours: see
    # docs/reliability.md); a forked run goes on past them and keeps each one for triage.
    extra=""
    [ "$t" = hdf5 ] && extra="-fork=1 -ignore_timeouts=1 -ignore_crashes=1 -ignore_ooms=1"
    bound="-max_total_time=$seconds"
    # (with the probe of issue #22, libhdf5's own crashes and hangs are errors of the load: a
    # bounded CI run of the HDF5 target needs none of the ignore flags)
    [ -n "$runs" ] && extra="" && bound="-runs=$runs -seed=1" && export RSV_HDF5_PROBE_SECONDS=5
    # shellcheck disable=SC2086
    if ! "build-fuzz/tests/fuzz_$t" $extra $bound -timeout=30 -rss_limit_mb=4096 \
        -max_len=65536 -print_final_stats=1 -close_fd_mask=3 -artifact_prefix="$crashes/" \
        "$work" >"$log" 2>&1; then
        echo "fuzz_$t: FAILED (see $log and $crashes)"
        status=1
    fi
    grep -E "^(#[0-9]+.*DONE|stat::number_of_executed_units|stat::peak_rss_mb)" "$log" || true
    [ -n "$runs" ] || "build-fuzz/tests/fuzz_$t" -merge=1 -close_fd_mask=3 tests/fuzz/corpus/"$t" "$work" >>"$log" 2>&1 || true
done
exit $status
