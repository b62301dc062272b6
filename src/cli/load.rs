//! Loading glue every command that reads a domain shares (`run`, `plan`,
//! `explain`, `graph`, `lower`): load a file with its `--skills`
//! libraries, read a `--goal`, refuse a goal no skill can reach or a
//! domain the simulator cannot run, and refuse an output path that is one
//! of the inputs.
//!
//! What it is for: turning each of those failures into a diagnostic that
//! points into the file or the `--goal` text (code, span, help), so that
//! every command reports them as `hpdc check` does, in both message
//! formats.
//!
//! What it must never do: print (errors are returned; warnings go through
//! `out`), or read a file the loader did not.

use super::error::CliError;
use super::out;
use crate::check::{codes, Diagnostic, Diagnostics, FileId, MessageFormat, SourceMap};
use crate::ir::{Cube, Domain, Precondition, SkillKind};
use crate::lower::Failure;
use crate::outfile::{self, Destination};
use crate::syntax::ast::{ItemKind, Span};
use std::path::{Path, PathBuf};

/// A domain as the commands use it: the IR and every source read for it.
#[derive(Debug)]
pub struct Input {
    pub domain: Domain,
    pub sources: SourceMap,
    /// The file named on the command line.
    pub root: FileId,
}

/// Load `file` with its `--skills` libraries. Errors are diagnostics;
/// warnings are printed (not with `--quiet`).
pub fn load(file: &Path, skills: &[PathBuf], format: MessageFormat) -> Result<Input, CliError> {
    let loaded = crate::lower::load(file, skills).map_err(CliError::diagnostics)?;
    out::warnings(&loaded.warnings.0, &loaded.sources, format)?;
    let root = loaded.sources.find(file).unwrap_or(FileId(0));
    Ok(Input {
        domain: loaded.domain,
        sources: loaded.sources,
        root,
    })
}

/// One error diagnostic with the sources it points into.
fn failure(sources: &SourceMap, d: Diagnostic) -> CliError {
    let mut diagnostics = Diagnostics::new();
    diagnostics.push(d);
    CliError::diagnostics(Failure {
        diagnostics,
        sources: sources.clone(),
    })
}

/// The first item of `file` that `pick` accepts, by its span.
fn find_item(
    sources: &SourceMap,
    file: FileId,
    pick: impl Fn(&ItemKind) -> Option<Span>,
) -> Option<Span> {
    let parsed = crate::syntax::parse(&sources.get(file).text);
    parsed.file.items.iter().find_map(|i| pick(&i.kind))
}

/// Where a goal came from, for its diagnostics.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum GoalSource {
    /// The file's `goal` item.
    File,
    /// A `--goal` argument (a source of its own, named `--goal`).
    Argument(FileId),
}

/// The goal from `--goal` (a diagnostic when it names an unknown variable
/// or is written wrongly), else the file's goal.
pub fn goal(input: &mut Input, goal: Option<&str>) -> Result<(Cube, GoalSource), CliError> {
    match goal {
        Some(text) => {
            let cube =
                crate::lower::parse_goal(&input.domain, text).map_err(CliError::diagnostics)?;
            let id = input.sources.add_virtual("--goal", text);
            Ok((cube, GoalSource::Argument(id)))
        }
        None => match &input.domain.goal {
            Some(g) => Ok((g.clone(), GoalSource::File)),
            None => {
                let span = find_item(&input.sources, input.root, |k| match k {
                    ItemKind::Domain(name) => Some(name.span),
                    _ => None,
                })
                .unwrap_or(Span::new(0, 0));
                Err(failure(
                    &input.sources,
                    Diagnostic::error(
                        codes::NO_GOAL,
                        input.root,
                        span,
                        format!(
                            "`{}` has no `goal`, and no --goal was given",
                            input.domain.name
                        ),
                    )
                    .with_label("this domain has no `goal` item")
                    .with_help("add `goal LITERALS` to the file, or give one with --goal"),
                ))
            }
        },
    }
}

/// Refuse a goal no sequence of skills can reach from the start state
/// (relaxed reachability), before an episode is run.
pub fn check_reachable(input: &Input, goal: &Cube, source: GoalSource) -> Result<(), CliError> {
    let domain = &input.domain;
    let missing = crate::plan::explain::unreachable_literals(domain, &domain.start, goal);
    if missing.is_empty() {
        return Ok(());
    }
    let names: Vec<String> = missing
        .iter()
        .map(|&(v, val)| {
            if val {
                format!("`{}`", domain.vars[v])
            } else {
                format!("`!{}`", domain.vars[v])
            }
        })
        .collect();
    let (file, span) = match source {
        GoalSource::Argument(id) => (id, Span::new(0, input.sources.get(id).text.len())),
        GoalSource::File => (
            input.root,
            find_item(&input.sources, input.root, |k| match k {
                ItemKind::Goal(g) => Some(g.span),
                _ => None,
            })
            .unwrap_or(Span::new(0, 0)),
        ),
    };
    Err(failure(
        &input.sources,
        Diagnostic::error(
            codes::UNREACHABLE_GOAL,
            file,
            span,
            format!(
                "the goal `{}` cannot be reached from the start state: no sequence of skills \
                 makes {} hold",
                domain.cube_to_string(goal),
                names.join(", ")
            ),
        )
        .with_label("unreachable")
        .with_help("`hpdc explain` shows what each skill needs"),
    ))
}

/// Refuse a domain the simulator cannot run: a primitive with `pre ?`.
pub fn check_simulable(input: &Input) -> Result<(), CliError> {
    let unknown = input.domain.skills.iter().find(
        |s| matches!(&s.kind, SkillKind::Primitive(p) if matches!(p.pre, Precondition::Unknown)),
    );
    let Some(skill) = unknown else {
        return Ok(());
    };
    let found = input.sources.ids().find_map(|f| {
        find_item(&input.sources, f, |k| match k {
            ItemKind::Skill(s) if s.name.name == skill.name => Some(s.name.span),
            _ => None,
        })
        .map(|span| (f, span))
    });
    let (file, span) = found.unwrap_or((input.root, Span::new(0, 0)));
    Err(failure(
        &input.sources,
        Diagnostic::error(
            codes::UNKNOWN_PRECONDITION,
            file,
            span,
            format!(
                "skill `{}` has `pre ?`: the simulator has no truth for when it succeeds",
                skill.name
            ),
        )
        .with_label("its precondition is unknown")
        .with_help("write its precondition (or `pre none`) to simulate it"),
    ))
}

/// Every file the input was read from.
pub fn input_paths(input: &Input) -> Vec<PathBuf> {
    input
        .sources
        .ids()
        .filter_map(|f| input.sources.get(f).path.clone())
        .collect()
}

/// Check an output path (`--export`, `-o`) before any work: refuse one
/// that is an input (compared as canonical paths, so links and `./`
/// count) and one [`outfile::write`] would refuse. Usage errors: nothing
/// is written.
pub fn check_output(flag: &str, path: &Path, inputs: &[PathBuf]) -> Result<Destination, CliError> {
    let out = outfile::canonical(path);
    for input in inputs {
        if out.is_some() && out == outfile::canonical(input) {
            return Err(CliError::usage(format!(
                "{flag} {} would overwrite the input `{}`; nothing was written\n  \
                 help: write the output to another file",
                path.display(),
                input.display()
            )));
        }
    }
    outfile::check(path).map_err(|e| {
        CliError::usage(format!(
            "{flag} {}: {e}; nothing was written\n  help: {}",
            path.display(),
            e.help()
        ))
    })
}
