//! The `cablesweep` binary; see [`cablesweep::cli`] for the commands and exit codes.

fn main() -> std::process::ExitCode {
    cablesweep::cli::main()
}
