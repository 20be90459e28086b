#!/usr/bin/env bash
# A real one-node Slurm cluster on localhost, and the sweep run through it with
# `cargo xtask sweep --slurm`: the merged result equals a single-process run, a shard killed
# while running and requeued replaces its own output and the merge still equals it, a missing
# shard is refused by the merge (and --partial says so), and too many shards for the cluster's
# MaxArraySize are refused; and a robust design's certificates (`deorbit design --robust
# --slurm`): two shards and their merge equal one process.
#
# Installs Debian's slurm-wlm and munge when they are missing (needs root and apt), starts munged,
# slurmctld and slurmd with every key, socket, pid, log and state file under a temporary folder,
# and stops exactly the daemons it started, by their pids. No cgroups (proctrack/linuxproc,
# task/none), no accounting database. Ports: DEORBIT_SLURM_PORT (default 16817) and the next one.
# Fails loudly if anything cannot start; it never skips.
set -euo pipefail

ROOT="$(cd "$(dirname "$0")/.." && pwd)"
# The xtask to test (default the one `cargo xtask` builds, in the dev profile).
XTASK="${DEORBIT_XTASK:-$ROOT/target/debug/xtask}"
# The CLI to test (default the dev profile's).
CLI="${DEORBIT_CLI:-$ROOT/target/debug/deorbit}"
PORT="${DEORBIT_SLURM_PORT:-16817}"
TIMEOUT="${DEORBIT_SLURM_TIMEOUT:-300}"
started=$(date +%s)

say() { echo "slurm-test: $*"; }
die() { echo "slurm-test: FAILED: $*" >&2; exit 1; }

if ! command -v slurmctld >/dev/null || ! command -v munged >/dev/null; then
    say "installing slurm-wlm and munge (Debian packages)"
    [ "$(id -u)" = 0 ] || die "slurm-wlm and munge are missing and this is not root: install them"
    apt-get update -qq || die "apt-get update"
    DEBIAN_FRONTEND=noninteractive apt-get install -y -qq slurm-wlm munge >/dev/null || die "apt-get install slurm-wlm munge"
fi
[ -x "$XTASK" ] || (cd "$ROOT" && cargo build -p xtask) || die "building xtask"
[ -x "$CLI" ] || (cd "$ROOT" && cargo build --bin deorbit) || die "building deorbit"

