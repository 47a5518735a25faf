#!/usr/bin/env bash
# GPU throughput of the simulate kernel beside the rayon CPU backend on paper-example
# deployments, in one command (issue 8 item 6): builds (release), runs the GPU tests with the
# adapter required, then measures 1k/10k/100k deployments and writes a markdown table to
# paste into docs/performance.md (with the card, the CPU and the date in its header).
#
#   scripts/gpu-bench.sh [sizes] [t_end_s] [limit_s]
#   e.g. scripts/gpu-bench.sh                      # 1000,10000,100000 deployments, 4 s, 1800 s
#        scripts/gpu-bench.sh 8,16 0.5 300         # a quick check (lavapipe: timings meaningless)
#
# Time limit: limit_s bounds the measurement step as a whole (`timeout`; default 1800 s); the
# CPU backend gets limit_s / (4 × number of sizes) per size and reports the rate over the
# deployments it finished in that time (column `done`); each GPU batch runs whole. The build
# and the tests come before and are not counted (a cold release build takes minutes).
# Environment: CABLESWEEP_BENCH_OUT (the table file, default <cargo's target directory>/gpu-bench/table.md),
# CABLESWEEP_BENCH_PRECISIONS (f64, f32 or f64,f32; default f64), CABLESWEEP_BENCH_SKIP_TESTS=1,
# CABLESWEEP_BENCH_PROFILE (default release; `test` reuses a debug test build for a quick check).
set -euo pipefail
cd "$(dirname "$0")/.."
SIZES="${1:-1000,10000,100000}"
T_END="${2:-4.0}"
LIMIT="${3:-1800}"
# shellcheck source=lib/cargo-target.sh
. scripts/lib/cargo-target.sh
OUT_FILE="${CABLESWEEP_BENCH_OUT:-$(cargo_target_dir)/gpu-bench/table.md}"
PROFILE="${CABLESWEEP_BENCH_PROFILE:-release}"
n_sizes=$(awk -F, '{print NF}' <<<"$SIZES")
CPU_LIMIT=$(awk -v l="$LIMIT" -v n="$n_sizes" 'BEGIN { printf "%.1f", l / (4 * n) }')
if [ -z "${XDG_RUNTIME_DIR:-}" ]; then
    XDG_RUNTIME_DIR="$(mktemp -d)"
    chmod 700 "$XDG_RUNTIME_DIR"
    export XDG_RUNTIME_DIR
fi
mkdir -p "$(dirname "$OUT_FILE")"

echo "== gpu-bench: build ($PROFILE)"
cargo build --profile "$PROFILE" --bench gpu_throughput --quiet

if [ "${CABLESWEEP_BENCH_SKIP_TESTS:-0}" != 1 ]; then
    echo "== gpu-bench: GPU tests (CABLESWEEP_REQUIRE_GPU=1)"
    CABLESWEEP_REQUIRE_GPU=1 cargo test --profile "$PROFILE" --quiet \
        --test gpu_device --test gpu_layout --test gpu_shader_validate --test gpu_math \
        --test gpu_trajectory --test gpu_dynamics --test gpu_stages --test gpu_simulate
fi

echo "== gpu-bench: throughput ($SIZES deployments, t_end $T_END s, limit $LIMIT s, CPU $CPU_LIMIT s per size)"
gpu=$(nvidia-smi --query-gpu=name,driver_version,memory.total --format=csv,noheader 2>/dev/null || echo "no nvidia-smi")
cpu=$(lscpu 2>/dev/null | sed -n 's/^Model name: *//p' | head -1)
{
    echo "GPU throughput, $(date -u +%Y-%m-%d), \`scripts/gpu-bench.sh $SIZES $T_END $LIMIT\`"
    echo "(GPU: $gpu; CPU: ${cpu:-unknown}, $(nproc) threads; profile $PROFILE; commit $(git rev-parse --short HEAD 2>/dev/null || echo '?'))"
    echo
} >"$OUT_FILE"
export CABLESWEEP_BENCH_SIZES="$SIZES" CABLESWEEP_BENCH_T_END="$T_END" CABLESWEEP_BENCH_CPU_LIMIT_S="$CPU_LIMIT"
set +e
timeout "$LIMIT" cargo bench --profile "$PROFILE" --bench gpu_throughput -- --warm-up-time 1 --measurement-time 2 \
    | tee "$OUT_FILE.log" | grep -E '^\|' >>"$OUT_FILE"
status=${PIPESTATUS[0]}
set -e
grep -E 'no GPU|gpu F|error' "$OUT_FILE.log" || true
if [ "$status" = 124 ]; then
    echo "(cut by the ${LIMIT} s limit: the rows above are the sizes that finished)" >>"$OUT_FILE"
fi
echo "== gpu-bench: table written to $OUT_FILE"
cat "$OUT_FILE"
exit "$status"
