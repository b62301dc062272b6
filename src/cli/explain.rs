//! `hpdc explain` (shared/design/cli.md): "what do I need for GOAL?" — the
//! chain of conditions from the start state, from known conditions (or a
//! library's beliefs).

use super::exit;
use super::run::{check_reachable, goal_of, load_domain};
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
}

pub fn run(a: Args) -> u8 {
    let domain = match load_domain(&a.file, &a.skills) {
        Ok(d) => d,
        Err(code) => return code,
    };
    let goal = match goal_of(&domain, Some(&a.goal)) {
        Ok(g) => g,
        Err(code) => return code,
    };
    if let Err(code) = check_reachable(&domain, &goal) {
        return code;
    }
    print!("{}", crate::plan::explain::explain(&domain, &goal));
    exit::OK
}
