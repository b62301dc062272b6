//! The source a graphical report shows: only the lines its labels touch
//! (with one line of context), each line cut to a window around its labels
//! when it is long, every non-printable character escaped.
//!
//! What it is for: making the cost of rendering a diagnostic depend on the
//! diagnostic, not on the file. miette reads a source from its first byte
//! to the span, prints whole lines, and panics on a column past 65,535; a
//! [`Window`] hands it a few short lines with their true line numbers and
//! columns instead.
//!
//! What it must never do: show a byte of a line that is not near a label,
//! pass a control character (ESC, BEL, a bidirectional override) to the
//! terminal, or map a label outside the text it shows.

use crate::check::source::SourceFile;
use miette::{MietteError, MietteSpanContents, SourceCode, SourceSpan, SpanContents};

/// Lines longer than this (in bytes) are cut to stretches around their
/// labels' ends, marked with `…` where text was left out.
pub const MAX_LINE_BYTES: usize = 400;
/// Characters kept on each side of a label on a cut line.
const CUT_MARGIN: usize = 40;
/// A label is shown over at most this many lines.
pub const MAX_SPAN_LINES: usize = 16;
/// Lines of context around a label (miette's default).
pub const CONTEXT_LINES: usize = 1;
/// Snippets this many lines apart or fewer share one block of lines.
const JOIN_GAP: usize = 8;
/// Stretches of one long line shown at most.
const MAX_PARTS: usize = 8;
/// What stands for left-out text on a cut line.
const ELLIPSIS: &str = "…";

/// One source line as shown.
struct Shown {
    /// 0-based line in the file.
    line: usize,
    /// Offset of its first byte in the window text.
    win: usize,
    /// Its length in the window text (without the `\n`).
    len: usize,
    /// The original offsets of the first character shown and after the
    /// last: the whole line unless it was cut.
    from: usize,
    to: usize,
    /// Where the line was cut or escaped: (window offset from `win`,
    /// original offset) at every character boundary of the shown text.
    /// `None`: window and original offsets differ by a constant.
    map: Option<Vec<(usize, usize)>>,
}

/// The part of one file a report shows, as a miette [`SourceCode`].
pub struct Window {
    name: String,
    text: String,
    lines: Vec<Shown>,
    /// Runs of consecutive lines, as (first, last) indices into `lines`.
    blocks: Vec<(usize, usize)>,
    /// True 0-based column of every label start (window offset, column).
    columns: Vec<(usize, usize)>,
}

impl std::fmt::Debug for Window {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Window").field("name", &self.name).finish()
    }
}

/// Whether a character must not reach a terminal as it is: control
/// characters (other than tab) and the invisible ones that reorder or hide
/// text (bidirectional overrides, zero-width characters, a byte-order mark).
pub fn needs_escape(c: char) -> bool {
    (c.is_control() && c != '\t')
        || matches!(c,
            '\u{061C}' | '\u{180E}' | '\u{200B}'..='\u{200F}' | '\u{2028}'..='\u{202E}'
            | '\u{2060}'..='\u{2064}' | '\u{2066}'..='\u{2069}' | '\u{FEFF}')
}

/// How an escaped character is shown: an ASCII control character as its
/// control picture (`␛` for ESC, one column like the original), anything
/// else as `\u{202e}`.
pub fn push_escaped(out: &mut String, c: char) {
    let code = c as u32;
    match code {
        0..=0x1F => out.push(char::from_u32(0x2400 + code).unwrap_or('?')),
        0x7F => out.push('\u{2421}'),
        _ => out.extend(c.escape_unicode()),
    }
}

