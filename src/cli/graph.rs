//! `hpdc graph` (shared/design/cli.md): the skill dependency graph (and the
//! hierarchy of composite skills, e.g. from `--skills`) as Graphviz DOT.

use super::args::{Diagnostics, SourceArgs};
use super::error::CliError;
use super::load::{self, Purpose};
use super::out;
use std::path::PathBuf;

/// Arguments of `hpdc graph`.
#[derive(clap::Args, Debug)]
#[command(after_help = "Examples:
  hpdc graph examples/crafting.hpd | dot -Tsvg > crafting.svg
  hpdc graph examples/crafting.hpd --skills examples/crafting-expert.hpd

Nodes are primitive skills (bold: achieves a curriculum goal; double border:
the test goal); an edge is a condition literal, from the skill that achieves
it to the skill that needs it. With composites (written, or from --skills),
each is a dashed cluster holding its plan, every step joined by a dashed
edge to the skill it uses, and a legend says so.")]
pub struct Args {
    /// The domain file.
    pub file: PathBuf,
    /// Skill libraries whose composites are drawn as clusters; repeatable.
    #[arg(long = "skills", value_name = "LIB")]
    pub skills: Vec<PathBuf>,
    #[command(flatten)]
    pub diagnostics: Diagnostics,
    #[command(flatten)]
    pub source: SourceArgs,
}

pub fn run(a: Args) -> Result<(), CliError> {
    let input = load::load(&a.file, &a.skills, &a.source, &a.diagnostics, Purpose::Read)?;
    out::stdout(&crate::plan::graph::to_dot(&input.domain))
}
