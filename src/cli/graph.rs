//! `hpdc graph` (shared/design/cli.md): the skill dependency graph (and the
//! hierarchy of composite skills, e.g. from `--skills`) as Graphviz DOT.

use super::exit;
use super::run::load_domain;
use std::path::PathBuf;

/// Arguments of `hpdc graph`.
#[derive(clap::Args, Debug)]
#[command(after_help = "Examples:
  hpdc graph examples/crafting.hpd | dot -Tsvg > crafting.svg
  hpdc graph examples/crafting.hpd --skills examples/crafting-expert.hpd")]
pub struct Args {
    /// The domain file.
    pub file: PathBuf,
    /// Skill libraries whose composites are drawn as clusters; repeatable.
    #[arg(long = "skills", value_name = "LIB")]
    pub skills: Vec<PathBuf>,
}

pub fn run(a: Args) -> u8 {
    let domain = match load_domain(&a.file, &a.skills) {
        Ok(d) => d,
        Err(code) => return code,
    };
    print!("{}", crate::plan::graph::to_dot(&domain));
    exit::OK
}
