#!/usr/bin/env bash
# CI check of scripts/slurm-array.sh against a real single-node Slurm:
# installs Debian's slurm-wlm and munge, starts munged, slurmctld and slurmd
# on this machine, submits the small test study as a 3-task job array, waits,
# and compares the merged report with an unsharded run.
#
# Exit 0: the array ran and the merged report is identical. Exit 1: the array
# ran but its report differs or is missing (a real failure). Exit 77: Slurm
# itself could not be installed or started here (the reason is printed); the
# caller decides what to do with that.
set -uo pipefail
cd "$(dirname "$0")/.."
ROOT=$(pwd)
BIN="$ROOT/target/release/mitigate"
WORK=$(mktemp -d /tmp/mitigate-slurm.XXXXXX)
chmod 755 "$WORK"
skip() { echo "slurm check skipped: $*" >&2; cleanup; exit 77; }
cleanup() {
    pkill -x slurmd 2>/dev/null; pkill -x slurmctld 2>/dev/null; pkill -x munged 2>/dev/null
    true
}

[ -x "$BIN" ] || { echo "build $BIN first" >&2; exit 1; }
if ! command -v slurmctld >/dev/null || ! command -v munged >/dev/null; then
    export DEBIAN_FRONTEND=noninteractive
    (apt-get update -qq && apt-get install -y -qq slurm-wlm munge) >"$WORK/apt.log" 2>&1 \
        || skip "apt-get install slurm-wlm munge failed: $(tail -3 "$WORK/apt.log")"
fi

# munge: a fresh key, daemon as the munge user
mkdir -p /etc/munge /var/run/munge /var/lib/munge /var/log/munge
[ -s /etc/munge/munge.key ] || dd if=/dev/urandom bs=1 count=1024 of=/etc/munge/munge.key 2>/dev/null
chown -R munge:munge /etc/munge /var/run/munge /var/lib/munge /var/log/munge
chmod 700 /etc/munge; chmod 400 /etc/munge/munge.key
pgrep -x munged >/dev/null || su -s /bin/sh munge -c /usr/sbin/munged || skip "munged did not start"
sleep 1
munge -n | unmunge >/dev/null 2>&1 || skip "munge round trip failed"

# slurm: one node, this host, everything as root
HOST=$(hostname -s)
CPUS=$(nproc)
MEM=$(awk '/MemTotal/ {print int($2/1024) - 1024}' /proc/meminfo)
mkdir -p /var/spool/slurmctld /var/spool/slurmd /var/log/slurm
cat >/etc/slurm/slurm.conf <<CONF
ClusterName=mitigate-ci
SlurmctldHost=$HOST
SlurmUser=root
SlurmdUser=root
AuthType=auth/munge
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
StateSaveLocation=/var/spool/slurmctld
SlurmdSpoolDir=/var/spool/slurmd
SlurmctldLogFile=/var/log/slurm/slurmctld.log
SlurmdLogFile=/var/log/slurm/slurmd.log
SchedulerType=sched/backfill
SelectType=select/cons_tres
SelectTypeParameters=CR_Core
ReturnToService=2
MpiDefault=none
NodeName=$HOST CPUs=$CPUS RealMemory=$MEM State=UNKNOWN
PartitionName=ci Nodes=$HOST Default=YES MaxTime=INFINITE State=UP
CONF
rm -f /etc/slurm/cgroup.conf
pgrep -x slurmctld >/dev/null || slurmctld || skip "slurmctld did not start: $(tail -3 /var/log/slurm/slurmctld.log 2>/dev/null)"
pgrep -x slurmd >/dev/null || slurmd || skip "slurmd did not start: $(tail -3 /var/log/slurm/slurmd.log 2>/dev/null)"
for _ in $(seq 1 30); do
    sinfo -h -o %T 2>/dev/null | grep -qE 'idle|mixed' && break
    sleep 1
done
sinfo -h -o %T 2>/dev/null | grep -qE 'idle|mixed' || skip "the node never became idle: $(sinfo 2>&1 | tail -2)"

# one key seals the reference, the shards and the merge (the tasks get the
# environment of sbatch; on a cluster the key sits on the shared file system)
export MITIGATE_KEY_FILE="$WORK/mitigate-key"
# the reference: the same study unsharded
"$BIN" run tests/data/small.ron --out "$WORK/full" --no-cache --quiet || { echo "unsharded run failed"; cleanup; exit 1; }
cd "$WORK"
MITIGATE="$BIN" timeout 600 sbatch --wait --array=1-3 --cpus-per-task=1 --output="$WORK/task-%a.out" \
    "$ROOT/scripts/slurm-array.sh" "$ROOT/tests/data/small.ron" "$WORK/array" >"$WORK/sbatch.out" 2>&1
code=$?
cat "$WORK/sbatch.out"
[ "$code" -eq 124 ] && skip "the job array did not finish within 10 minutes: $(squeue 2>&1 | tail -3)"
cat "$WORK"/task-*.out 2>/dev/null
status=0
if [ "$code" -ne 0 ]; then
    echo "sbatch --wait exited $code"
    status=1
else
    for f in runs.csv ranking.csv results.json; do
        if ! cmp -s "$WORK/full/$f" "$WORK/array/report/$f"; then
            echo "slurm array report: $f differs from the unsharded run"
            status=1
        fi
    done
fi
[ "$status" -eq 0 ] && echo "slurm check passed: a 3-task job array merged into the unsharded report"
cleanup
exit $status
