#!/usr/bin/env bash
# Runs every shell block (```sh) of the guide's pages that have them: the README's tour,
# docs/getting-started.md and docs/tutorials/*.md, in order, each page in a fresh folder holding
# the repository's examples/ and models/, with `deorbit` (and `cargo xtask`, as the built xtask)
# on PATH. A block that fails fails the run, naming its page and block. The Python blocks are
# python/tests/test_guide.py's.
#   bash scripts/guide-test.sh [PAGE.md ...]
# DEORBIT_BIN (default target/debug/deorbit), XTASK_BIN (target/debug/xtask); the replay page
# needs DEORBIT_REPLAY_BIN (a build with --features replay) and MESHES (the example-robot-data
# meshes, default ../shared/models/example-robot-data). Nothing is skipped: a page whose binary
# or meshes are missing fails.
set -euo pipefail
ROOT="$(cd "$(dirname "$0")/.." && pwd)"
deorbit=${DEORBIT_BIN:-$ROOT/target/debug/deorbit}
xtask=${XTASK_BIN:-$ROOT/target/debug/xtask}
meshes=${MESHES:-$ROOT/../shared/models/example-robot-data}
if [ $# -eq 0 ]; then
    set -- "$ROOT/README.md" "$ROOT/docs/getting-started.md" "$ROOT"/docs/tutorials/*.md
fi
die() { echo "guide-test: FAILED: $*" >&2; exit 1; }
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
started=$(date +%s)
total=0
for page in "$@"; do
    name=$(basename "$page" .md)
    bin=$deorbit
    if [ "$name" = replay ]; then
        bin=${DEORBIT_REPLAY_BIN:-}
        [ -n "$bin" ] || die "$page needs DEORBIT_REPLAY_BIN, a deorbit built with --features replay"
        [ -d "$meshes" ] || die "$page needs the meshes at $meshes (MESHES)"
    fi
    [ -x "$bin" ] || die "no deorbit at $bin"
    [ -x "$xtask" ] || die "no xtask at $xtask"
    dir="$work/$name"
    mkdir -p "$dir/bin" "$dir/blocks"
    ln -s "$ROOT/examples" "$dir/examples"
    ln -s "$ROOT/models" "$dir/models"
    ln -s "$bin" "$dir/bin/deorbit"
    ln -s "$xtask" "$dir/bin/xtask"
    awk -v out="$dir/blocks" '
        /^```sh[[:space:]]*$/ { n++; on = 1; next }
        /^```/ { on = 0; next }
        on { print > (out "/" sprintf("%03d", n) ".sh") }
    ' "$page"
    blocks=("$dir"/blocks/*.sh)
    if [ ! -e "${blocks[0]}" ]; then
        grep -q '^```python' "$page" || die "$page has no shell or Python block"
        echo "guide-test: $page: Python blocks only (python/tests/test_guide.py runs them)"
        continue
    fi
    for block in "${blocks[@]}"; do
        k=$(basename "$block" .sh)
        if ! (cd "$dir" && PATH="$dir/bin:$PATH" MESHES="$meshes" timeout 300 bash -euo pipefail -c '
                cargo() { if [ "$1" = xtask ]; then shift; xtask "$@"; else command cargo "$@"; fi; }
                . "$0"' "$block" > "$dir/blocks/$k.log" 2>&1); then
            echo "--- $page, shell block $((10#$k)):" >&2
            cat "$block" >&2
            echo "--- its output:" >&2
            tail -n 40 "$dir/blocks/$k.log" >&2
            die "$page: shell block $((10#$k))"
        fi
        total=$((total + 1))
    done
    echo "guide-test: $page: ${#blocks[@]} shell blocks ran"
done
echo "guide-test: $total shell blocks of $# pages in $(( $(date +%s) - started )) s"