T="$(mktemp -d /tmp/deorbit-slurm.XXXXXX)"
chmod 700 "$T"
mkdir -p "$T/munge" "$T/state" "$T/spool" "$T/work"
PIDS=()
stop() {
    scancel --quiet --user="$(id -un)" 2>/dev/null || true
    sleep 0.5
    for f in "$T/slurmd.pid" "$T/slurmctld.pid" "$T/munge/munged.pid"; do
        if [ -s "$f" ]; then
            kill "$(cat "$f")" 2>/dev/null || true
        fi
    done
    sleep 1
    for f in "$T/slurmd.pid" "$T/slurmctld.pid" "$T/munge/munged.pid"; do
        if [ -s "$f" ] && kill -0 "$(cat "$f")" 2>/dev/null; then
            kill -9 "$(cat "$f")" 2>/dev/null || true
        fi
    done
}
show_logs() {
    for f in "$T"/work/*/logs/*.out; do
        [ -f "$f" ] && { echo "--- $f"; tail -n 5 "$f"; }
    done
    for f in "$T/slurmctld.log" "$T/slurmd.log" "$T/munge/munged.log"; do
        [ -f "$f" ] && { echo "--- $f (last lines)"; tail -n 20 "$f"; }
    done
}
trap 'rc=$?; if [ $rc -ne 0 ]; then show_logs; fi; stop; rm -rf "$T"; exit $rc' EXIT

# munge: a fresh key, its own socket, pid, log and seed files.
dd if=/dev/urandom of="$T/munge/munge.key" bs=1024 count=1 status=none
chmod 400 "$T/munge/munge.key"
munged --force --key-file="$T/munge/munge.key" --socket="$T/munge/munge.socket" \
    --pid-file="$T/munge/munged.pid" --log-file="$T/munge/munged.log" \
    --seed-file="$T/munge/munged.seed" || die "munged did not start"
for _ in $(seq 50); do [ -S "$T/munge/munge.socket" ] && break; sleep 0.1; done
[ -S "$T/munge/munge.socket" ] || die "munged made no socket"

HOST="$(hostname -s)"
NODE="$(slurmd -C | head -n 1 | sed "s/^NodeName=[^ ]*/NodeName=$HOST/")"
export SLURM_CONF="$T/slurm.conf"
cat > "$SLURM_CONF" <<CONF
ClusterName=deorbit-test
SlurmctldHost=$HOST(127.0.0.1)
SlurmUser=$(id -un)
SlurmdUser=root
SlurmctldPort=$PORT
SlurmdPort=$((PORT + 1))
AuthType=auth/munge
CredType=cred/munge
AuthInfo=socket=$T/munge/munge.socket
StateSaveLocation=$T/state
SlurmdSpoolDir=$T/spool
SlurmctldPidFile=$T/slurmctld.pid
SlurmdPidFile=$T/slurmd.pid
SlurmctldLogFile=$T/slurmctld.log
SlurmdLogFile=$T/slurmd.log
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
SelectType=select/cons_tres
SelectTypeParameters=CR_Core
SchedulerType=sched/backfill
JobAcctGatherType=jobacct_gather/none
AccountingStorageType=accounting_storage/none
JobCompType=jobcomp/none
MpiDefault=none
ReturnToService=2
MaxArraySize=1001
MinJobAge=600
KillWait=2
$NODE NodeAddr=127.0.0.1 State=UNKNOWN
PartitionName=debug Nodes=ALL Default=YES MaxTime=INFINITE State=UP
CONF
slurmctld -f "$SLURM_CONF" || die "slurmctld did not start"
slurmd -f "$SLURM_CONF" || die "slurmd did not start"
for _ in $(seq 100); do
    state="$(sinfo -h -o %T 2>/dev/null | head -n 1 || true)"
    [ "$state" = idle ] && break
    sleep 0.2
done
[ "$state" = idle ] || die "the node did not come up (sinfo state '$state')"
say "one-node cluster up ($NODE), port $PORT"

# The job state of a job or array task (COMPLETED, RUNNING, ...).
job_state() { scontrol show job "$1" 2>/dev/null | grep -o 'JobState=[A-Z_]*' | head -n 1 | cut -d= -f2; }
wait_state() {  # job, wanted state, seconds
    local deadline=$(( $(date +%s) + $3 )) s=""
    while [ "$(date +%s)" -lt "$deadline" ]; do
        s="$(job_state "$1")"
        [ "$s" = "$2" ] && return 0
        case "$s" in FAILED|CANCELLED|TIMEOUT|NODE_FAIL|OUT_OF_MEMORY) [ "$2" != "$s" ] && die "job $1 ended $s";; esac
        sleep 0.5
    done
    die "job $1 is '$s' after $3 s, not $2"
}
submit() {  # out dir, cases, seed, shards -> "array merge"
    local out
    out="$("$XTASK" sweep --slurm --shards "$4" --cases "$2" --seed "$3" --out "$1")" || die "xtask sweep --slurm: $out"
    echo "$out" >&2
    echo "$out" | sed -n 's/^submitted job array \([0-9]*\) .* merge job \([0-9]*\) .*/\1 \2/p'
}
same_sweep() {  # a b: cases.csv identical, summary.json identical but for wall time and label
    cmp -s "$1/cases.csv" "$2/cases.csv" || die "$1/cases.csv differs from $2/cases.csv"
    python3 - "$1/summary.json" "$2/summary.json" <<'PY' || die "summaries differ: $1 $2"
import json, sys
a, b = (json.load(open(p)) for p in sys.argv[1:3])
for v in (a, b):
    for k in ("wall_time_s", "cases_per_minute", "label"):
        v.pop(k, None)
sys.exit(0 if a == b else 1)
PY
}

W="$T/work"
# 1. Four shards of 300 cases through Slurm; the merge equals one process.
"$XTASK" sweep --cases 300 --seed 3 --out "$W/single" >/dev/null || die "single-process sweep"
read -r ARRAY MERGE < <(submit "$W/run" 300 3 4)
[ -n "${MERGE:-}" ] || die "no job ids printed"
wait_state "$MERGE" COMPLETED "$TIMEOUT"
for k in 1 2 3 4; do [ "$(job_state "${ARRAY}_$k")" = COMPLETED ] || die "shard $k is $(job_state "${ARRAY}_$k")"; done
same_sweep "$W/single" "$W/run/merged"
grep -q '"partial": false' "$W/run/merged/merge.json" || die "merge.json is not a full merge"
[ ! -e "$W/run/bin/xtask" ] && die "the binary was not copied"
grep -q cargo "$W/run/sweep.sbatch" && die "the job script calls cargo"
say "4 shards x 75 cases merged by Slurm: equal to the single-process run"

