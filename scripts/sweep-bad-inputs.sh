#!/usr/bin/env bash
# Tries every bad sweep/merge input of docs/sweeps.md ("Bad input") and prints its table rows.
# Usage: scripts/sweep-bad-inputs.sh [path/to/cablesweep [repository root]]
#   without a binary, the debug cablesweep where cargo puts it (built if missing); the root
#   defaults to this script's repository.
ROOT=$(cd "${2:-$(dirname "$0")/..}" && pwd)
if [ -n "${1:-}" ]; then
  BIN=$1
else
  # shellcheck source=lib/cargo-target.sh
  . "$ROOT/scripts/lib/cargo-target.sh"
  BIN=$(cd "$ROOT" && cargo_bin dev) || exit 1
fi
case "$BIN" in /*) ;; *) BIN="$PWD/$BIN" ;; esac
[ -x "$BIN" ] || { echo "sweep-bad-inputs: $BIN is not an executable file" >&2; exit 1; }
set -- "$BIN" "$ROOT"
W=$(mktemp -d); cd $W
BASE=$(sed -e 's/^t_end_s = .*/t_end_s = 0.05/' -e '/^snapshot_times_s/d' "$ROOT"/scenarios/paper-tbar4.toml)
hdr() { printf 'samples = 2\nseed = 1\n%s\n[base]\ninline = """\n%s\n"""\n' "$1" "$BASE"; }
P='[[parameter]]
path = "environment.wind.speed_mps"
distribution = "uniform"
min = 0.0
max = 30.0'
mk() { f=$W/$1.toml; { hdr "$2"; printf '%s\n' "$3"; } > $f; echo $f; }
row() { # description, command...
  local d=$1; shift
  local err rc; rm -rf "$W/o1"
  "$@" >/dev/null 2>"$W/stderr"; rc=$?
  err=$(grep -v '^$' "$W/stderr" | grep -v "For more information" | grep -v '^Usage' | head -1)
  err=${err//|/\\|}; err=${err//$W\//}
  echo "| $d | $rc | \`\` ${err} \`\` |"
}
S() { $BIN sweep "$@" --backend cpu --quiet; }
row "unknown top-level key" S $(mk a "colour = 1" "$P") --out o1
printf 'samples = [\n' > $W/bad.toml; row "not TOML" S $W/bad.toml --out o1
row "unknown design" S $(mk b 'design = "random"' "$P") --out o1
{ printf 'seed = 1\n[base]\ninline = """\n%s\n"""\n%s\n' "$BASE" "$P"; } > $W/c.toml; row "Monte Carlo without samples" S $W/c.toml --out o1
row "samples = 0" S $(mk d '' "$P" | xargs sed -i 's/^samples = 2/samples = 0/' ; echo $W/d.toml) --out o1
row "grid axis in a Monte Carlo sweep" S $(mk e '' '[[parameter]]
path = "platform_c.tension_limit_n"
grid = [2.0, 4.0]') --out o1
row "parameter path not in the schema" S $(mk f '' '[[parameter]]
path = "platform_c.tension_limimt_n"
distribution = "uniform"
min = 1.0
max = 2.0') --out o1
row "uniform with max ≤ min" S $(mk g '' '[[parameter]]
path = "platform_c.tension_limit_n"
distribution = "uniform"
min = 2.0
max = 1.0') --out o1
row "normal with std ≤ 0" S $(mk h '' '[[parameter]]
path = "platform_c.tension_limit_n"
distribution = "normal"
mean = 4.0
std = -1.0') --out o1
row "unknown distribution" S $(mk i '' '[[parameter]]
path = "platform_c.tension_limit_n"
distribution = "gauss"
mean = 4.0') --out o1
row "choice weights of another length" S $(mk j '' '[[parameter]]
path = "platform_c.split_length_m"
distribution = "choice"
values = [0.5, 1.0]
weights = [1.0]') --out o1
row "mode add on a non-numeric value" S $(mk k '' '[[parameter]]
path = "name"
distribution = "fixed"
value = 1.0
mode = "add"') --out o1
row "a parameter given twice" S $(mk l '' "$P
$P") --out o1
printf 'samples = 2\n' > $W/m.toml; row "no [base]" S $W/m.toml --out o1
printf 'samples = 2\n[base]\npath = "nowhere.toml"\n' > $W/n.toml; row "base.path unreadable" S $W/n.toml --out o1
printf 'samples = 2\n[base]\npath = "x.toml"\ninline = "x"\n' > $W/n2.toml; row "base path and inline both" S $W/n2.toml --out o1
row "misspelt [reliability] metric" S $(mk o '[reliability]
metric = "max_tenson_n"' "$P") --out o1
row "reliability.confidence outside (0, 1)" S $(mk p '[reliability]
confidence = 1.5' "$P") --out o1
row "report.heatmap_x not a grid axis" S $(mk q '[report]
heatmap_x = "platform_c.tension_limit_n"' "$P") --out o1
G=$(mk r '' "$P")
row "--threads 0" S $G --out o1 --threads 0
row "--samples 0" S $G --out o1 --samples 0
row "--samples above the file's samples" S $G --out o1 --samples 5
row "--samples on a Latin hypercube" S $(mk s 'design = "latin-hypercube"' "$P") --out o1 --samples 1
row "--shard 2/2" S $G --out o1 --shard 2/2
row "--shard auto outside a job array" env -u SLURM_ARRAY_TASK_ID -u JOB_COMPLETION_INDEX $BIN sweep $G --out o1 --shard auto --backend cpu --quiet
row "--precision f32 on the CPU" S $G --out o1 --precision f32
S $G --out done >/dev/null 2>&1
row "existing results without --resume" S $G --out done
row "--resume with another --solver" S $G --out done --resume --solver stable
row "--resume with another --shard" S $G --out done --resume --shard 0/2
row "--resume with an edited sweep file" S $(mk t '' "$P" | xargs sed -i 's/max = 30.0/max = 31.0/'; echo $W/t.toml) --out done --resume
row "all rows invalid" S $(mk u '' '[[parameter]]
path = "platform_c.tension_limit_n"
distribution = "uniform"
min = -3.0
max = -1.0') --out o2
S $G --out s0 --shard 0/2 >/dev/null 2>&1; S $G --out s1 --shard 1/2 --solver stable >/dev/null 2>&1
row "merge of shards run with other solvers" $BIN merge s0 s1 --out m1
S $G --out s1b --shard 1/2 >/dev/null 2>&1
row "merge: a shard given twice" $BIN merge s0 s0 --out m1
row "merge: a shard missing" $BIN merge s0 --out m1
row "merge --out onto an input" $BIN merge s0 s1b --out s0
row "merge: an incomplete shard" bash -c "sed -i 's/\"complete\": true/\"complete\": false/' s1b/manifest.json; $BIN merge s0 s1b --out m1"
row "run --set of a polar wind on a vector-wind scenario (now accepted)" $BIN run --check --set environment.wind.speed_mps=2
row "run --set of an unknown path" $BIN run --check --set environment.wind.sped_mps=2
# issue 22
row "a fixed value of the wrong type" S $(mk v '' '[[parameter]]
path = "environment.wind.vector_mps"
distribution = "fixed"
value = 5.0') --out o1
printf 'x\n' > $W/afile; row "sweep --out an existing file" S $G --out afile
mkdir -p $W/m1x; row "report of a directory that is no sweep" $BIN report m1x
row "design into a sweep's directory" $BIN design $G --out done --samples 1 --backend cpu --quiet
$BIN design $G --out dz --samples 1 --backend cpu --quiet >/dev/null 2>&1
row "sweep into a design's directory" S $G --out dz
row "run: an output grid over 1 000 000 rows" $BIN run --check --set simulation.t_end_s=1e9
row "run: a negative release rate" $BIN run --check --set 'platform_p.release_rate_mps={ t_s = [0, 1], value = [0, -100] }'
row "run: Ĉ 1 000 m in 1 ms" $BIN run --check --set 'platform_c.path={ kind = "spline", t_s = [0, 1, 1.001, 4], points_m = [[0, 0, 0], [0, -4, 0], [1000, -4, 0], [1000, -16, 0]] }'
row "run --set of an integer beyond 64 bits" $BIN run --check --set simulation.max_links=99999999999999999999
printf '# Notes\nThis is some text = yes\n' > $W/notes.md; row "run of a file that is no TOML" $BIN run --check $W/notes.md
row "run: a polyline at rest under a moving Ĉ" $BIN run --check --set 'initial_cable={ kind = "polyline", points_m = [[0, 0, 0], [0, 0, 1]] }'
row "compare: the same file twice" $BIN compare $2/scenarios/paper-tbar4.toml $2/scenarios/paper-tbar4.toml --out c1 --quiet
# issue 21: importance sampling's [importance] table (analytic base: nothing to deploy)
IS() { printf 'design = "importance"\nseed = 1\n[base]\nkind = "analytic"\nfunction = "linear"\nbeta = 0.0\ncoefficients = { u1 = -1.0 }\n[importance]\nmetric = "y"\nthreshold = 3.0\n%s\n[[parameter]]\npath = "u1"\ndistribution = "normal"\nmean = 0.0\nstd = 1.0\n' "$1" > $W/is-$2.toml; echo $W/is-$2.toml; }
row "importance: samples = 0" S $(IS 'samples = 0' a) --out o1
row "importance: no samples" S $(IS '' b) --out o1
row "importance: form_step ≤ 0" S $(IS $'samples = 100\nform_step = 0.0' c) --out o1
row "importance: max_form_iterations = 0" S $(IS $'samples = 100\nmax_form_iterations = 0' d) --out o1
row "importance: an unknown metric" S $(IS 'samples = 100' e | xargs sed -i 's/^metric = "y"/metric = "x"/'; echo $W/is-e.toml) --out o1
row "importance: an unknown key" S $(IS $'samples = 100\nwobble = 1' f) --out o1
row "importance: --target other than its event" S $(IS 'samples = 100' g) --out o1 --target-cov 0.1 --target 'y>2'
rm -rf $W
