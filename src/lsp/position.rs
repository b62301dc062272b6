//! Byte offsets ↔ LSP positions (line, character) in the encoding the
//! client and server agreed on: UTF-8 code units when the client offers
//! them, else UTF-16 (the protocol's default).
//!
//! What it must never do: panic on a position outside the text (that is
//! `None`, which the server turns into an error reply), split a character
//! (a position inside a surrogate pair or a multi-byte character rounds
//! down to its start), or count a CRLF's `\r` as part of its line.

use lsp_types::Position;

/// How `Position::character` counts.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Encoding {
    Utf8,
    Utf16,
}

impl Encoding {
    fn units(self, c: char) -> u32 {
        match self {
            Encoding::Utf8 => c.len_utf8() as u32,
            Encoding::Utf16 => c.len_utf16() as u32,
        }
    }
}

/// The start of every line of one text, to convert in O(log lines + line).
#[derive(Debug, Clone)]
pub struct LineIndex {
    line_starts: Vec<usize>,
    len: usize,
    pub encoding: Encoding,
}

impl LineIndex {
    pub fn new(text: &str, encoding: Encoding) -> LineIndex {
        let mut line_starts = vec![0];
        line_starts.extend(
            text.bytes()
                .enumerate()
                .filter(|&(_, b)| b == b'\n')
                .map(|(i, _)| i + 1),
        );
        LineIndex {
            line_starts,
            len: text.len(),
            encoding,
        }
    }

    /// Number of lines (a text without a final newline still ends a line).
    pub fn line_count(&self) -> usize {
        self.line_starts.len()
    }

    /// Byte range of 0-based `line` without its `\n` or `\r\n`.
    fn line_range(&self, text: &str, line: usize) -> (usize, usize) {
        let start = self.line_starts[line];
        let mut end = self
            .line_starts
            .get(line + 1)
            .map_or(self.len, |&next| next - 1);
        if end > start && text.as_bytes().get(end - 1) == Some(&b'\r') {
            end -= 1;
        }
        (start, end)
    }

    /// The position of byte `offset` (clamped to the text, rounded down to
    /// a character boundary).
    pub fn position(&self, text: &str, offset: usize) -> Position {
        let mut offset = offset.min(text.len());
        while !text.is_char_boundary(offset) {
            offset -= 1;
        }
        let line = match self.line_starts.binary_search(&offset) {
            Ok(i) => i,
            Err(i) => i - 1,
        };
        let (start, end) = self.line_range(text, line);
        let upto = offset.min(end).max(start);
        let character = match self.encoding {
            Encoding::Utf8 => (upto - start) as u32,
            Encoding::Utf16 => text[start..upto]
                .chars()
                .map(char::len_utf16)
                .sum::<usize>() as u32,
        };
        Position::new(line as u32, character)
    }

    /// The byte offset of `pos`, or `None` when its line is past the end
    /// of the text. A character past the end of its line means the line's
    /// end (the protocol says so); one inside a character, its start.
    pub fn offset(&self, text: &str, pos: Position) -> Option<usize> {
        let line = pos.line as usize;
        if line >= self.line_starts.len() {
            return None;
        }
        let (start, end) = self.line_range(text, line);
        let mut left = pos.character;
        let mut at = start;
        for c in text[start..end].chars() {
            let u = self.encoding.units(c);
            if left < u {
                break;
            }
            left -= u;
            at += c.len_utf8();
        }
        Some(at)
    }

    /// The LSP range of a byte span.
    pub fn range(&self, text: &str, start: usize, end: usize) -> lsp_types::Range {
        lsp_types::Range::new(self.position(text, start), self.position(text, end))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn utf16_counts_surrogate_pairs_twice_and_utf8_counts_bytes() {
        // `é` is 2 bytes, 1 UTF-16 unit; `🍞` is 4 bytes, 2 UTF-16 units.
        let text = "// é🍞\r\nskill x { effect y }";
        let u16 = LineIndex::new(text, Encoding::Utf16);
        let u8 = LineIndex::new(text, Encoding::Utf8);
        let x = text.find('x').unwrap();
        assert_eq!(u16.position(text, x), Position::new(1, 6));
        let bread = text.find('🍞').unwrap();
        assert_eq!(u16.position(text, bread), Position::new(0, 4));
        assert_eq!(u8.position(text, bread), Position::new(0, 5));
        // End of line 0 excludes the `\r`.
        assert_eq!(u16.position(text, bread + 4), Position::new(0, 6));
        assert_eq!(u16.offset(text, Position::new(0, 6)), Some(bread + 4));
        assert_eq!(u16.offset(text, Position::new(0, 99)), Some(bread + 4));
        // Inside the surrogate pair: the character's start.
        assert_eq!(u16.offset(text, Position::new(0, 5)), Some(bread));
        assert_eq!(u8.offset(text, Position::new(0, 6)), Some(bread));
        assert_eq!(u16.offset(text, Position::new(1, 6)), Some(x));
        assert_eq!(u16.offset(text, Position::new(2, 0)), None);
    }

    #[test]
    fn a_last_line_without_newline_is_a_line() {
        let text = "a\nbc";
        let ix = LineIndex::new(text, Encoding::Utf16);
        assert_eq!(ix.line_count(), 2);
        assert_eq!(ix.position(text, 4), Position::new(1, 2));
        assert_eq!(ix.offset(text, Position::new(1, 2)), Some(4));
        let text = "a\n";
        let ix = LineIndex::new(text, Encoding::Utf16);
        assert_eq!(ix.offset(text, Position::new(1, 0)), Some(2));
        assert_eq!(ix.offset(text, Position::new(2, 0)), None);
    }
}
