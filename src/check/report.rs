//! Rendering diagnostics: miette's graphical reports for people, one JSON
//! object per line for editors and CI. Every command reports load errors
//! through [`emit`], so `check`, `plan`, `run` and `graph` look alike.
//!
//! What it must never do: colour output that is not a terminal, or ignore
//! `NO_COLOR`; change a diagnostic's order (they arrive sorted).

use super::diagnostic::{Diagnostic, Severity};
use super::source::{FileId, SourceMap};
use miette::{GraphicalReportHandler, GraphicalTheme, LabeledSpan, NamedSource};
use std::io::{IsTerminal, Write};
use std::sync::Arc;

/// `--message-format`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, clap::ValueEnum)]
pub enum MessageFormat {
    /// miette's graphical reports on stderr.
    #[default]
    Human,
    /// One JSON object per diagnostic per line, on stdout.
    Json,
}

/// A diagnostic bound to its source, in the shape miette renders. Labels
/// in other files than the primary one become related reports, each with
/// its own named source.
#[derive(Debug)]
struct Rendered {
    code: String,
    severity: Severity,
    message: String,
    help: Option<String>,
    source: NamedSource<Arc<str>>,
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
        Some(&self.source)
    }
    fn labels(&self) -> Option<Box<dyn Iterator<Item = LabeledSpan> + '_>> {
        if self.labels.is_empty() {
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

fn named(sources: &SourceMap, file: FileId) -> NamedSource<Arc<str>> {
    let f = sources.get(file);
    NamedSource::new(&f.name, f.text.clone())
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
    (s, e - s)
}

fn rendered(d: &Diagnostic, sources: &SourceMap) -> Rendered {
    let mut labels = Vec::new();
    let (s, len) = clamp(sources, d.file, d.span.start, d.span.end);
    // A span-less diagnostic (a file that cannot be read) shows no snippet.
    if !(d.span.is_empty() && d.label.is_none() && sources.get(d.file).text.is_empty()) {
        labels.push(LabeledSpan::new_primary_with_span(
            d.label.clone(),
            (s, len),
        ));
    }
    let mut related: Vec<Rendered> = Vec::new();
    for l in &d.labels {
        let (s, len) = clamp(sources, l.file, l.span.start, l.span.end);
        let ls = LabeledSpan::new_with_span(Some(l.message.clone()), (s, len));
        if l.file == d.file {
            labels.push(ls);
        } else if let Some(r) = related
            .iter_mut()
            .find(|r| r.source.name() == sources.get(l.file).name)
        {
            r.labels.push(ls);
        } else {
            related.push(Rendered {
                code: d.code.clone(),
                severity: d.severity,
                message: format!("in {}", sources.get(l.file).name),
                help: None,
                source: named(sources, l.file),
                labels: vec![ls],
                related: Vec::new(),
                is_note: true,
            });
        }
    }
    Rendered {
        code: d.code.clone(),
        severity: d.severity,
        message: d.message.clone(),
        help: d.help.clone(),
        source: named(sources, d.file),
        labels,
        related,
        is_note: false,
    }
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
        out = format!("{}: {}\n", d.code, d.message);
    }
    out
}

/// Render without colour at width 80: what the snapshot tests hold.
pub fn render_plain(diagnostics: &[Diagnostic], sources: &SourceMap) -> String {
    let handler =
        GraphicalReportHandler::new_themed(GraphicalTheme::unicode_nocolor()).with_width(80);
    let mut out = String::new();
    for (i, d) in diagnostics.iter().enumerate() {
        if i > 0 {
            out.push('\n');
        }
        out.push_str(&render_with(&handler, d, sources));
    }
    out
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

/// Whether human reports may use colour: stderr is a terminal and
/// `NO_COLOR` is unset (or empty, as no-color.org says).
pub fn colour_wanted() -> bool {
    let no_color = std::env::var_os("NO_COLOR").is_some_and(|v| !v.is_empty());
    !no_color && std::io::stderr().is_terminal()
}

/// Print diagnostics the way every command does: graphical reports on
/// stderr (colour only on a terminal without `NO_COLOR`), or JSON lines on
/// stdout. Write errors (a closed pipe) are ignored: there is nobody left
/// to tell.
pub fn emit(diagnostics: &[Diagnostic], sources: &SourceMap, format: MessageFormat) {
    let _ = match format {
        MessageFormat::Json => emit_to(&mut std::io::stdout().lock(), diagnostics, sources, format),
        MessageFormat::Human => {
            emit_to(&mut std::io::stderr().lock(), diagnostics, sources, format)
        }
    };
}

/// [`emit`] onto `out` (the caller picks stdout for JSON, stderr for human
/// reports), saying whether the write failed.
pub fn emit_to(
    out: &mut dyn Write,
    diagnostics: &[Diagnostic],
    sources: &SourceMap,
    format: MessageFormat,
) -> std::io::Result<()> {
    match format {
        MessageFormat::Json => {
            for d in diagnostics {
                writeln!(out, "{}", to_json(d, sources))?;
            }
        }
        MessageFormat::Human => {
            let colour = colour_wanted();
            let theme = if colour {
                GraphicalTheme::unicode()
            } else {
                GraphicalTheme::unicode_nocolor()
            };
            let width = std::env::var("COLUMNS")
                .ok()
                .and_then(|c| c.parse::<usize>().ok())
                .filter(|&w| w >= 40)
                .unwrap_or(100);
            let handler = GraphicalReportHandler::new_themed(theme).with_width(width);
            for (i, d) in diagnostics.iter().enumerate() {
                if i > 0 {
                    out.write_all(b"\n")?;
                }
                out.write_all(render_with(&handler, d, sources).as_bytes())?;
            }
        }
    }
    out.flush()
}
