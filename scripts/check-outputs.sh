#!/usr/bin/env bash
# Every output of the shipped scenarios and sweeps, byte for byte, of HEAD against a baseline
# commit (issue 19: a restructure must not change a byte). Builds both release binaries (the
# baseline in a temporary git worktree sharing this target directory, so only the crate itself
# is rebuilt), then runs with each, on the CPU and one thread:
#   - `run` of every scenario in scenarios/ (every *.toml but the *.sweep.toml);
#   - `sweep` of every scenarios/*.sweep.toml with --samples N (the first N rows), then
#     `report` on its directory, and `design` of each sweep that has a [design_search];
# and compares every file they write (CSV, JSON, Parquet, PNG, Markdown, TOML) by `cmp`.
#
# Wall-clock figures are not outputs: JSON files are compared with the keys `wall_s`,
# `started_unix_s` and `updated_unix_s` removed (summary.json, manifest.json), Markdown and
# HTML with their "wall time X s" made "wall time … s" (report.md, report.html), everything
# else as written. HEAD's set is run twice first: a file that differs between two runs of
# the same binary is reported as not deterministic and left out of the comparison (none is,
# today).
#
#   scripts/check-outputs.sh [BASE_REV]      # default: git merge-base HEAD main
#
# Environment: CABLESWEEP_CHECK_SAMPLES (rows per sweep, default 8). Prints one PASS / FAIL /
# ONLY-IN line per file and exits 1 if any file differs or is missing on one side.
set -euo pipefail
cd "$(dirname "$0")/.."
BASE_REV="${1:-$(git merge-base HEAD main)}"
SAMPLES="${CABLESWEEP_CHECK_SAMPLES:-8}"
BASE_HASH="$(git rev-parse --verify "$BASE_REV^{commit}")"

if [ -f scripts/lib/cargo-target.sh ]; then
    # shellcheck source=/dev/null
    . scripts/lib/cargo-target.sh
else
    cargo_target_dir() {
        cargo metadata --format-version 1 --no-deps |
            sed -n 's/.*"target_directory":"\([^"\\]*\)".*/\1/p'
    }
fi
TARGET="$(cargo_target_dir)"
[ -n "$TARGET" ] || { echo "check-outputs: no cargo target directory" >&2; exit 1; }
WORK="$TARGET/check-outputs"
mkdir -p "$WORK"

echo "== check-outputs: build HEAD (release)"
cargo build --release --quiet --bin cablesweep
cp "$TARGET/release/cablesweep" "$WORK/cablesweep-head"

base_bin="$WORK/cablesweep-${BASE_HASH:0:12}"
if [ ! -x "$base_bin" ]; then
    echo "== check-outputs: build ${BASE_HASH:0:12} (release, temporary worktree)"
    wt="$(mktemp -d)"
    git worktree add --quiet --detach "$wt" "$BASE_HASH"
    (cd "$wt" && CARGO_TARGET_DIR="$TARGET" cargo build --release --quiet --bin cablesweep)
    cp "$TARGET/release/cablesweep" "$base_bin"
    git worktree remove --force "$wt"
    # leave target/release with HEAD's binary, as a plain build would
    cargo build --release --quiet --bin cablesweep
fi

run_all() { # binary out-dir → every output under out-dir
    local bin=$1 out=$2 f name
    rm -rf "$out" "$out.log"
    mkdir -p "$out"
    for f in scenarios/*.toml; do
        case "$f" in *.sweep.toml) continue ;; esac
        name=$(basename "$f" .toml)
        "$bin" run "$f" --out "$out/run-$name" --backend cpu --quiet >"$out/run-$name.stdout" \
            2>>"$out.log"
    done
    for f in scenarios/*.sweep.toml; do
        name=$(basename "$f" .sweep.toml)
        "$bin" sweep "$f" --out "$out/sweep-$name" --backend cpu --threads 1 \
            --samples "$SAMPLES" --quiet >>"$out.log" 2>&1
        "$bin" report "$out/sweep-$name" >>"$out.log" 2>&1
        if grep -q '^\[design_search\]' "$f"; then
            "$bin" design "$f" --out "$out/design-$name" --backend cpu --threads 1 \
                --samples "$SAMPLES" --quiet >>"$out.log" 2>&1
        fi
    done
}

normalised() { # file → its bytes, JSON without wall-clock keys
    case "$1" in
    *.json)
        python3 - "$1" <<'EOF'
import json, sys
CLOCK = {"wall_s", "started_unix_s", "updated_unix_s"}
def strip(v):
    if isinstance(v, dict):
        return {k: strip(x) for k, x in v.items() if k not in CLOCK}
    if isinstance(v, list):
        return [strip(x) for x in v]
    return v
json.dump(strip(json.load(open(sys.argv[1]))), sys.stdout, indent=1, sort_keys=False)
EOF
        ;;
    *.md | *.html) sed -E 's/wall time [0-9.]+ s/wall time … s/g' "$1" ;;
    *) cat "$1" ;;
    esac
}

same() { # file-a file-b → status 0 when equal (after normalising)
    cmp -s <(normalised "$1") <(normalised "$2")
}

t0=$(date +%s)
echo "== check-outputs: HEAD twice (determinism), then ${BASE_HASH:0:12}; --samples $SAMPLES"
run_all "$WORK/cablesweep-head" "$WORK/head"
run_all "$WORK/cablesweep-head" "$WORK/head-again"
run_all "$base_bin" "$WORK/base"
echo "   (ran in $(($(date +%s) - t0)) s)"

fail=0
pass=0
skipped=0
cd "$WORK"
while IFS= read -r rel; do
    if [ ! -e "base/$rel" ]; then
        echo "ONLY-IN-HEAD $rel"
        fail=$((fail + 1))
    elif [ ! -e "head-again/$rel" ] || ! same "head/$rel" "head-again/$rel"; then
        echo "NOT-DETERMINISTIC (left out) $rel"
        skipped=$((skipped + 1))
    elif same "base/$rel" "head/$rel"; then
        echo "PASS $rel"
        pass=$((pass + 1))
    else
        echo "FAIL $rel"
        fail=$((fail + 1))
    fi
done < <(cd head && find . -type f | sed 's|^\./||' | sort)
while IFS= read -r rel; do
    if [ ! -e "head/$rel" ]; then
        echo "ONLY-IN-BASE $rel"
        fail=$((fail + 1))
    fi
done < <(cd base && find . -type f | sed 's|^\./||' | sort)

echo "== check-outputs: $pass identical, $fail differing or missing, $skipped not deterministic" \
    "(HEAD $(git -C "$OLDPWD" rev-parse --short HEAD) vs ${BASE_HASH:0:12})"
[ "$fail" -eq 0 ]
