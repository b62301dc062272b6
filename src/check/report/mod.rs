//! Rendering diagnostics: miette's graphical reports for people, one JSON
//! object per line for editors and CI. This is the one renderer: `check`,
//! `fmt`, `plan`, `run`, `graph`, `bench` and the tests all report through
//! an [`Emitter`] (or the [`emit`] shorthand), so they look alike.
//!
//! What it is for: writing each diagnostic as soon as it is rendered, at
//! a cost that depends on the diagnostic (the few lines its labels touch,
//! cut around the labels on long lines: [`window`]), never on the size of
//! the file; showing at most [`DEFAULT_MAX_SHOWN`] human reports unless
//! asked for more, with a line saying how many were left out; JSON output
//! in full.
//!
//! What it must never do: panic (a column past 65,535, a closed or full
//! stderr: writes go to a handle and return `io::Result`), colour output
//! that is not a terminal, ignore `NO_COLOR`, let a control character of a
//! source line or a name reach the terminal, or change a diagnostic's order
//! (they arrive sorted).

pub mod window;

use super::diagnostic::{Diagnostic, Severity};
use super::source::{FileId, SourceMap};
use miette::{GraphicalReportHandler, GraphicalTheme, LabeledSpan};
use std::io::{IsTerminal, Write};
use window::{escape_text, Window};

/// `--message-format`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, clap::ValueEnum)]
pub enum MessageFormat {
    /// miette's graphical reports on stderr.
    #[default]
    Human,
    /// One JSON object per diagnostic per line, on stdout.
    Json,
}

/// Human reports shown by default; the rest are counted
/// (`--max-diagnostics N`, `--all-diagnostics`). JSON is never capped.
pub const DEFAULT_MAX_SHOWN: usize = 50;

/// Messages, labels and help longer than this many characters are cut
/// in human output (a goal of 100,000 literals makes a long message).
const MAX_TEXT_CHARS: usize = 2000;

/// A diagnostic bound to its source, in the shape miette renders. Labels
/// in other files than the primary one become related reports, each with
/// its own window.
#[derive(Debug)]
struct Rendered {
    code: String,
    severity: Severity,
    message: String,
    help: Option<String>,
    source: Option<Window>,
    labels: Vec<LabeledSpan>,
    related: Vec<Rendered>,
    /// Related reports are "advice" notes, not second errors.
    is_note: bool,
}

impl std::fmt::Display for Rendered {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.message)
    }
}

impl std::error::Error for Rendered {}

impl miette::Diagnostic for Rendered {
    fn code<'a>(&'a self) -> Option<Box<dyn std::fmt::Display + 'a>> {
        if self.is_note {
            None
        } else {
            Some(Box::new(&self.code))
        }
    }
    fn severity(&self) -> Option<miette::Severity> {
        Some(if self.is_note {
            miette::Severity::Advice
        } else {
            match self.severity {
                Severity::Error => miette::Severity::Error,
                Severity::Warning => miette::Severity::Warning,
            }
        })
    }
    fn help<'a>(&'a self) -> Option<Box<dyn std::fmt::Display + 'a>> {
        self.help
            .as_ref()
            .map(|h| Box::new(h) as Box<dyn std::fmt::Display>)
    }
    fn source_code(&self) -> Option<&dyn miette::SourceCode> {
        self.source.as_ref().map(|w| w as &dyn miette::SourceCode)
    }
    fn labels(&self) -> Option<Box<dyn Iterator<Item = LabeledSpan> + '_>> {
        if self.labels.is_empty() || self.source.is_none() {
            None
        } else {
            Some(Box::new(self.labels.iter().cloned()))
        }
    }
    fn related<'a>(&'a self) -> Option<Box<dyn Iterator<Item = &'a dyn miette::Diagnostic> + 'a>> {
        if self.related.is_empty() {
            None
        } else {
            Some(Box::new(
                self.related.iter().map(|r| r as &dyn miette::Diagnostic),
            ))
        }
    }
}