/// `text` with every character [`needs_escape`] names escaped, newlines
/// kept, and cut to `max_chars` characters (with `…`): for messages,
/// labels, help and file names in human output.
pub fn escape_text(text: &str, max_chars: usize) -> std::borrow::Cow<'_, str> {
    let long = text.len() > max_chars && text.chars().nth(max_chars).is_some();
    if !long && !text.chars().any(|c| c != '\n' && needs_escape(c)) {
        return std::borrow::Cow::Borrowed(text);
    }
    let mut out = String::with_capacity(text.len().min(max_chars * 4) + 8);
    for c in text.chars().take(max_chars) {
        if c != '\n' && needs_escape(c) {
            push_escaped(&mut out, c);
        } else {
            out.push(c);
        }
    }
    if long {
        out.push_str(ELLIPSIS);
    }
    std::borrow::Cow::Owned(out)
}

impl Window {
    /// The window of `file` that shows `spans` (original byte offsets,
    /// on character boundaries, `start <= end`), and each span in window
    /// offsets (`None` for a span the window cannot show).
    pub fn new(
        file: &SourceFile,
        name: String,
        spans: &[(usize, usize)],
    ) -> (Window, Vec<Option<(usize, usize)>>) {
        let last_line = file.line_count() - 1;
        // Each span's lines, a long one cut to its first MAX_SPAN_LINES.
        let mut clipped = Vec::with_capacity(spans.len());
        let mut wanted: Vec<(usize, usize)> = Vec::with_capacity(spans.len());
        for &(start, end) in spans {
            let first = file.line_of(start);
            let mut last = file.line_of(end);
            let mut end = end;
            if last >= first + MAX_SPAN_LINES {
                last = first + MAX_SPAN_LINES - 1;
                end = file.line_range(last).1;
            }
            clipped.push((start, end));
            wanted.push((
                first.saturating_sub(CONTEXT_LINES),
                (last + CONTEXT_LINES).min(last_line),
            ));
        }
        wanted.sort_unstable();
        let mut ranges: Vec<(usize, usize)> = Vec::new();
        for (a, b) in wanted {
            match ranges.last_mut() {
                Some(r) if a <= r.1 + 1 + JOIN_GAP => r.1 = r.1.max(b),
                _ => ranges.push((a, b)),
            }
        }
        let mut w = Window {
            name,
            text: String::new(),
            lines: Vec::new(),
            blocks: Vec::new(),
            columns: Vec::new(),
        };
        for (a, b) in ranges {
            let first = w.lines.len();
            for line in a..=b {
                w.push_line(file, line, last_line, &clipped);
            }
            w.blocks.push((first, w.lines.len() - 1));
        }
        let mapped: Vec<Option<(usize, usize)>> = clipped
            .iter()
            .map(|&(s, e)| {
                let ws = w.to_window(file, s)?;
                let we = w.to_window(file, e)?.max(ws);
                Some((ws, we))
            })
            .collect();
        for (&(s, _), m) in clipped.iter().zip(&mapped) {
            if let Some((ws, _)) = m {
                let (_, col) = file.line_col(s);
                w.columns.push((*ws, col - 1));
            }
        }
        w.columns.sort_unstable();
        (w, mapped)
    }

