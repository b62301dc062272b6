//! `hpdc import pddl`, `hpdc export pddl`, `hpdc export hddl`
//! (shared/design/cli.md), and `--plan-out` for `plan` and `run`.
//!
//! What it is for: glue between the command line and `crate::pddl`: read,
//! call, write through `outfile`, report through `CliError`.
//!
//! What it must never do: write a file when there were errors, or hold
//! logic `crate::pddl` should own.

use super::args::{Diagnostics, SourceArgs};
use super::error::CliError;
use super::load::{self, Purpose};
use super::out;
use crate::ir::Domain;
use crate::lower::Failure;
use crate::pddl;
use std::path::{Path, PathBuf};

/// Arguments of `hpdc import`.
#[derive(clap::Args, Debug)]
pub struct ImportArgs {
    #[command(subcommand)]
    pub format: ImportFormat,
}

#[derive(clap::Subcommand, Debug)]
pub enum ImportFormat {
    /// Ground a PDDL domain and problem into a `.hpd` domain.
    #[command(after_help = "Examples:
  hpdc import pddl gripper/domain.pddl gripper/p4.pddl -o gripper4.hpd
  hpdc import pddl domain.pddl problem.pddl --curriculum none

Supported: :strips, :typing (hierarchies, either), :negative-preconditions,
:equality, :disjunctive-preconditions, constants. Anything else is a
`pddl::unsupported_*` diagnostic at the construct. Only actions reachable
from the initial state (ignoring deletes) are grounded.")]
    Pddl(ImportPddl),
}

/// `--curriculum`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum CurriculumArg {
    /// Each goal literal alone, by relaxed planning-graph depth, then the
    /// whole goal.
    Goals,
    /// No curriculum.
    None,
}

#[derive(clap::Args, Debug)]
pub struct ImportPddl {
    /// The PDDL domain file.
    pub domain: PathBuf,
    /// The PDDL problem file.
    pub problem: PathBuf,
    /// Write the `.hpd` here (default: stdout).
    #[arg(short, long, value_name = "OUT.hpd")]
    pub output: Option<PathBuf>,
    /// The curriculum to write.
    #[arg(long, value_enum, default_value_t = CurriculumArg::Goals)]
    pub curriculum: CurriculumArg,
    #[command(flatten)]
    pub diagnostics: Diagnostics,
}

/// Arguments of `hpdc export`.
#[derive(clap::Args, Debug)]
pub struct ExportArgs {
    #[command(subcommand)]
    pub format: ExportFormat,
}

#[derive(clap::Subcommand, Debug)]
pub enum ExportFormat {
    /// Write a `.hpd` domain as PDDL: DIR/domain.pddl and DIR/problem.pddl.
    #[command(after_help = "Examples:
  hpdc export pddl examples/drawer.hpd -o out/
  hpdc export pddl examples/crafting.hpd --goal necklace -o out/

One 0-ary predicate per variable, one 0-ary action per primitive skill;
noise and fail probabilities are not expressible and are left out.")]
    Pddl(ExportPddl),
    /// Write a domain and skill library as HDDL: DIR/domain.hddl and
    /// DIR/problem.hddl.
    #[command(after_help = "Examples:
  hpdc export hddl examples/crafting.hpd --skills examples/crafting-expert.hpd -o out/

Each composite skill is a compound task with one method whose ordered
subtasks are its plan; primitives are actions.")]
    Hddl(ExportHddl),
}

#[derive(clap::Args, Debug)]
pub struct ExportPddl {
    /// The domain file.
    pub file: PathBuf,
    /// The folder to write into (created if missing).
    #[arg(short, long, value_name = "DIR", default_value = ".")]
    pub output: PathBuf,
    /// The problem's goal (default: the file's `goal`).
    #[arg(long)]
    pub goal: Option<String>,
    #[command(flatten)]
    pub diagnostics: Diagnostics,
    #[command(flatten)]
    pub source: SourceArgs,
}

#[derive(clap::Args, Debug)]
pub struct ExportHddl {
    #[command(flatten)]
    pub common: ExportPddl,
    /// The skill libraries whose composites become tasks; repeatable.
    #[arg(long = "skills", value_name = "LIB", required = true)]
    pub skills: Vec<PathBuf>,
}

impl ImportArgs {
    pub fn diagnostics(&self) -> &Diagnostics {
        match &self.format {
            ImportFormat::Pddl(a) => &a.diagnostics,
        }
    }
}