/// Clamp a span to the text, on character boundaries, so a bad span can
/// never make miette panic or print garbage.
fn clamp(sources: &SourceMap, file: FileId, start: usize, end: usize) -> (usize, usize) {
    let text = &sources.get(file).text;
    let fix = |mut i: usize| {
        i = i.min(text.len());
        while i > 0 && !text.is_char_boundary(i) {
            i -= 1;
        }
        i
    };
    let s = fix(start);
    let e = fix(end.max(start)).max(s);
    (s, e)
}

fn text(s: &str) -> String {
    escape_text(s, MAX_TEXT_CHARS).into_owned()
}

/// The labels of one file: (span, text, primary).
type FileLabels = Vec<((usize, usize), Option<String>, bool)>;

/// A window of `file` showing `labels`, and the labels in its offsets.
fn windowed(
    sources: &SourceMap,
    file: FileId,
    labels: &FileLabels,
) -> (Option<Window>, Vec<LabeledSpan>) {
    if labels.is_empty() {
        return (None, Vec::new());
    }
    let f = sources.get(file);
    let spans: Vec<(usize, usize)> = labels.iter().map(|l| l.0).collect();
    let (w, mapped) = Window::new(f, text(&f.name), &spans);
    let out = labels
        .iter()
        .zip(mapped)
        .filter_map(|((_, label, primary), m)| {
            let (s, e) = m?;
            let label = label.as_deref().map(text);
            Some(if *primary {
                LabeledSpan::new_primary_with_span(label, (s, e - s))
            } else {
                LabeledSpan::new_with_span(label, (s, e - s))
            })
        })
        .collect();
    (Some(w), out)
}

fn rendered(d: &Diagnostic, sources: &SourceMap) -> Rendered {
    let mut own: FileLabels = Vec::new();
    // A span-less diagnostic (a file that cannot be read) shows no snippet.
    if !(d.span.is_empty() && d.label.is_none() && sources.get(d.file).text.is_empty()) {
        own.push((
            clamp(sources, d.file, d.span.start, d.span.end),
            d.label.clone(),
            true,
        ));
    }
    // Labels in other files, grouped by file in order of first mention.
    let mut others: Vec<(FileId, FileLabels)> = Vec::new();
    for l in &d.labels {
        let entry = (
            clamp(sources, l.file, l.span.start, l.span.end),
            Some(l.message.clone()),
            false,
        );
        if l.file == d.file {
            own.push(entry);
        } else if let Some((_, v)) = others
            .iter_mut()
            .find(|(f, _)| sources.get(*f).name == sources.get(l.file).name)
        {
            v.push(entry);
        } else {
            others.push((l.file, vec![entry]));
        }
    }
    let related = others
        .into_iter()
        .map(|(file, labels)| {
            let (source, labels) = windowed(sources, file, &labels);
            Rendered {
                code: d.code.clone(),
                severity: d.severity,
                message: format!("in {}", text(&sources.get(file).name)),
                help: None,
                source,
                labels,
                related: Vec::new(),
                is_note: true,
            }
        })
        .collect();
    let (source, labels) = windowed(sources, d.file, &own);
    Rendered {
        code: text(&d.code),
        severity: d.severity,
        message: text(&d.message),
        help: d.help.as_deref().map(text),
        source,
        labels,
        related,
        is_note: false,
    }
}

/// Whether human reports may use colour: stderr is a terminal and
/// `NO_COLOR` is unset (an empty `NO_COLOR` counts as unset, as
/// no-color.org says).
pub fn colour_wanted() -> bool {
    let no_color = std::env::var_os("NO_COLOR").is_some_and(|v| !v.is_empty());
    !no_color && std::io::stderr().is_terminal()
}

/// The width human reports wrap at: `COLUMNS` if it is a number of at
/// least 40, else 100.
pub fn width_wanted() -> usize {
    std::env::var("COLUMNS")
        .ok()
        .and_then(|c| c.parse::<usize>().ok())
        .filter(|&w| w >= 40)
        .unwrap_or(100)
}

/// How many diagnostics an [`Emitter`] wrote and left out.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct Shown {
    pub errors: usize,
    pub warnings: usize,
    pub hidden_errors: usize,
    pub hidden_warnings: usize,
}

