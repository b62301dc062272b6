//! `hpdc gen` (shared/design/cli.md).

/// Arguments of `hpdc gen`.
#[derive(clap::Args, Debug)]
pub struct Args {
    /// Input files.
    pub files: Vec<std::path::PathBuf>,
}

pub fn run(_args: Args) -> u8 {
    super::usage_error("`hpdc gen` is not built yet")
}
