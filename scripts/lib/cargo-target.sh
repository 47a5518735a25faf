# Sourced by the scripts in scripts/ and by .ci/run: where cargo puts its builds, asked of cargo
# rather than guessed (CARGO_TARGET_DIR, a `build.target-dir` in a cargo config, or a workspace
# elsewhere all move it away from ./target; issue 23).
#
#   cargo_target_dir                 → prints the target directory (absolute)
#   cargo_bin PROFILE [cargo args…]  → prints the path of the cablesweep executable of PROFILE
#                                      (dev, release, test, …), building it if it is missing;
#                                      exits 1 naming the path if it cannot be found or built.
# Both run in the current directory's cargo project.

cargo_target_dir() {
    local meta dir
    meta=$(cargo metadata --format-version 1 --no-deps 2>/dev/null) || {
        echo "cargo-target: 'cargo metadata' failed in $PWD" >&2
        return 1
    }
    # "target_directory":"/abs/path" — cargo writes it as a JSON string; paths with a quote or
    # a backslash in them are not supported (and refused here rather than mangled).
    dir=$(printf '%s' "$meta" | sed -n 's/.*"target_directory":"\([^"\\]*\)".*/\1/p')
    if [ -z "$dir" ]; then
        echo "cargo-target: no target_directory in cargo metadata (run in $PWD)" >&2
        return 1
    fi
    printf '%s\n' "$dir"
}

# The output folder of a profile: dev and test builds land in debug/, others in their own name.
cargo_profile_dir() {
    case "$1" in
    dev | test) echo debug ;;
    bench) echo release ;;
    *) echo "$1" ;;
    esac
}

cargo_bin() {
    local profile=${1:-dev}
    shift || true
    local target bin out
    target=$(cargo_target_dir) || return 1
    bin="$target/$(cargo_profile_dir "$profile")/cablesweep"
    if [ ! -x "$bin" ]; then
        echo "cargo-target: $bin is missing; building it (cargo build --profile $profile)" >&2
        # cargo names the executable it made in its JSON messages; with a --target triple it is
        # not under $target/<profile>/, so take it from there.
        out=$(cargo build --profile "$profile" --bin cablesweep --message-format=json-render-diagnostics "$@") || {
            echo "cargo-target: cargo build --profile $profile --bin cablesweep failed" >&2
            return 1
        }
        bin=$(printf '%s\n' "$out" | sed -n 's/.*"executable":"\([^"\\]*\/cablesweep\)".*/\1/p' | tail -n 1)
        if [ -z "$bin" ] || [ ! -x "$bin" ]; then
            echo "cargo-target: cargo built no cablesweep executable (looked in $target/$(cargo_profile_dir "$profile")/ and in cargo's messages)" >&2
            return 1
        fi
    fi
    printf '%s\n' "$bin"
}