impl ExportArgs {
    pub fn diagnostics(&self) -> &Diagnostics {
        match &self.format {
            ExportFormat::Pddl(a) => &a.diagnostics,
            ExportFormat::Hddl(a) => &a.common.diagnostics,
        }
    }
}

pub fn import(a: ImportArgs) -> Result<(), CliError> {
    let ImportFormat::Pddl(a) = a.format;
    if let Some(o) = &a.output {
        load::check_output("-o", o, &[a.domain.clone(), a.problem.clone()])?;
    }
    let curriculum = match a.curriculum {
        CurriculumArg::Goals => pddl::Curriculum::Goals,
        CurriculumArg::None => pddl::Curriculum::None,
    };
    let imported = pddl::import(&a.domain, &a.problem, curriculum).map_err(|e| {
        CliError::diagnostics(Failure {
            diagnostics: e.diagnostics,
            sources: e.sources,
        })
    })?;
    match &a.output {
        None => out::stdout(&imported.hpd),
        Some(o) => {
            crate::outfile::write(o, imported.hpd.as_bytes())?;
            out::note(&format!(
                "wrote {} ({} skills, {} variables)",
                o.display(),
                imported.skills,
                imported.vars
            ))
        }
    }
}

pub fn export(a: ExportArgs) -> Result<(), CliError> {
    let (common, skills, hddl) = match &a.format {
        ExportFormat::Pddl(p) => (p, &[][..], false),
        ExportFormat::Hddl(h) => (&h.common, h.skills.as_slice(), true),
    };
    let mut input = load::load(
        &common.file,
        skills,
        &common.source,
        &common.diagnostics,
        Purpose::Read,
    )?;
    let (goal, _) = load::goal(&mut input, common.goal.as_deref())?;
    let source = common.file.display().to_string();
    let result = if hddl {
        pddl::export::to_hddl(&input.domain, &goal, &source)
    } else {
        pddl::export::to_pddl(&input.domain, &goal, &source)
    };
    let files = result.map_err(|e| {
        CliError::input(pddl::codes::CANNOT_EXPORT, e.message)
            .with_help(e.help)
            .in_file(&source)
    })?;
    let ext = if hddl { "hddl" } else { "pddl" };
    std::fs::create_dir_all(&common.output).map_err(|e| {
        CliError::usage(format!(
            "-o {}: cannot create the folder: {e}; nothing was written",
            common.output.display()
        ))
    })?;
    let inputs = load::input_paths(&input);
    let outputs = [("domain", &files.domain), ("problem", &files.problem)]
        .map(|(name, text)| (common.output.join(format!("{name}.{ext}")), text));
    // Every destination is checked before either is written, so a refusal
    // leaves the folder as it was.
    for (path, _) in &outputs {
        load::check_output("-o", path, &inputs)?;
        refuse_foreign(path)?;
    }
    for (path, text) in outputs {
        crate::outfile::write(&path, text.as_bytes())?;
        out::note(&format!("wrote {}", path.display()))?;
    }
    Ok(())
}

/// An existing file at an export's destination is replaced only when an
/// earlier export wrote it (its first line says so): a hand-written
/// `domain.pddl` in the folder is the user's work, not ours to replace.
fn refuse_foreign(path: &Path) -> Result<(), CliError> {
    use std::io::Read as _;
    let Ok(file) = std::fs::File::open(path) else {
        return Ok(());
    };
    let mut start = Vec::new();
    let _ = file
        .take(pddl::export::EXPORTED_BY.len() as u64)
        .read_to_end(&mut start);
    if start == pddl::export::EXPORTED_BY.as_bytes() {
        return Ok(());
    }
    Err(CliError::usage(format!(
        "-o {}: the file exists and was not written by `hpdc export`; nothing was written\n  \
         help: write to another folder (`-o DIR`), or move the file away first",
        path.display()
    )))
}

/// `--plan-out FILE`: the executed steps that succeeded, one `(action
/// arg...)` per line, in the PDDL's words when `source` is an imported
/// file (its `// pddl:` comments), else as `export pddl` names them.
pub fn write_plan(
    path: &Path,
    domain: &Domain,
    source: &str,
    steps: &[crate::ir::SkillId],
) -> Result<(), CliError> {
    let names = pddl::action_names(source);
    let text = pddl::plan_text(domain, steps, &names);
    crate::outfile::write(path, text.as_bytes())?;
    Ok(())
}
