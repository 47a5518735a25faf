#!/usr/bin/env bash
# The paper example, whole process (`cablesweep run --out DIR --quiet`), on one core, beside a
# baseline commit built the same way (issue 10's acceptance: ≥ 5× today's main, ≤ 50 ms), in
# one command. Builds both release binaries (the baseline in a temporary git worktree sharing
# this target directory, so only the crate itself is rebuilt), checks that their summaries
# agree (payout start and container empty within 1e-6 s, the link counts exactly), then runs
# them alternately, pinned to one core, and prints min / median wall time and the ratio.
#
#   scripts/cpu-bench.sh [baseline_rev] [runs]
#   e.g. scripts/cpu-bench.sh               # 57c4f3d (main when issue 10 was filed), 30 runs
#        scripts/cpu-bench.sh HEAD~3 10
#
# Environment: CABLESWEEP_BENCH_CORE (default 0), CABLESWEEP_BENCH_OUT (the table file,
# default <cargo's target directory>/cpu-bench/table.md). Timings are wall-clock of the whole process (start-up,
# scenario parsing, simulation, the four CSVs, summary.json and the two PNGs).
set -euo pipefail
cd "$(dirname "$0")/.."
BASE_REV="${1:-57c4f3d}"
RUNS="${2:-30}"
CORE="${CABLESWEEP_BENCH_CORE:-0}"
# shellcheck source=lib/cargo-target.sh
. scripts/lib/cargo-target.sh
TARGET="$(cargo_target_dir)"
OUT_FILE="${CABLESWEEP_BENCH_OUT:-$TARGET/cpu-bench/table.md}"
WORK="$TARGET/cpu-bench"
mkdir -p "$WORK" "$(dirname "$OUT_FILE")"

echo "== cpu-bench: build HEAD (release)"
cargo build --release --quiet --bin cablesweep
cp "$TARGET/release/cablesweep" "$WORK/cablesweep-head"

base_bin="$WORK/cablesweep-$(git rev-parse --short "$BASE_REV")"
if [ ! -x "$base_bin" ]; then
    echo "== cpu-bench: build $BASE_REV (release, temporary worktree)"
    wt="$(mktemp -d)"
    git worktree add --quiet --detach "$wt" "$BASE_REV"
    (cd "$wt" && CARGO_TARGET_DIR="$TARGET" cargo build --release --quiet --bin cablesweep)
    cp "$TARGET/release/cablesweep" "$base_bin"
    git worktree remove --force "$wt"
    # leave \$TARGET/release with HEAD's binary, as a plain build would
    cargo build --release --quiet --bin cablesweep
fi

run_once() { # bin dir → wall seconds of one whole process on $CORE
    local s e
    rm -rf "$2"
    s=$(date +%s.%N)
    taskset -c "$CORE" "$1" run --out "$2" --quiet
    e=$(date +%s.%N)
    awk -v s="$s" -v e="$e" 'BEGIN { printf "%.6f\n", e - s }'
}

echo "== cpu-bench: the two summaries agree"
run_once "$base_bin" "$WORK/out-base" >/dev/null
run_once "$WORK/cablesweep-head" "$WORK/out-head" >/dev/null
python3 - "$WORK/out-base/summary.json" "$WORK/out-head/summary.json" <<'EOF'
import json, sys
a, b = (json.load(open(p)) for p in sys.argv[1:3])
a, b = a.get("summary", a), b.get("summary", b)
bad = []
for k in ("payout_start_s", "container_empty_s"):
    if abs(a[k] - b[k]) > 1e-6:
        bad.append(f"{k}: {a[k]} vs {b[k]}")
for k in ("links_c", "links_p", "n_links_end"):
    if a[k] != b[k]:
        bad.append(f"{k}: {a[k]} vs {b[k]}")
print(f"baseline: {a['steps']} steps, {a['rhs_evals']} evaluations; "
      f"head: {b['steps']} steps, {b['rhs_evals']} evaluations")
if bad:
    sys.exit("summaries differ: " + "; ".join(bad))
EOF

echo "== cpu-bench: $RUNS runs each, alternating, core $CORE"
: >"$WORK/times-base"
: >"$WORK/times-head"
for _ in $(seq "$RUNS"); do
    run_once "$base_bin" "$WORK/out-base" >>"$WORK/times-base"
    run_once "$WORK/cablesweep-head" "$WORK/out-head" >>"$WORK/times-head"
done
stats() { sort -g "$1" | awk '{ v[NR] = $1 } END { printf "%.1f %.1f", v[1] * 1e3, v[int((NR + 1) / 2)] * 1e3 }'; }
read -r base_min base_med <<<"$(stats "$WORK/times-base")"
read -r head_min head_med <<<"$(stats "$WORK/times-head")"
ratio=$(awk -v a="$base_med" -v b="$head_med" 'BEGIN { printf "%.2f", a / b }')
cpu="$(lscpu | sed -n 's/^Model name: *//p' | head -1)"
load="$(cut -d' ' -f1-3 /proc/loadavg)"
{
    echo "Paper example, whole process (\`cablesweep run --out DIR --quiet\`), one core ($cpu),"
    echo "load $load, $(date -u +%Y-%m-%d), $RUNS runs each, alternating:"
    echo
    echo "| build | min ms | median ms |"
    echo "|---|---:|---:|"
    echo "| $BASE_REV | $base_min | $base_med |"
    echo "| $(git rev-parse --short HEAD) | $head_min | $head_med |"
    echo
    echo "Median ratio: ${ratio}×."
} | tee "$OUT_FILE"
