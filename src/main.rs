//! The `hpdc` binary: parse the command line and hand over to `cli`.
fn main() -> std::process::ExitCode {
    hpdc::cli::main()
}
