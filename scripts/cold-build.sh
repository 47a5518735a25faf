#!/usr/bin/env bash
# The README's first command cold, as a new user meets it: a fresh clone of REV (default
# HEAD) with an empty target dir and an empty cargo home (no registry cache: every crate is
# downloaded from crates.io and compiled), `cargo run --release -- run --out out/paper`
# timed by /usr/bin/time. Prints the load, the wall seconds and the CPU seconds (user + sys,
# which other work on the machine disturbs far less than the wall clock).
#
#   scripts/cold-build.sh [REV]       e.g. scripts/cold-build.sh main
#
# TIMINGS=DIR also writes cargo's per-crate timings (cargo-timing.html) into DIR.
# CARGO_BUILD_JOBS is passed through (unset: cargo uses every core). Needs git, cargo (rustup
# is fine: the toolchain comes from RUSTUP_HOME, not CARGO_HOME), /usr/bin/time and network.
set -euo pipefail
rev=${1:-HEAD}
repo=$(git rev-parse --show-toplevel)
commit=$(git -C "$repo" rev-parse --verify "$rev^{commit}")
work=$(mktemp -d "${TMPDIR:-/tmp}/cold-build.XXXXXX")
trap 'rm -rf "$work"' EXIT
git clone --quiet --no-local --no-checkout "$repo" "$work/src"
git -C "$work/src" checkout --quiet --detach "$commit"
mkdir "$work/cargo-home"
# the user's cargo configuration (mirrors, proxies), never its caches
cp "${CARGO_HOME:-$HOME/.cargo}"/config* "$work/cargo-home/" 2>/dev/null || true
export RUSTUP_HOME=${RUSTUP_HOME:-$HOME/.rustup}
toolchain=$(rustc --version)
cargo=$(command -v cargo)
cd "$work/src"
echo "cold build of $commit with $toolchain, CARGO_BUILD_JOBS=${CARGO_BUILD_JOBS:-all $(nproc) cores}"
echo "load before: $(uptime)"
env -u CARGO_TARGET_DIR CARGO_HOME="$work/cargo-home" \
    /usr/bin/time -v -o "$work/time.txt" "$cargo" run --release ${TIMINGS:+--timings} -- run --out out/paper \
    >"$work/build.log" 2>&1 || { tail -40 "$work/build.log"; exit 1; }
echo "load after:  $(uptime)"
if [ -n "${TIMINGS:-}" ]; then mkdir -p "$TIMINGS" && cp target/cargo-timings/cargo-timing.html "$TIMINGS/"; fi
test -s out/paper/summary.json || { echo "no out/paper/summary.json"; exit 1; }
awk -F': ' '
  /User time/ {u = $2} /System time/ {s = $2} /Maximum resident/ {m = $2}
  /Elapsed \(wall clock\)/ {
    n = split($2, p, ":"); w = 0; for (i = 1; i <= n; i++) w = w * 60 + p[i] }
  END { printf "wall %.1f s, CPU %.1f s (user %.1f + sys %.1f), peak RSS %.0f MB\n",
        w, u + s, u, s, m / 1024 }' "$work/time.txt"
echo "crates downloaded: $(find "$work/cargo-home/registry/cache" -name '*.crate' | wc -l)," \
     "compiled: $(grep -c '^ *Compiling' "$work/build.log")"
