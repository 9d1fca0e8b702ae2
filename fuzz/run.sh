#!/usr/bin/env bash
# Runs every fuzz target for SECONDS seconds each (default 60) with cargo-fuzz
# on the nightly toolchain; crashes land in fuzz/artifacts/<target>/.
# Not part of CI: `cargo install cargo-fuzz` first.
set -euo pipefail
cd "$(dirname "$0")"
secs="${1:-60}"
for t in dimacs json_readers urdf segment locate maxflow_graph ik_plan; do
    echo "== $t (${secs} s)"
    # A crash stops that target only; its input is saved under artifacts/.
    (cargo +nightly fuzz run "$t" --release -- -max_total_time="$secs" -rss_limit_mb=4096 2>&1 || true) \
        | grep -E "^#[0-9]+.*DONE|ERROR|panicked|SUMMARY|Done [0-9]+ runs" | tail -n 4
done
