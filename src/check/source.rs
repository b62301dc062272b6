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
    /// Characters before byte `k * CHECKPOINT` (rounded down to a character
    /// boundary), so a column on a long line costs at most `CHECKPOINT`
    /// bytes of counting, not the line's length.
    checkpoints: Vec<(usize, usize)>,
}

/// Bytes between two character-count checkpoints.
const CHECKPOINT: usize = 4096;

impl SourceFile {
    fn new(name: String, path: Option<PathBuf>, text: Arc<str>) -> SourceFile {
        let mut line_starts = vec![0];
        line_starts.extend(
            text.bytes()
                .enumerate()
                .filter(|&(_, b)| b == b'\n')
                .map(|(i, _)| i + 1),
        );
        let mut checkpoints = vec![(0, 0)];
        let mut chars = 0;
        let mut at = 0;
        while at + CHECKPOINT < text.len() {
            let mut next = at + CHECKPOINT;
            while !text.is_char_boundary(next) {
                next -= 1;
            }
            chars += text[at..next].chars().count();
            checkpoints.push((next, chars));
            at = next;
        }
        SourceFile {
            name,
            path,
            text,
            line_starts,
            checkpoints,
        }
    }

    /// Characters before byte `offset` (a character boundary).
    fn chars_before(&self, offset: usize) -> usize {
        let k = match self.checkpoints.binary_search_by_key(&offset, |c| c.0) {
            Ok(k) => k,
            Err(k) => k - 1,
        };
        let (at, chars) = self.checkpoints[k];
        chars + self.text.get(at..offset).map_or(0, |s| s.chars().count())
    }

    /// 0-based index of the line holding byte `offset`.
    pub fn line_of(&self, offset: usize) -> usize {
        let offset = offset.min(self.text.len());
        match self.line_starts.binary_search(&offset) {
            Ok(i) => i,
            Err(i) => i - 1,
        }
    }

    /// Number of lines (a file without a final newline still ends a line).
    pub fn line_count(&self) -> usize {
        self.line_starts.len()
    }

    /// Byte range of 0-based line `line`, without its `\n` (and `\r`).
    pub fn line_range(&self, line: usize) -> (usize, usize) {
        let start = self.line_starts[line.min(self.line_starts.len() - 1)];
        let mut end = self
            .line_starts
            .get(line + 1)
            .map_or(self.text.len(), |&next| next - 1);
        if end > start && self.text.as_bytes()[end - 1] == b'\r' {
            end -= 1;
        }
        (start, end)
    }

    /// 1-based line and column of a byte offset. Columns count characters
    /// (Unicode scalar values), not bytes.
    pub fn line_col(&self, offset: usize) -> (usize, usize) {
        let mut offset = offset.min(self.text.len());
        while !self.text.is_char_boundary(offset) {
            offset -= 1;
        }
        let line = self.line_of(offset);
        let start = self.line_starts[line];
        let col = self.chars_before(offset) - self.chars_before(start);
        (line + 1, col + 1)
    }
}

/// Why a file could not be read.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum ReadError {
    /// The path names a folder.
    Directory,
    /// The path names a device, a pipe or a socket: reading it could
    /// block forever (`/dev/stdin`, a FIFO) or never end (`/dev/zero`).
    NotRegular,
    /// The file is larger than the limit (bytes).
    TooLarge { limit: u64 },
    /// The operating system's reason (not found, permission denied, ...).
    Io(String),
    /// The bytes are not UTF-8; the offset of the first bad byte and its value.
    NotUtf8 { offset: usize, byte: u8 },
}

impl std::fmt::Display for ReadError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            ReadError::Directory => write!(f, "it is a directory, not a file"),
            ReadError::NotRegular => {
                write!(f, "it is not a regular file (a device, pipe or socket)")
            }
            ReadError::TooLarge { limit } => {
                write!(f, "it is larger than the limit of {}", human_bytes(*limit))
            }
            ReadError::Io(e) => write!(f, "{e}"),
            ReadError::NotUtf8 { offset, byte } => {
                write!(f, "byte 0x{byte:02X} at offset {offset} is not UTF-8")
            }
        }
    }
}