/// How diagnostics are written: the format, and for human reports the
/// colour, the width and how many are shown. One value per command run;
/// [`Emitter::write`] streams the reports to any writer.
#[derive(Debug, Clone)]
pub struct Emitter {
    pub format: MessageFormat,
    pub colour: bool,
    pub width: usize,
    /// Human reports shown at most (`None`: all). JSON ignores it.
    pub max_shown: Option<usize>,
}

impl Emitter {
    /// What a command writes to a person or a program: colour and width
    /// from the terminal and the environment, at most
    /// [`DEFAULT_MAX_SHOWN`] human reports.
    pub fn new(format: MessageFormat) -> Emitter {
        Emitter {
            format,
            colour: colour_wanted(),
            width: width_wanted(),
            max_shown: Some(DEFAULT_MAX_SHOWN),
        }
    }

    /// No colour, a fixed width, every report: what tests and logs hold,
    /// the same wherever the checkout is and whatever the terminal.
    pub fn plain(width: usize) -> Emitter {
        Emitter {
            format: MessageFormat::Human,
            colour: false,
            width,
            max_shown: None,
        }
    }

    fn handler(&self) -> GraphicalReportHandler {
        let theme = if self.colour {
            GraphicalTheme::unicode()
        } else {
            GraphicalTheme::unicode_nocolor()
        };
        GraphicalReportHandler::new_themed(theme).with_width(self.width)
    }

    /// One diagnostic as a graphical report (ends with a newline).
    pub fn render(&self, d: &Diagnostic, sources: &SourceMap) -> String {
        render_with(&self.handler(), d, sources)
    }

    /// Write `diagnostics` to `out` one at a time, each rendered just before
    /// it is written. Human: at most `max_shown`, a blank line between
    /// reports, then a line counting the ones left out. JSON: one object
    /// per line, every diagnostic.
    pub fn write(
        &self,
        out: &mut dyn Write,
        diagnostics: &[Diagnostic],
        sources: &SourceMap,
    ) -> std::io::Result<Shown> {
        let mut shown = Shown::default();
        match self.format {
            MessageFormat::Json => {
                for d in diagnostics {
                    writeln!(out, "{}", to_json(d, sources))?;
                    match d.severity {
                        Severity::Error => shown.errors += 1,
                        Severity::Warning => shown.warnings += 1,
                    }
                }
            }
            MessageFormat::Human => {
                let handler = self.handler();
                let max = self.max_shown.unwrap_or(usize::MAX);
                for d in diagnostics {
                    let error = d.severity == Severity::Error;
                    if shown.errors + shown.warnings >= max {
                        if error {
                            shown.hidden_errors += 1;
                        } else {
                            shown.hidden_warnings += 1;
                        }
                        continue;
                    }
                    if shown.errors + shown.warnings > 0 {
                        out.write_all(b"\n")?;
                    }
                    out.write_all(render_with(&handler, d, sources).as_bytes())?;
                    if error {
                        shown.errors += 1;
                    } else {
                        shown.warnings += 1;
                    }
                }
                if let Some(line) = more_line(&shown) {
                    writeln!(out, "\n{line}")?;
                }
            }
        }
        out.flush()?;
        Ok(shown)
    }

    /// Write to where the format belongs: human reports to stderr, JSON
    /// to stdout.
    pub fn emit(&self, diagnostics: &[Diagnostic], sources: &SourceMap) -> std::io::Result<Shown> {
        match self.format {
            MessageFormat::Json => self.write(&mut std::io::stdout().lock(), diagnostics, sources),
            MessageFormat::Human => self.write(&mut std::io::stderr().lock(), diagnostics, sources),
        }
    }
}

/// "… and 3 more errors and 1 more warning (…)", when some were left out.
fn more_line(s: &Shown) -> Option<String> {
    let mut parts = Vec::new();
    if s.hidden_errors > 0 {
        parts.push(count(s.hidden_errors, "more error", "more errors"));
    }
    if s.hidden_warnings > 0 {
        parts.push(count(s.hidden_warnings, "more warning", "more warnings"));
    }
    if parts.is_empty() {
        return None;
    }
    Some(format!(
        "… and {} (use --max-diagnostics N or --all-diagnostics to show them)",
        parts.join(" and ")
    ))
}

