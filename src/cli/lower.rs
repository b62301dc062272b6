//! `hpdc lower` (shared/design/cli.md).

/// Arguments of `hpdc lower`.
#[derive(clap::Args, Debug)]
pub struct Args {
    /// Input files.
    pub files: Vec<std::path::PathBuf>,
}

pub fn run(_args: Args) -> u8 {
    super::usage_error("`hpdc lower` is not built yet")
}
