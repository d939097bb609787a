#!/usr/bin/env bash
# Shards a mitigate study across a Slurm job array and merges the result.
#
#   sbatch --array=1-8 scripts/slurm-array.sh studies/motor-control.ron /shared/reports/motor-control
#
# Array task I of N runs `mitigate run STUDY --shard I/N` into OUT/shard-I
# (each partial report is renamed into place only when complete). The task
# that finds all N partials present merges them into OUT/report, identical
# to an unsharded run; an atomic mkdir lock makes sure only one task merges.
# Point MITIGATE at the binary on the cluster (default target/release/mitigate
# of the submit directory) and give every task the same shared OUT folder.
# A failed task can be resubmitted alone (sbatch --array=I ...): finished
# runs are taken from OUT/cache.
#SBATCH --job-name=mitigate
#SBATCH --cpus-per-task=2
#SBATCH --output=mitigate-%A_%a.out
set -euo pipefail

STUDY=${1:?usage: slurm-array.sh STUDY.ron OUT_DIR}
OUT=${2:?usage: slurm-array.sh STUDY.ron OUT_DIR}
I=${SLURM_ARRAY_TASK_ID:?not running inside a Slurm job array}
N=${SLURM_ARRAY_TASK_COUNT:?not running inside a Slurm job array}
MITIGATE=${MITIGATE:-target/release/mitigate}
THREADS=${SLURM_CPUS_PER_TASK:-1}

mkdir -p "$OUT"
code=0
"$MITIGATE" run "$STUDY" --shard "$I/$N" --out "$OUT/shard-$I" --cache "$OUT/cache" \
    --threads "$THREADS" --quiet || code=$?
# exit code 3 = some runs failed (reported in the tables): the shard is complete
if [ "$code" -ne 0 ] && [ "$code" -ne 3 ]; then
    echo "shard $I/$N failed with exit code $code" >&2
    exit "$code"
fi

present=0
for k in $(seq 1 "$N"); do
    [ -f "$OUT/shard-$k/results.json" ] && present=$((present + 1))
done
if [ "$present" -eq "$N" ] && mkdir "$OUT/.merge-lock" 2>/dev/null; then
    shards=()
    for k in $(seq 1 "$N"); do shards+=("$OUT/shard-$k"); done
    mcode=0
    "$MITIGATE" merge "${shards[@]}" --out "$OUT/report" || mcode=$?
    rmdir "$OUT/.merge-lock"
    if [ "$mcode" -ne 0 ] && [ "$mcode" -ne 3 ]; then exit "$mcode"; fi
    echo "merged $N shards into $OUT/report"
fi