fn count(n: usize, one: &str, many: &str) -> String {
    format!("{n} {}", if n == 1 { one } else { many })
}

/// The closing line of `hpdc check`: "error: 3 errors and 1 warning in 2
/// files" (the files that have diagnostics), "warning: 1 warning in 1
/// file", or nothing when there are no diagnostics.
pub fn summary(diagnostics: &[Diagnostic]) -> Option<String> {
    let errors = diagnostics.iter().filter(|d| d.is_error()).count();
    let warnings = diagnostics.len() - errors;
    if diagnostics.is_empty() {
        return None;
    }
    let mut files: Vec<FileId> = diagnostics.iter().map(|d| d.file).collect();
    files.sort_unstable();
    files.dedup();
    let mut parts = Vec::new();
    if errors > 0 {
        parts.push(count(errors, "error", "errors"));
    }
    if warnings > 0 {
        parts.push(count(warnings, "warning", "warnings"));
    }
    Some(format!(
        "{}: {} in {}",
        if errors > 0 { "error" } else { "warning" },
        parts.join(" and "),
        count(files.len(), "file", "files")
    ))
}

/// Render one diagnostic as a graphical report with the given handler.
pub fn render_with(
    handler: &GraphicalReportHandler,
    d: &Diagnostic,
    sources: &SourceMap,
) -> String {
    let mut out = String::new();
    if handler
        .render_report(&mut out, &rendered(d, sources))
        .is_err()
    {
        // miette only fails on a formatter error; fall back to a plain line.
        out = format!("{}: {}\n", text(&d.code), text(&d.message));
    }
    out
}

/// Every report without colour at width 80, none left out: what the
/// snapshot tests hold.
pub fn render_plain(diagnostics: &[Diagnostic], sources: &SourceMap) -> String {
    let mut out = Vec::new();
    // Writing to a Vec cannot fail.
    let _ = Emitter::plain(80).write(&mut out, diagnostics, sources);
    String::from_utf8_lossy(&out).into_owned()
}

/// One diagnostic as a single-line JSON object: code, severity, message,
/// file, line, column (1-based; columns count characters), span (byte
/// offsets), help, labels (each with file, line, column, span, message).
pub fn to_json(d: &Diagnostic, sources: &SourceMap) -> serde_json::Value {
    let loc = |file: FileId, start: usize, end: usize| {
        let f = sources.get(file);
        let (line, column) = f.line_col(start);
        (
            f.name.clone(),
            line,
            column,
            serde_json::json!({"start": start, "end": end}),
        )
    };
    let (file, line, column, span) = loc(d.file, d.span.start, d.span.end);
    let mut labels = Vec::new();
    if let Some(l) = &d.label {
        labels.push(serde_json::json!({
            "file": file, "line": line, "column": column, "span": span,
            "message": l, "primary": true,
        }));
    }
    for l in &d.labels {
        let (f, line, column, span) = loc(l.file, l.span.start, l.span.end);
        labels.push(serde_json::json!({
            "file": f, "line": line, "column": column, "span": span,
            "message": l.message, "primary": false,
        }));
    }
    serde_json::json!({
        "code": d.code,
        "severity": d.severity.as_str(),
        "message": d.message,
        "file": file,
        "line": line,
        "column": column,
        "span": span,
        "help": d.help,
        "labels": labels,
    })
}

/// Print diagnostics the way every command does: [`Emitter::new`] to
/// stderr (human) or stdout (JSON). A write error (a closed pipe, a full
/// disk) is returned, never a panic; callers with nothing better to do
/// may drop it.
pub fn emit(
    diagnostics: &[Diagnostic],
    sources: &SourceMap,
    format: MessageFormat,
) -> std::io::Result<Shown> {
    Emitter::new(format).emit(diagnostics, sources)
}
