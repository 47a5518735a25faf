#!/usr/bin/env bash
# The tolerance policy's work-precision table (issue 20 item 4): the paper example (T̄ = 4 N,
# `cablesweep run` with no scenario) and its T̄ = 40 N variant (scenarios/paper-tbar40.toml)
# at several (rtol, atol), the default's ratio atol = rtol/100 and rtol = atol, against a
# reference at rtol 1e−12, atol 1e−14, event tolerance 1e−12 s. Columns: evaluations and
# steps (T̄ = 4 N), the errors of payout start and container empty (s), of the located peaks
# (max tension at Ĉ, max tension before the emptying; relative), the T̄ = 40 N peak at Ĉ
# (relative), and the links from C and P (marked when they differ from the reference's).
#
#   scripts/tolerance-table.sh [BINARY]      # default: target/release/cablesweep
set -euo pipefail
cd "$(dirname "$0")/.."
BIN="${1:-target/release/cablesweep}"
WORK="$(mktemp -d)"
trap 'rm -rf "$WORK"' EXIT
run() { # name scenario-or-empty rtol atol event-tol
    local args=()
    [ -n "$2" ] && args+=("$2")
    "$BIN" run "${args[@]}" --out "$WORK/$1" --quiet --backend cpu \
        --set "simulation.rtol=$3" --set "simulation.atol=$4" \
        --set "simulation.event_time_tol_s=$5" >/dev/null
}
run ref4 "" 1e-12 1e-14 1e-12
run ref40 scenarios/paper-tbar40.toml 1e-12 1e-14 1e-12
CASES="1e-4:1e-6 1e-5:1e-7 1e-6:1e-8 1e-7:1e-9 1e-4:1e-4 1e-5:1e-5 1e-6:1e-6 1e-7:1e-7"
for c in $CASES; do
    r=${c%%:*} a=${c##*:}
    run "t4-$c" "" "$r" "$a" 1e-9
    run "t40-$c" scenarios/paper-tbar40.toml "$r" "$a" 1e-9
done
python3 - "$WORK" $CASES <<'PY'
import json, sys
work, cases = sys.argv[1], sys.argv[2:]
def load(name):
    j = json.load(open(f"{work}/{name}/summary.json"))
    return j.get("summary", j)
r4, r40 = load("ref4"), load("ref40")
def rel(a, b):
    return abs(a - b) / abs(b) if b else abs(a - b)
print("| rtol | atol | RHS evals | steps/rejected | payout start err s | container empty err s "
      "| peak at Ĉ err (rel.) | peak before empty err (rel.) | T̄ = 40 N peak err (rel.) | links C/P |")
print("|---|---|---:|---|---|---|---|---|---|---|")
for c in cases:
    r, a = c.split(":")
    s, s40 = load(f"t4-{c}"), load(f"t40-{c}")
    links = f"{s['links_c']}/{s['links_p']}"
    if (s["links_c"], s["links_p"]) != (r4["links_c"], r4["links_p"]):
        links += f" (ref {r4['links_c']}/{r4['links_p']})"
    print(f"| {r} | {a} | {s['rhs_evals']} | {s['steps']}/{s['rejected_steps']} "
          f"| {abs(s['payout_start_s'] - r4['payout_start_s']):.1e} "
          f"| {abs(s['container_empty_s'] - r4['container_empty_s']):.1e} "
          f"| {rel(s['max_tension_c_n'], r4['max_tension_c_n']):.1e} "
          f"| {rel(s['max_tension_before_empty_n'], r4['max_tension_before_empty_n']):.1e} "
          f"| {rel(s40['max_tension_c_n'], r40['max_tension_c_n']):.1e} | {links} |")
PY