    /// Append line `line` of `file`, cut around the parts of `spans` on it
    /// when it is long.
    fn push_line(
        &mut self,
        file: &SourceFile,
        line: usize,
        last_line: usize,
        spans: &[(usize, usize)],
    ) {
        let (start, end) = file.line_range(line);
        // The parts of the line shown: all of it, or on a long line a
        // stretch around each label's ends, `…` for what lies between.
        let mut parts: Vec<(usize, usize)> = vec![(start, end)];
        if end - start > MAX_LINE_BYTES {
            parts.clear();
            for &(s, e) in spans {
                let (s_on, e_on) = ((start..=end).contains(&s), (start..=end).contains(&e));
                let near = |p: usize| {
                    (
                        back_chars(&file.text, p, CUT_MARGIN).max(start),
                        forward_chars(&file.text, p, CUT_MARGIN).min(end),
                    )
                };
                if s_on && e_on && e - s <= 2 * CUT_MARGIN {
                    parts.push((near(s).0, near(e).1));
                } else {
                    if s_on {
                        parts.push(near(s));
                    }
                    if e_on {
                        parts.push(near(e));
                    }
                }
            }
            if parts.is_empty() {
                // A line inside a long span, or of context: its start.
                parts.push((
                    start,
                    forward_chars(&file.text, start, 2 * CUT_MARGIN).min(end),
                ));
            }
            parts.sort_unstable();
            let mut merged: Vec<(usize, usize)> = Vec::with_capacity(parts.len());
            for (a, b) in parts {
                match merged.last_mut() {
                    Some(m) if a <= m.1 + CUT_MARGIN / 4 => m.1 = m.1.max(b),
                    _ => merged.push((a, b)),
                }
            }
            parts = merged;
            parts.truncate(MAX_PARTS);
        }
        let (from, to) = (parts[0].0, parts[parts.len() - 1].1);
        let cut = parts.len() > 1 || from > start || to < end;
        let escape = parts
            .iter()
            .any(|&(a, b)| file.text[a..b].chars().any(needs_escape));
        let win = self.text.len();
        let map = if cut || escape {
            let mut map = Vec::new();
            if from > start {
                self.text.push_str(ELLIPSIS);
            }
            for (k, &(a, b)) in parts.iter().enumerate() {
                if k > 0 {
                    self.text.push_str(ELLIPSIS);
                }
                for (i, c) in file.text[a..b].char_indices() {
                    map.push((self.text.len() - win, a + i));
                    if needs_escape(c) {
                        push_escaped(&mut self.text, c);
                    } else {
                        self.text.push(c);
                    }
                }
                map.push((self.text.len() - win, b));
            }
            if to < end {
                self.text.push_str(ELLIPSIS);
            }
            Some(map)
        } else {
            self.text.push_str(&file.text[from..to]);
            None
        };
        let len = self.text.len() - win;
        if line < last_line {
            self.text.push('\n');
        }
        self.lines.push(Shown {
            line,
            win,
            len,
            from,
            to,
            map,
        });
    }

    /// The window offset of original offset `o`, if its line is shown.
    fn to_window(&self, file: &SourceFile, o: usize) -> Option<usize> {
        let line = file.line_of(o);
        let i = self.lines.binary_search_by_key(&line, |l| l.line).ok()?;
        let l = &self.lines[i];
        let (_, line_end) = file.line_range(line);
        Some(if o < l.from {
            l.win
        } else if o > line_end {
            // In the line's newline: where the window's `\n` is.
            l.win + l.len
        } else if o > l.to {
            l.win + l.len
        } else {
            match &l.map {
                None => l.win + (o - l.from),
                Some(map) => {
                    let k = match map.binary_search_by_key(&o, |m| m.1) {
                        Ok(k) => k,
                        Err(k) => k.saturating_sub(1),
                    };
                    l.win + map[k].0
                }
            }
        })
    }

    /// The block holding window offset `at`, as (first line index, window
    /// start, window end including its last newline).
    fn block_at(&self, at: usize) -> Option<(usize, usize, usize)> {
        let i = match self.lines.binary_search_by_key(&at, |l| l.win) {
            Ok(i) => i,
            Err(i) => i.checked_sub(1)?,
        };
        let &(first, last) = self.blocks.iter().find(|b| b.0 <= i && i <= b.1)?;
        let start = self.lines[first].win;
        let l = &self.lines[last];
        let end = (l.win + l.len + 1).min(self.text.len());
        Some((first, start, end))
    }
}

