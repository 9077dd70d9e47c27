#!/bin/sh
# Runs every fuzz target (or the ones given) one after the other for SECONDS each (default 600),
# politely (nice 19, one worker process (-fork=1), 2 GB RSS limit), keeping going after crashes so that one run
# collects them all. Working corpora and crash artifacts go under $FUZZ_OUT (default
# fuzz/out/, ignored by git); the committed seeds in fuzz/seeds/<target>/ are read, never written.
# Usage: fuzz/run.sh [SECONDS] [TARGET...]
set -u
cd "$(dirname "$0")"
secs=${1:-600}
[ $# -gt 0 ] && shift
targets=${*:-"ply_ascii ply_binary pts xyz las laz e57 control_points reconstruction_json"}
out=${FUZZ_OUT:-$PWD/out}
cargo +nightly fuzz build -O || exit 1
for t in $targets; do
    mkdir -p "$out/corpus/$t" "$out/artifacts/$t"
    echo "== $t: $secs s" >&2
    nice -n 19 cargo +nightly fuzz run -O "$t" "$out/corpus/$t" "seeds/$t" -- \
        -fork=1 -ignore_crashes=1 -ignore_ooms=1 -ignore_timeouts=1 \
        -rss_limit_mb=2048 -malloc_limit_mb=2048 -timeout=10 \
        -max_len=65536 -max_total_time="$secs" \
        -artifact_prefix="$out/artifacts/$t/" > "$out/$t.log" 2>&1
    grep -E '^#[0-9]+' "$out/$t.log" | tail -1 >&2
    ls "$out/artifacts/$t" >&2
done
