//! `hpdc explain` (shared/design/cli.md): "what do I need for GOAL?" — the
//! chain of conditions from the start state, from known conditions (or a
//! library's beliefs).

use super::args::{Diagnostics, SourceArgs};
use super::error::CliError;
use super::load::{self, Purpose};
use super::out;
use std::path::PathBuf;

/// Arguments of `hpdc explain`.
#[derive(clap::Args, Debug)]
#[command(after_help = "Examples:
  hpdc explain examples/crafting.hpd stone_pickaxe
  hpdc explain examples/drawer.hpd 'drawer_closed & pen_in_drawer'")]
pub struct Args {
    /// The domain file.
    pub file: PathBuf,
    /// The goal to explain, e.g. `stone_pickaxe` or `a & !b`.
    pub goal: String,
    /// Skill libraries (their beliefs about conditions count); repeatable.
    #[arg(long = "skills", value_name = "LIB")]
    pub skills: Vec<PathBuf>,
    #[command(flatten)]
    pub diagnostics: Diagnostics,
    #[command(flatten)]
    pub source: SourceArgs,
}

pub fn run(a: Args) -> Result<(), CliError> {
    let mut input = load::load(&a.file, &a.skills, &a.source, &a.diagnostics, Purpose::Read)?;
    let (goal, source) = load::goal(&mut input, Some(&a.goal))?;
    // What an unreachable goal needs has no answer: say why instead.
    load::check_reachable(&input, &goal, &source)?;
    out::stdout(&crate::plan::explain::explain(&input.domain, &goal))
}