# 2. A shard killed while running and requeued: it reruns and replaces its own output whole.
"$XTASK" sweep --cases 1600 --seed 4 --out "$W/single2" >/dev/null || die "single-process sweep (2)"
read -r ARRAY2 MERGE2 < <(submit "$W/run2" 1600 4 2)
wait_state "${ARRAY2}_1" RUNNING 120
sleep 1
scontrol requeue "${ARRAY2}_1" || die "scontrol requeue ${ARRAY2}_1"
wait_state "$MERGE2" COMPLETED "$TIMEOUT"
restarts="$(scontrol show job "${ARRAY2}_1" | grep -o 'Restarts=[0-9]*' | cut -d= -f2)"
[ "${restarts:-0}" -ge 1 ] || die "shard 1 was not requeued (Restarts=${restarts:-?})"
same_sweep "$W/single2" "$W/run2/merged"
ls -a "$W/run2" | grep -q '^\.shard' && die "a temporary shard folder was left: $(ls -a "$W/run2")"
say "shard 1 killed while running and requeued (Restarts=$restarts): its rerun replaced its output, merge equal"

# 3. A missing shard: the merge refuses it by number; --partial merges the rest and says so.
rm -rf "$W/run/shard_3"
if msg="$("$XTASK" sweep --merge "$W"/run/shard_* --out "$W/m3" 2>&1)"; then die "a merge without shard 3 succeeded"; fi
echo "$msg" | grep -q "shards 3 of 4 are missing" || die "unexpected refusal: $msg"
[ -e "$W/m3" ] && die "a refused merge wrote output"
"$XTASK" sweep --merge "$W"/run/shard_* --partial --out "$W/m3" >/dev/null || die "partial merge"
grep -q '"partial": true' "$W/m3/merge.json" || die "the partial merge does not say so"
# The same through Slurm: the merge job runs after the array whatever happened, and fails.
M4="$(sbatch --parsable "$W/run/merge.sbatch")"
wait_state "$M4" FAILED 120
grep -q "shards 3 of 4 are missing" "$W/run/logs/merge.out" || die "the merge job's log does not name the missing shard"
say "a missing shard: refused by number (also as a Slurm merge job); --partial merges 3 of 4 and says so"

# 4. More shards than the cluster's MaxArraySize allows.
if msg="$("$XTASK" sweep --slurm --shards 2000 --cases 4000 --out "$W/big" 2>&1)"; then die "2000 shards were accepted"; fi
echo "$msg" | grep -q "MaxArraySize = 1001" || die "unexpected refusal: $msg"
say "2000 shards refused: MaxArraySize = 1001"

# 5. A robust design's certificates on two shards: the merge equals one process.
cat > "$W/set.toml" <<SET
scenario = "$ROOT/examples/paper_planar.toml"
[uncertain]
"contact.k_e" = { scale = [0.8, 1.2] }
impact_velocity = { ratio = [0.8, 1.2], error = 1e-6, gap = 1e-5 }
[design]
impact_velocity = [1e-6, 2e-5]
SET
"$CLI" design --robust "$W/set.toml" --samples 6 --out "$W/robust_single" >/dev/null || die "single-process robust design"
out="$("$CLI" design --robust "$W/set.toml" --samples 6 --slurm --shards 2 --out "$W/robust")" || die "design --robust --slurm: $out"
echo "$out"
RMERGE="$(echo "$out" | sed -n 's/^submitted job array [0-9]* .* merge job \([0-9]*\) .*/\1/p')"
[ -n "$RMERGE" ] || die "no merge job id printed"
wait_state "$RMERGE" COMPLETED "$TIMEOUT"
python3 - "$W/robust_single/robust.json" "$W/robust/merged/robust.json" <<'PY' || die "the merged robust design differs from the single-process one"
import json, sys
def timeless(v):
    if isinstance(v, dict):
        return {k: timeless(x) for k, x in v.items() if k not in ("wall_time_s", "version")}
    if isinstance(v, list):
        return [timeless(x) for x in v]
    return v
a, b = (timeless(json.load(open(p))) for p in sys.argv[1:3])
sys.exit(0 if a == b and b["robust"]["runs"] == 4 + 6 else 1)
PY
say "a robust design's certificates on 2 shards merged by Slurm: equal to the single-process run"

say "passed in $(( $(date +%s) - started )) s"
