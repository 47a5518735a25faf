#!/usr/bin/env bash
# GPU throughput of the simulate kernel vs the rayon CPU backend on paper-example deployments,
# for a machine with an NVIDIA GPU: builds release, runs 1k/10k/100k deployments, prints a
# markdown table (paste it into docs/performance.md with the card and the date).
#   scripts/gpu-bench.sh [sizes] [t_end_s]     e.g. scripts/gpu-bench.sh 1000,10000 4.0
set -euo pipefail
cd "$(dirname "$0")/.."
SIZES="${1:-1000,10000,100000}"
T_END="${2:-4.0}"
nvidia-smi --query-gpu=name,driver_version,memory.total --format=csv,noheader || true
export CABLESWEEP_BENCH_SIZES="$SIZES" CABLESWEEP_BENCH_T_END="$T_END"
cargo bench --bench gpu_throughput -- --warm-up-time 1 --measurement-time 2 2>&1 | grep -E '^\||no GPU|gpu F|error' || true