/// `64 MiB`, `1.5 KiB`, `12 bytes`.
pub fn human_bytes(n: u64) -> String {
    const UNITS: [&str; 4] = ["KiB", "MiB", "GiB", "TiB"];
    if n < 1024 {
        return format!("{n} bytes");
    }
    let mut v = n as f64 / 1024.0;
    let mut u = 0;
    while v >= 1024.0 && u + 1 < UNITS.len() {
        v /= 1024.0;
        u += 1;
    }
    if v.fract() == 0.0 {
        format!("{v} {}", UNITS[u])
    } else {
        format!("{v:.1} {}", UNITS[u])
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

    /// Read a regular file of at most `max_bytes`, or return the id it
    /// already has. The file always gets an id, even when it cannot be read
    /// (then with empty text), so that the diagnostic saying so can name it.
    pub fn load(&mut self, path: &Path, max_bytes: u64) -> (FileId, Result<(), ReadError>) {
        let canon = std::fs::canonicalize(path).ok();
        if let Some(id) = canon.as_ref().and_then(|c| self.by_path.get(c)) {
            // Already read; its read error (if any) was reported then.
            return (*id, Ok(()));
        }
        let name = path.display().to_string();
        let (text, result): (Arc<str>, Result<(), ReadError>) = match read_text(path, max_bytes) {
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

impl SourceMap {
    /// Take `text` as the content of `path` (an editor's unsaved buffer,
    /// see `check::Overlay`), or return the id the path already has.
    pub fn load_unsaved(&mut self, path: &Path, text: Arc<str>) -> (FileId, Result<(), ReadError>) {
        let key = std::fs::canonicalize(path).unwrap_or_else(|_| path.to_path_buf());
        if let Some(id) = self.by_path.get(&key) {
            return (*id, Ok(()));
        }
        let name = path.display().to_string();
        let id = self.push(SourceFile::new(name, Some(path.to_path_buf()), text));
        self.by_path.insert(key, id);
        (id, Ok(()))
    }
}

/// Read a file's bytes and decode them: the one way a command reads a
/// source file (the loader through [`SourceMap::load`], `hpdc fmt`
/// directly). On failure, also the text to show (the lossy decoding for a
/// non-UTF-8 file, else nothing). Only regular files are read, and at most
/// `max_bytes` of them: the type is looked at before opening (opening a
/// FIFO blocks) and again on the open file.
pub fn read_text(path: &Path, max_bytes: u64) -> Result<String, (ReadError, String)> {
    use std::io::Read;
    let fail = |e: ReadError| (e, String::new());
    let io = |e: std::io::Error| fail(ReadError::Io(io_reason(&e)));
    let meta = std::fs::metadata(path).map_err(io)?;
    if meta.is_dir() {
        return Err(fail(ReadError::Directory));
    }
    if !meta.is_file() {
        return Err(fail(ReadError::NotRegular));
    }
    if meta.len() > max_bytes {
        return Err(fail(ReadError::TooLarge { limit: max_bytes }));
    }
    let file = std::fs::File::open(path).map_err(io)?;
    let meta = file.metadata().map_err(io)?;
    if !meta.is_file() {
        return Err(fail(ReadError::NotRegular));
    }
    let mut bytes = Vec::with_capacity(meta.len().min(max_bytes) as usize);
    file.take(max_bytes.saturating_add(1))
        .read_to_end(&mut bytes)
        .map_err(io)?;
    if bytes.len() as u64 > max_bytes {
        // It grew between the look and the read.
        return Err(fail(ReadError::TooLarge { limit: max_bytes }));
    }
    decode(bytes)
}

/// Bytes as UTF-8 text; on failure the offset and value of the first bad
/// byte, and the lossy decoding to show it in.
pub fn decode(bytes: Vec<u8>) -> Result<String, (ReadError, String)> {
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

    #[test]
    fn columns_on_long_lines_agree_with_counting() {
        // Multi-byte characters across several checkpoints.
        let line: String = (0..20_000)
            .map(|i| if i % 7 == 0 { 'é' } else { 'a' })
            .collect();
        let text = format!("x\n{line}\ny");
        let mut m = SourceMap::new();
        let id = m.add_virtual("x", &text);
        let f = m.get(id);
        for offset in [2, 3, 4095, 4096, 4097, 9000, 20_001, text.len() - 2] {
            let mut o = offset;
            while !text.is_char_boundary(o) {
                o -= 1;
            }
            let col = text[2..o].chars().count() + 1;
            assert_eq!(f.line_col(o), (2, col), "offset {o}");
        }
        assert_eq!(f.line_range(1), (2, 2 + line.len()));
        assert_eq!(f.line_count(), 3);
    }

    #[test]
    fn only_regular_files_under_the_limit_are_read() {
        let dir = std::env::temp_dir().join(format!("hpdc-source-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let p = dir.join("big.hpd");
        std::fs::write(&p, "domain d\n").unwrap();
        let mut m = SourceMap::new();
        assert_eq!(m.load(&p, 9).1, Ok(()));
        let mut m = SourceMap::new();
        assert_eq!(m.load(&p, 8).1, Err(ReadError::TooLarge { limit: 8 }));
        let mut m = SourceMap::new();
        assert_eq!(m.load(&dir, 100).1, Err(ReadError::Directory));
        #[cfg(unix)]
        {
            let mut m = SourceMap::new();
            assert_eq!(
                m.load(Path::new("/dev/zero"), 100).1,
                Err(ReadError::NotRegular)
            );
        }
        let _ = std::fs::remove_dir_all(&dir);
        assert_eq!(human_bytes(64 << 20), "64 MiB");
        assert_eq!(human_bytes(1536), "1.5 KiB");
    }
}
