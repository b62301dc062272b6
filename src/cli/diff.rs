//! `hpdc diff OLD NEW` (shared/design/cli.md): the semantic difference of
//! two libraries or two domains (`crate::diff`), as human text (coloured
//! on a terminal unless NO_COLOR), `--format markdown` or `--json`.
//!
//! What it must never do: exit 1 for anything but a semantic difference
//! (errors are 2, as diff(1) has it), or print a partial diff after an
//! error.

use super::args::{Diagnostics, SourceArgs};
use super::error::CliError;
use super::out;
use crate::diff::{self, render, Side};
use std::path::{Path, PathBuf};

/// Arguments of `hpdc diff`.
#[derive(clap::Args, Debug)]
#[command(after_help = "\
Examples:
  hpdc diff old-skills.hpd new-skills.hpd
  hpdc diff --format markdown main.hpd branch.hpd > comment.md
  hpdc diff --json a.hpd b.hpd | jq .differs

Exit status: 0 no semantic change, 1 something changed, 2 trouble (a file
that does not load: its diagnostics are printed).")]
pub struct Args {
    /// The old library or domain.
    pub old: PathBuf,
    /// The new library or domain.
    pub new: PathBuf,
    /// Output form.
    #[arg(long, value_enum, default_value_t = Format::Human, conflicts_with = "json")]
    pub format: Format,
    /// Print one JSON object (the same as --format json).
    #[arg(long)]
    pub json: bool,
    /// Name the files in the output as given here instead of their paths
    /// (git's diff driver passes temporary files).
    #[arg(long, num_args = 2, value_names = ["OLD_NAME", "NEW_NAME"])]
    pub labels: Option<Vec<String>>,
    #[command(flatten)]
    pub diagnostics: Diagnostics,
    #[command(flatten)]
    pub source: SourceArgs,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum Format {
    Human,
    Markdown,
    Json,
}

fn side(path: &Path, name: &str, source: &SourceArgs) -> Result<Side, CliError> {
    let loaded = crate::lower::load_with(path, &[], &source.options())
        .map_err(|f| CliError::Trouble(Box::new(CliError::diagnostics(f))))?;
    let sources = &loaded.sources;
    let root = sources.find(path);
    let root_text = root
        .map(|f| sources.get(f).text.to_string())
        .unwrap_or_default();
    let used = crate::syntax::parse(&root_text)
        .file
        .items
        .iter()
        .find_map(|i| match &i.kind {
            crate::syntax::ast::ItemKind::Use(u) => Some(u.path.clone()),
            _ => None,
        })
        .and_then(|u| sources.find(&path.parent().unwrap_or(Path::new("")).join(u)))
        .map(|f| sources.get(f).text.to_string());
    Ok(Side::new(name, loaded.domain, &root_text, used.as_deref()))
}

pub fn run(a: Args) -> Result<(), CliError> {
    let (old_name, new_name) = match &a.labels {
        Some(l) if l.len() == 2 => (l[0].clone(), l[1].clone()),
        _ => (a.old.display().to_string(), a.new.display().to_string()),
    };
    let old = side(&a.old, &old_name, &a.source)?;
    let new = side(&a.new, &new_name, &a.source)?;
    let report = diff::diff(&old, &new);
    let format = if a.json { Format::Json } else { a.format };
    let text = match format {
        Format::Human => render::human(&report, render::Colour(colour_wanted())),
        Format::Markdown => render::markdown(&report),
        Format::Json => render::json(&report),
    };
    out::stdout(&text)?;
    if report.has_changes() {
        Err(CliError::Differences)
    } else {
        Ok(())
    }
}

/// Colour on a terminal, never with NO_COLOR set (non-empty).
fn colour_wanted() -> bool {
    use std::io::IsTerminal as _;
    !std::env::var_os("NO_COLOR").is_some_and(|v| !v.is_empty()) && std::io::stdout().is_terminal()
}
