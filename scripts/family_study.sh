#!/usr/bin/env bash
# The family study of docs/family-study.md: every number on that page comes from this script.
# Five controllers, each tuned with one budget (64 trials of 8 tuning draws of wet_circles,
# TPE, seed 0) once for the mean and once for the CVaR of the worst 20 % of the draws, then
# judged with the defaults on 32 held-out draws of wet_circles and of wet_circles_shifted.
# Usage: bash scripts/family_study.sh [OUT]   (default out/family_study; about an hour on
# two cores). Tuning resumes where it stopped when run again.
set -euo pipefail
OUT=${1:-out/family_study}
WORKERS=${WORKERS:-2}
mkdir -p "$OUT"
CONTROLLERS=(paper paper_tc uncompensated no_dob kanayama_pi)
ALL=$(IFS=,; echo "${CONTROLLERS[*]}")
ok1() { local rc=$?; [ "$rc" -eq 0 ] || [ "$rc" -eq 1 ]; }  # 1: a member diverged
for stat in mean cvar:0.2; do
    tag=${stat/:/}
    for c in "${CONTROLLERS[@]}"; do
        [ -f "$OUT/$c.$tag.json" ] && continue
        resume=()
        [ -f "$OUT/$c.$tag.optuna.db" ] && resume=(--resume)
        wmr-mj tune --family wet_circles --controller "$c" --trials 64 --members 8 \
            --objective-stat "$stat" --judge-members 0 --seed 0 --workers "$WORKERS" \
            --storage "sqlite:///$OUT/$c.$tag.optuna.db" "${resume[@]}" \
            --json "$OUT/$c.$tag.json" --params-out "$OUT/$c.$tag.toml" || ok1
    done
done
for fam in wet_circles wet_circles_shifted; do
    for tag in default mean cvar0.2; do
        [ -f "$OUT/$fam.$tag.json" ] && continue
        params=()
        if [ "$tag" != default ]; then
            for c in "${CONTROLLERS[@]}"; do params+=(--params "$OUT/$c.$tag.toml"); done
        fi
        wmr-mj compare --family "$fam" --members 32 --controllers "$ALL" "${params[@]}" \
            --workers "$WORKERS" --json "$OUT/$fam.$tag.json" --report "$OUT/$fam.$tag.md" \
            --plots "$OUT/plots.$fam.$tag" --map patches.mu_min,reference.v || ok1
    done
done
echo "family study: done, in $OUT"
