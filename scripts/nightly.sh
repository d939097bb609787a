#!/usr/bin/env bash
# Nightly rerun: every study in studies/ against the current model and
# parameters, each report diffed against the last accepted one in
# reports/accepted/<study>. Exit 0 when nothing moved beyond REL_TOL
# (default 0.01), 1 when something did, 2 when a study could not run.
#
#   scripts/nightly.sh                 # rerun and compare
#   scripts/nightly.sh --accept        # rerun and accept tonight's reports
#
# Runs interrupted during the night resume from tonight's cache
# (reports/.cache-YYYY-MM-DD); every night starts from a fresh cache, so a
# code change is always recomputed.
set -uo pipefail
cd "$(dirname "$0")/.."
cargo build --release --quiet || exit 2
BIN=target/release/mitigate
TOL=${REL_TOL:-0.01}
CACHE="reports/.cache-$(date +%F)"
status=0
for study in studies/*.ron; do
    stem=$(basename "$study" .ron)
    code=0
    "$BIN" run "$study" --quiet --out "reports/$stem" --cache "$CACHE" || code=$?
    if [ "$code" -ne 0 ] && [ "$code" -ne 3 ]; then
        echo "$stem: run failed (exit $code)"
        status=2
        continue
    fi
    if [ "${1:-}" = "--accept" ]; then
        rm -rf "reports/accepted/$stem"
        mkdir -p reports/accepted
        cp -r "reports/$stem" "reports/accepted/$stem"
        echo "$stem: accepted"
    elif [ -d "reports/accepted/$stem" ]; then
        "$BIN" diff "reports/$stem" "reports/accepted/$stem" --rel-tol "$TOL" || { [ "$status" -eq 0 ] && status=1; }
    else
        echo "$stem: no accepted report yet (scripts/nightly.sh --accept)"
    fi
done
exit $status
