//! Plain-text tables: columns padded to their widest cell (in characters),
//! two spaces apart, no trailing spaces. The one table printer of every
//! human report (`run`, `bench`).
//!
//! What it must never do: pad by bytes (`|π|` is three characters) or leave
//! trailing white space.

/// How a table looks beyond its cells.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct Style {
    /// Printed before every line.
    pub indent: &'static str,
    /// A line of `-` under the header, as wide as each column.
    pub rule: bool,
}

/// The table of `header` and `rows` (each row as many cells as the header).
pub fn render(header: &[&str], rows: &[Vec<String>], style: Style) -> String {
    let mut widths: Vec<usize> = header.iter().map(|h| h.chars().count()).collect();
    for r in rows {
        for (w, c) in widths.iter_mut().zip(r) {
            *w = (*w).max(c.chars().count());
        }
    }
    let mut out = String::new();
    let mut line = |cells: &mut dyn Iterator<Item = &str>| {
        let mut l = String::from(style.indent);
        for (i, c) in cells.enumerate() {
            if i > 0 {
                l.push_str("  ");
            }
            l.push_str(c);
            let pad = widths.get(i).copied().unwrap_or(0);
            l.extend(std::iter::repeat(' ').take(pad.saturating_sub(c.chars().count())));
        }
        out.push_str(l.trim_end());
        out.push('\n');
    };
    line(&mut header.iter().copied());
    if style.rule {
        let rule: Vec<String> = widths.iter().map(|w| "-".repeat(*w)).collect();
        line(&mut rule.iter().map(String::as_str));
    }
    for r in rows {
        line(&mut r.iter().map(String::as_str));
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn pads_by_characters_and_trims() {
        let t = render(
            &["a", "|π|", "c"],
            &[vec!["xyz".into(), "1".into(), "".into()]],
            Style {
                indent: "  ",
                rule: true,
            },
        );
        assert_eq!(t, "  a    |π|  c\n  ---  ---  -\n  xyz  1\n");
    }
}
