//! The source map: every file a run read, by [`FileId`], with its path and
//! text, so that a diagnostic can name its file and be rendered against it.
//!
//! What it is for: reading `.hpd` files as bytes (never trusting them to be
//! UTF-8), keeping one copy of each file however often it is `use`d, and
//! turning byte offsets into 1-based line and column numbers.
//!
//! What it must never do: panic on a file it cannot read or decode (that is
//! a diagnostic), or read the same file twice under two ids.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::sync::Arc;

/// Index of a file in a [`SourceMap`].
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct FileId(pub u32);

/// One file as read.
#[derive(Debug, Clone)]
pub struct SourceFile {
    /// The name shown in diagnostics: the path as the user (or the `use`
    /// that led to it) wrote it, joined to the using file's folder.
    pub name: String,
    /// The path used to read it (`None` for text that is not a file, such as
    /// the `--goal` argument).
    pub path: Option<PathBuf>,
    /// The text. For a file that is not UTF-8 this is the lossy decoding,
    /// kept only so the `hpd::not_utf8` report can show where it breaks.
    pub text: Arc<str>,
    /// Byte offset of the start of every line.
    line_starts: Vec<usize>,
}

impl SourceFile {
    fn new(name: String, path: Option<PathBuf>, text: Arc<str>) -> SourceFile {
        let mut line_starts = vec![0];
        line_starts.extend(
            text.bytes()
                .enumerate()
                .filter(|&(_, b)| b == b'\n')
                .map(|(i, _)| i + 1),
        );
        SourceFile {
            name,
            path,
            text,
            line_starts,
        }
    }

    /// 1-based line and column of a byte offset. Columns count characters
    /// (Unicode scalar values), not bytes.
    pub fn line_col(&self, offset: usize) -> (usize, usize) {
        let offset = offset.min(self.text.len());
        let line = match self.line_starts.binary_search(&offset) {
            Ok(i) => i,
            Err(i) => i - 1,
        };
        let start = self.line_starts[line];
        let col = self
            .text
            .get(start..offset)
            .map_or(offset - start, |s| s.chars().count());
        (line + 1, col + 1)
    }
}

/// Why a file could not be read.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum ReadError {
    /// The path names a folder.
    Directory,
    /// The operating system's reason (not found, permission denied, ...).
    Io(String),
    /// The bytes are not UTF-8; the offset of the first bad byte and its value.
    NotUtf8 { offset: usize, byte: u8 },
}

impl std::fmt::Display for ReadError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            ReadError::Directory => write!(f, "it is a directory, not a file"),
            ReadError::Io(e) => write!(f, "{e}"),
            ReadError::NotUtf8 { offset, byte } => {
                write!(f, "byte 0x{byte:02X} at offset {offset} is not UTF-8")
            }
        }
    }
}

/// Every file of a run, in the order they were first read.
#[derive(Debug, Clone, Default)]
pub struct SourceMap {
    files: Vec<SourceFile>,
    /// Canonical path → id, so a file `use`d twice is read once.
    by_path: BTreeMap<PathBuf, FileId>,
}

impl SourceMap {
    pub fn new() -> SourceMap {
        SourceMap::default()
    }

    pub fn get(&self, id: FileId) -> &SourceFile {
        &self.files[id.0 as usize]
    }

    pub fn len(&self) -> usize {
        self.files.len()
    }

    pub fn is_empty(&self) -> bool {
        self.files.is_empty()
    }

    pub fn ids(&self) -> impl Iterator<Item = FileId> {
        (0..self.files.len() as u32).map(FileId)
    }

    /// Add text that did not come from a file (a `--goal` argument, a test).
    pub fn add_virtual(&mut self, name: &str, text: &str) -> FileId {
        self.push(SourceFile::new(name.to_string(), None, Arc::from(text)))
    }

    fn push(&mut self, f: SourceFile) -> FileId {
        let id = FileId(self.files.len() as u32);
        self.files.push(f);
        id
    }

    /// The id of a file already read from this path, if any.
    pub fn find(&self, path: &Path) -> Option<FileId> {
        let canon = std::fs::canonicalize(path).ok()?;
        self.by_path.get(&canon).copied()
    }

    /// Read a file, or return the id it already has. The file always gets an
    /// id, even when it cannot be read (then with empty text), so that the
    /// diagnostic saying so can name it.
    pub fn load(&mut self, path: &Path) -> (FileId, Result<(), ReadError>) {
        let canon = std::fs::canonicalize(path).ok();
        if let Some(id) = canon.as_ref().and_then(|c| self.by_path.get(c)) {
            // Already read; its read error (if any) was reported then.
            return (*id, Ok(()));
        }
        let name = path.display().to_string();
        let (text, result): (Arc<str>, Result<(), ReadError>) = match read_text(path) {
            Ok(t) => (Arc::from(t), Ok(())),
            Err((e, lossy)) => (Arc::from(lossy), Err(e)),
        };
        let id = self.push(SourceFile::new(name, Some(path.to_path_buf()), text));
        if let Some(c) = canon {
            self.by_path.insert(c, id);
        }
        (id, result)
    }
}

/// Read a file's bytes and decode them. On failure, also the text to show
/// (the lossy decoding for a non-UTF-8 file, else nothing).
fn read_text(path: &Path) -> Result<String, (ReadError, String)> {
    if path.is_dir() {
        return Err((ReadError::Directory, String::new()));
    }
    // A device or FIFO may never end (`/dev/zero`) or never start
    // (`/dev/stdin`, a FIFO without a writer): only regular files are read.
    if std::fs::metadata(path).is_ok_and(|m| !m.is_file()) {
        return Err((
            ReadError::Io("not a regular file".to_string()),
            String::new(),
        ));
    }
    let bytes = std::fs::read(path).map_err(|e| (ReadError::Io(io_reason(&e)), String::new()))?;
    match String::from_utf8(bytes) {
        Ok(s) => Ok(s),
        Err(e) => {
            let offset = e.utf8_error().valid_up_to();
            let bytes = e.into_bytes();
            let byte = bytes.get(offset).copied().unwrap_or(0);
            let lossy = String::from_utf8_lossy(&bytes).into_owned();
            Err((ReadError::NotUtf8 { offset, byte }, lossy))
        }
    }
}

/// The operating system's message without the "(os error 2)" suffix, which
/// differs between platforms and means nothing to a user.
fn io_reason(e: &std::io::Error) -> String {
    match e.kind() {
        std::io::ErrorKind::NotFound => "no such file".to_string(),
        std::io::ErrorKind::PermissionDenied => "permission denied".to_string(),
        _ => {
            let s = e.to_string();
            match s.find(" (os error") {
                Some(i) => s[..i].to_string(),
                None => s,
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn line_col_counts_chars_from_one() {
        let mut m = SourceMap::new();
        let id = m.add_virtual("x", "ab\nçd\n");
        let f = m.get(id);
        assert_eq!(f.line_col(0), (1, 1));
        assert_eq!(f.line_col(3), (2, 1));
        // `d` is after the two-byte `ç`.
        assert_eq!(f.line_col(5), (2, 2));
        assert_eq!(f.line_col(100), (3, 1));
    }
}
