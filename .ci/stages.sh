# Stage bookkeeping for .ci/run (sourced, not run).
#
#   stage NAME FUNCTION          runs FUNCTION in the foreground, its output live
#   stage_bg NAME FUNCTION       starts FUNCTION beside what follows, its output kept in a log
#   stage_wait NAME              waits for a background stage, then prints its log
#
# A background stage that ended while a foreground stage ran is collected when that stage ends
# (its log printed, its failure ending the run then, not at its stage_wait).
# Each stage runs in its own shell with `set -euo pipefail`, so the first failing command ends
# it. A stage's wall time is printed as it ends; `stage_table` prints every stage with its
# seconds and the wall time since the start of the run at its end ("at"). The first stage that
# fails prints its name and exit code, the table so far, and ends the run with that code (a
# background stage still running is stopped first).

CI_START=$(date +%s)
CI_LOGS=${CI_LOGS:-target/ci-logs}
mkdir -p "$CI_LOGS"
CI_ROWS=()
declare -A CI_PID CI_BEGIN

_ci_now() { date +%s; }

_ci_record() { # NAME BEGIN STATUS [END]
    local end=${4:-$(_ci_now)}
    local secs=$((end - $2)) at=$((end - CI_START))
    CI_ROWS+=("$1|$secs|$at|$3")
    printf '=== stage %s: %s after %d s (%d s into the run)\n' "$1" "$3" "$secs" "$at"
}

stage_table() {
    printf '\n%-28s %8s %8s  %s\n' "stage" "seconds" "at" "status"
    local row name secs at status
    while IFS='|' read -r name secs at status; do
        printf '%-28s %8d %8d  %s\n' "$name" "$secs" "$at" "$status"
    done < <(printf '%s\n' "${CI_ROWS[@]}" | sort -t'|' -k3,3n)
    printf '%-28s %8s %8d\n' "total (wall)" "" "$(($(_ci_now) - CI_START))"
}

_ci_fail() { # NAME CODE
    local pid
    for pid in "${CI_PID[@]}"; do
        kill -- "-$pid" 2>/dev/null || kill "$pid" 2>/dev/null || true
    done
    printf '\n=== FAILED: stage %s (exit %d)\n' "$1" "$2" >&2
    stage_table >&2
    exit "$2"
}

_ci_body() { # FUNCTION: in a fresh process group so a failure can stop all of it
    set -euo pipefail
    "$1"
}

_ci_poll() { # a background stage that has already ended is waited for now, so a failure shows early
    local name
    for name in "${!CI_PID[@]}"; do
        kill -0 "${CI_PID[$name]}" 2>/dev/null || stage_wait "$name"
    done
}

stage() { # NAME FUNCTION
    _ci_poll
    local begin; begin=$(_ci_now)
    printf '\n=== stage %s\n' "$1"
    (_ci_body "$2") &
    local pid=$! status=0
    wait "$pid" || status=$?
    if [ "$status" -ne 0 ]; then
        _ci_record "$1" "$begin" "FAILED ($status)"
        _ci_fail "$1" "$status"
    fi
    _ci_record "$1" "$begin" ok
    _ci_poll
}

stage_bg() { # NAME FUNCTION
    printf '\n=== stage %s (in the background; log %s/%s.log)\n' "$1" "$CI_LOGS" "$1"
    CI_BEGIN[$1]=$(_ci_now)
    set -m
    rm -f "$CI_LOGS/$1.end"
    local end_file="$CI_LOGS/$1.end"
    (trap '_ci_now > "$end_file"' EXIT; _ci_body "$2") >"$CI_LOGS/$1.log" 2>&1 </dev/null &
    CI_PID[$1]=$!
    set +m
}

stage_wait() { # NAME (a stage already waited for by _ci_poll is not waited for again)
    [ -n "${CI_PID[$1]:-}" ] || return 0
    local pid=${CI_PID[$1]} status=0
    wait "$pid" || status=$?
    unset "CI_PID[$1]"
    local end; end=$(cat "$CI_LOGS/$1.end" 2>/dev/null || _ci_now)
    printf '\n=== stage %s (background) output:\n' "$1"
    cat "$CI_LOGS/$1.log"
    if [ "$status" -ne 0 ]; then
        _ci_record "$1" "${CI_BEGIN[$1]}" "FAILED ($status)" "$end"
        _ci_fail "$1" "$status"
    fi
    _ci_record "$1" "${CI_BEGIN[$1]}" ok "$end"
}
