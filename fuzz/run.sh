#!/usr/bin/env bash
# Runs one coverage-guided fuzz target (libFuzzer through cargo-fuzz, on the stable toolchain:
# no sanitizer) for a number of seconds, seeded from the repository's own inputs and the
# regression corpus. Usage: fuzz/run.sh urdf|scenario|scenario_values|state SECONDS [extra
# libFuzzer flags]
# Needs `cargo install cargo-fuzz`. The working corpus grows in fuzz/corpus/TARGET (ignored by git);
# a finding is written to fuzz/artifacts/TARGET and makes this script fail.
set -euo pipefail
target=${1:?target: urdf, scenario or state}
seconds=${2:?seconds}
shift 2
cd "$(dirname "$0")"
case "$target" in
    urdf) seeds=(../models ../models/example-robot-data ../tests/regressions/urdf) ;;
    scenario) seeds=(../examples ../tests/regressions/scenario) ;;
    scenario_values) seeds=() ;;
    state) seeds=(seeds/state ../tests/regressions/state) ;;
    *) echo "unknown target $target (urdf, scenario, scenario_values or state)" >&2; exit 2 ;;
esac
mkdir -p "corpus/$target"
cargo fuzz run --sanitizer none -O "$target" "corpus/$target" ${seeds[@]+"${seeds[@]}"} -- \
    -max_total_time="$seconds" -timeout=10 -rss_limit_mb=4096 -max_len=65536 -print_final_stats=1 "$@"