impl SourceCode for Window {
    fn read_span<'a>(
        &'a self,
        span: &SourceSpan,
        context_lines_before: usize,
        context_lines_after: usize,
    ) -> Result<Box<dyn SpanContents<'a> + 'a>, MietteError> {
        let (first, start, end) = self
            .block_at(span.offset())
            .ok_or(MietteError::OutOfBounds)?;
        // A span across two blocks would show lines the window left out
        // as if they were neighbours: refuse, so miette shows two snippets.
        if span.offset() + span.len() > end {
            return Err(MietteError::OutOfBounds);
        }
        let block = &self.text[start..end];
        let rel = SourceSpan::from((span.offset() - start, span.len()));
        let inner = block.read_span(&rel, context_lines_before, context_lines_after)?;
        let line0 = self.lines[first].line;
        let column = if context_lines_before == 0 {
            match self.columns.binary_search_by_key(&span.offset(), |c| c.0) {
                Ok(k) => self.columns[k].1,
                Err(_) => inner.column(),
            }
        } else {
            inner.column()
        };
        Ok(Box::new(MietteSpanContents::new_named(
            self.name.clone(),
            inner.data(),
            SourceSpan::from((inner.span().offset() + start, inner.span().len())),
            line0 + inner.line(),
            column,
            line0 + inner.line_count(),
        )))
    }
}

/// The offset `n` characters before `at` (or 0).
fn back_chars(text: &str, at: usize, n: usize) -> usize {
    text[..at]
        .char_indices()
        .rev()
        .nth(n.saturating_sub(1))
        .map_or(0, |(i, _)| i)
}

/// The offset `n` characters after `at` (or the end).
fn forward_chars(text: &str, at: usize, n: usize) -> usize {
    text[at..]
        .char_indices()
        .nth(n)
        .map_or(text.len(), |(i, _)| at + i)
}
#[cfg(test)]
mod tests {
    use super::*;
    use crate::check::SourceMap;

    fn window(text: &str, spans: &[(usize, usize)]) -> (Window, Vec<Option<(usize, usize)>>) {
        let mut m = SourceMap::new();
        let id = m.add_virtual("x", text);
        let f = m.get(id).clone();
        Window::new(&f, "x".into(), spans)
    }

    #[test]
    fn a_long_line_shows_only_stretches_around_its_labels() {
        let line = "skill s { effect a } ".repeat(4000);
        let text = format!("domain d\n{line}\n");
        let far = 9 + line.len() - 15;
        let (w, mapped) = window(&text, &[(far, far + 1), (15, 16)]);
        // Two stretches of at most 81 characters, `…` between and after.
        assert!(w.text.len() < 400, "{}", w.text.len());
        assert_eq!(w.text.matches(ELLIPSIS).count(), 1, "{}", w.text);
        let (a, b) = mapped[0].unwrap();
        assert_eq!(&w.text[a..b], &text[far..far + 1]);
        let (a, b) = mapped[1].unwrap();
        assert_eq!(&w.text[a..b], &text[15..16]);
    }

    #[test]
    fn short_lines_are_shown_whole_and_controls_escaped() {
        let text = "domain d\nskill s { effect a } // \u{1b}[2J\u{7}\u{202e}\n";
        let (w, mapped) = window(text, &[(15, 16)]);
        assert!(w.text.contains("// ␛[2J␇\\u{202e}"), "{}", w.text);
        assert!(!w
            .text
            .chars()
            .any(|c| c == '\u{1b}' || c == '\u{7}' || c == '\u{202e}'));
        let (a, b) = mapped[0].unwrap();
        assert_eq!(&w.text[a..b], "s");
        assert_eq!(escape_text("a\u{1b}b\nc", 100), "a␛b\nc");
        assert_eq!(escape_text("abcdef", 3), "abc…");
    }

    #[test]
    fn lines_far_apart_are_separate_blocks() {
        let text: String = (0..100).map(|i| format!("line {i}\n")).collect();
        let at = |i: usize| text.find(&format!("line {i}\n")).unwrap();
        let (w, _) = window(&text, &[(at(3), at(3) + 4), (at(80), at(80) + 4)]);
        assert_eq!(w.blocks.len(), 2);
        assert_eq!(w.lines.len(), 6, "three lines around each label");
        // A span across the gap is refused, so miette shows two snippets.
        let end = w.text.len();
        assert!(w.read_span(&SourceSpan::from((0, end)), 1, 1).is_err());
        let s = w
            .read_span(&SourceSpan::from((w.lines[4].win, 4)), 0, 0)
            .unwrap();
        assert_eq!(s.line(), 80);
    }
}
