//! Loading glue every command that reads a domain shares (`run`, `plan`,
//! `explain`, `graph`, `lower`, `env`): load a file with its `--skills`
//! libraries and the loader's options (`--root`, `--allow-outside-root`),
//! read a `--goal`, refuse a goal no skill can reach (`check::reach`) or a
//! domain the built-in simulator cannot run (`check::needs_env`), and
//! refuse an output path that is one of the inputs.
//!
//! What it is for: turning each of those failures into a diagnostic that
//! points into the file or the `--goal` text (code, span, help), so that
//! every command reports them as `hpdc check` does, in both message
//! formats, through the one error type.
//!
//! What it must never do: print (errors are returned; warnings go through
//! `out`), or read a file the loader did not.

use super::args::{Diagnostics, SourceArgs};
use super::error::CliError;
use super::out;
use crate::check::{codes, Diagnostic, FileId, SourceMap};
use crate::ir::{Cube, Domain};
use crate::lower::{Failure, Loaded};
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

/// What the domain is loaded for.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Purpose {
    /// Reading it (`explain`, `graph`, `lower`), or running it in an
    /// external environment (`run --env`), which is the truth for `pre ?`.
    Read,
    /// Running it in the built-in simulator (`run`, `plan`, `env`): a
    /// primitive with `pre ?` is `hpd::unknown_condition_needs_env`
    /// (`lower::Loaded::for_simulation`).
    Simulate,
}

/// Load `file` with its `--skills` libraries and the loader's options
/// (`source`). Errors are diagnostics; warnings are printed as
/// `diagnostics` says (not with `--quiet`).
pub fn load(
    file: &Path,
    skills: &[PathBuf],
    source: &SourceArgs,
    diagnostics: &Diagnostics,
    purpose: Purpose,
) -> Result<Input, CliError> {
    let mut loaded =
        crate::lower::load_with(file, skills, &source.options()).map_err(CliError::diagnostics)?;
    if purpose == Purpose::Simulate {
        loaded = loaded.for_simulation().map_err(CliError::diagnostics)?;
    }
    let Loaded {
        domain,
        warnings: found,
        sources,
        ..
    } = loaded;
    out::warnings(&diagnostics.emitter(), &found.0, &sources)?;
    let root = sources.find(file).unwrap_or(FileId(0));
    Ok(Input {
        domain,
        sources,
        root,
    })
}

/// One error diagnostic with the sources it points into.
fn failure(sources: &SourceMap, d: Diagnostic) -> CliError {
    CliError::diagnostics(Failure {
        diagnostics: crate::check::Diagnostics(vec![d]),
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
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum GoalSource {
    /// The file's `goal` item.
    File,
    /// A goal argument (`--goal`, `explain`'s GOAL): a source of its own,
    /// named `--goal`, and each literal's span in it.
    Argument {
        file: FileId,
        literals: crate::lower::WrittenGoal,
    },
}

/// The goal from `--goal` (a diagnostic when it names an unknown variable
/// or is written wrongly), else the file's goal (`hpd::no_goal` when there
/// is none).
pub fn goal(input: &mut Input, goal: Option<&str>) -> Result<(Cube, GoalSource), CliError> {
    match goal {
        Some(text) => {
            let literals = crate::lower::parse_goal_literals(&input.domain, text)
                .map_err(CliError::diagnostics)?;
            let cube =
                Cube::from_literals(input.domain.num_vars(), literals.iter().map(|&(l, _)| l));
            let file = input.sources.add_virtual("--goal", text);
            Ok((cube, GoalSource::Argument { file, literals }))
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
/// (`check::reach`, the test `hpdc check` applies to the file's goals),
/// before an episode is run. A goal argument's report points at the
/// literal as typed.
pub fn check_reachable(input: &Input, goal: &Cube, source: &GoalSource) -> Result<(), CliError> {
    use crate::check::lints::unreachable_goal;
    match source {
        GoalSource::Argument { file, literals } => {
            let text = &input.sources.get(*file).text;
            match unreachable_goal::for_written_goal(&input.domain, goal, *file, text, literals) {
                None => Ok(()),
                Some(d) => Err(failure(&input.sources, d)),
            }
        }
        // `check` refuses a file whose goal is unreachable, so this holds
        // already; asked again, the report points at the goal written back.
        GoalSource::File => match unreachable_goal::for_domain(&input.domain, goal) {
            None => Ok(()),
            Some((sources, diagnostics)) => Err(CliError::diagnostics(Failure {
                diagnostics,
                sources,
            })),
        },
    }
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
