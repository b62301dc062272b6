//! Writing output files: the one way hpdc replaces or creates a file
//! (`fmt` in place, `run --export`, `gen random -o`).
//!
//! What it is for: a file is either its old bytes or its new bytes, never a
//! mix, whatever happens to the process (a SIGKILL included). The new bytes
//! go to a temporary file beside the target, created exclusively under an
//! unpredictable name (`.NAME.hpdc-XXXXXX.tmp`, `tempfile`), synced, given
//! the original's mode (and owner, when running as root), and renamed over
//! the target. The rules:
//!
//! - a symbolic link is followed: its target is written, the link stays;
//! - a file that is not regular (`/dev/null`, a FIFO) is written directly,
//!   never renamed over: a rename would replace the device node;
//! - a read-only file (no write bit for anyone) is refused, also for root;
//! - a file with more than one hard link is refused: a rename would break
//!   the links, and writing in place could leave it half-written;
//! - a missing directory or a dangling link is refused before anything is
//!   created;
//! - temporary files of ours for the same target that a killed process left
//!   behind (older than [`STALE_AFTER`]) are removed.
//!
//! [`check`] says up front whether [`write`] would be refused, so a command
//! can report it before minutes of training.
//!
//! What it must never do: write through a name it did not create, follow a
//! link at a temporary name, remove a file that is not its own temporary,
//! or leave the target half-written.

use std::ffi::{OsStr, OsString};
use std::fs;
use std::io::{self, Write as _};
use std::path::{Path, PathBuf};
use std::time::Duration;

/// A temporary file of ours this old is a leftover of a killed process.
pub const STALE_AFTER: Duration = Duration::from_secs(15 * 60);

/// Why a file cannot be written. Nothing was written.
#[derive(Debug, thiserror::Error)]
pub enum WriteError {
    #[error("`{}` is a directory", .0.display())]
    IsDirectory(PathBuf),
    #[error("the directory `{}` does not exist", .0.display())]
    MissingDirectory(PathBuf),
    #[error("`{}` is a symbolic link to a file that does not exist", .0.display())]
    DanglingLink(PathBuf),
    #[error("`{}` is read-only", .0.display())]
    ReadOnly(PathBuf),
    #[error("`{}` has {links} hard links; replacing it would break them", .path.display())]
    HardLinks { path: PathBuf, links: u64 },
    #[error("`{}`: {source}", .path.display())]
    Io {
        path: PathBuf,
        #[source]
        source: io::Error,
    },
}

impl WriteError {
    /// What the user can do about it.
    pub fn help(&self) -> &'static str {
        match self {
            WriteError::IsDirectory(_) => "give a file name, not a directory",
            WriteError::MissingDirectory(_) => "create the directory first, or give another path",
            WriteError::DanglingLink(_) => "create the link's target, or remove the link",
            WriteError::ReadOnly(_) => "make it writable first (chmod u+w) if it should change",
            WriteError::HardLinks { .. } => {
                "hpdc writes a new file and renames it over the old one, so that a file is \
                 never half-written; break the link yourself (cp FILE FILE.new && mv FILE.new \
                 FILE), or write the output elsewhere"
            }
            WriteError::Io { .. } => "check the path and its permissions",
        }
    }

    fn io(path: &Path, source: io::Error) -> WriteError {
        WriteError::Io {
            path: path.to_path_buf(),
            source,
        }
    }
}

/// Where the bytes for a path go.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Destination {
    /// A new file (the path does not exist yet).
    New(PathBuf),
    /// An existing regular file, replaced by a rename (the path with every
    /// symbolic link resolved).
    Replace(PathBuf),
    /// An existing file that is not regular (a device, a FIFO), written
    /// directly.
    Special(PathBuf),
}

impl Destination {
    /// The path that is written (links resolved).
    pub fn path(&self) -> &Path {
        match self {
            Destination::New(p) | Destination::Replace(p) | Destination::Special(p) => p,
        }
    }
}

fn parent_dir(path: &Path) -> PathBuf {
    match path.parent() {
        Some(d) if !d.as_os_str().is_empty() => d.to_path_buf(),
        _ => PathBuf::from("."),
    }
}

/// Whether writing `path` would be refused, and where it would go.
/// Creates nothing that outlives the call.
pub fn check(path: &Path) -> Result<Destination, WriteError> {
    let dest = destination(path)?;
    if let Destination::New(p) | Destination::Replace(p) = &dest {
        // The directory must let us create the temporary file.
        let dir = parent_dir(p);
        create_temp(p, None).map_err(|e| WriteError::io(&dir, e))?;
    }
    Ok(dest)
}

fn destination(path: &Path) -> Result<Destination, WriteError> {
    let link = fs::symlink_metadata(path);
    let resolved = match &link {
        Ok(m) if m.file_type().is_symlink() => match fs::canonicalize(path) {
            Ok(p) => p,
            Err(e) if e.kind() == io::ErrorKind::NotFound => {
                return Err(WriteError::DanglingLink(path.to_path_buf()))
            }
            Err(e) => return Err(WriteError::io(path, e)),
        },
        _ => path.to_path_buf(),
    };
    let meta = match fs::metadata(&resolved) {
        Ok(m) => m,
        Err(e) if e.kind() == io::ErrorKind::NotFound => {
            let dir = parent_dir(&resolved);
            return match fs::metadata(&dir) {
                Ok(d) if d.is_dir() => Ok(Destination::New(resolved)),
                _ => Err(WriteError::MissingDirectory(dir)),
            };
        }
        Err(e) => return Err(WriteError::io(path, e)),
    };
    if meta.is_dir() {
        return Err(WriteError::IsDirectory(path.to_path_buf()));
    }
    if !meta.is_file() {
        return Ok(Destination::Special(resolved));
    }
    if meta.permissions().readonly() {
        return Err(WriteError::ReadOnly(path.to_path_buf()));
    }
    #[cfg(unix)]
    {
        use std::os::unix::fs::MetadataExt as _;
        if meta.nlink() > 1 {
            return Err(WriteError::HardLinks {
                path: path.to_path_buf(),
                links: meta.nlink(),
            });
        }
    }
    // Permission to write the file itself (root passes; others may not).
    fs::OpenOptions::new()
        .write(true)
        .open(&resolved)
        .map_err(|e| WriteError::io(path, e))?;
    Ok(Destination::Replace(resolved))
}

/// The temporary name's fixed parts for a target: `.NAME.hpdc-` and
/// `.tmp`. Long names are cut so that the temporary name stays within the
/// file system's limit.
fn temp_affixes(target: &Path) -> (OsString, &'static str) {
    let name = target.file_name().unwrap_or(OsStr::new("out"));
    let mut prefix = OsString::from(".");
    #[cfg(unix)]
    {
        use std::os::unix::ffi::OsStrExt as _;
        let bytes = name.as_bytes();
        prefix.push(OsStr::from_bytes(&bytes[..bytes.len().min(128)]));
    }
    #[cfg(not(unix))]
    prefix.push(name);
    prefix.push(".hpdc-");
    (prefix, ".tmp")
}

/// Create our temporary file for `target` in its directory, exclusively,
/// under an unpredictable name; `new_mode`: the mode a new file gets
/// (less the umask), else tempfile's 0600.
fn create_temp(target: &Path, new_mode: Option<u32>) -> io::Result<tempfile::NamedTempFile> {
    let (prefix, suffix) = temp_affixes(target);
    let mut b = tempfile::Builder::new();
    b.prefix(&prefix).suffix(suffix).rand_bytes(6);
    #[cfg(unix)]
    if let Some(mode) = new_mode {
        use std::os::unix::fs::PermissionsExt as _;
        b.permissions(fs::Permissions::from_mode(mode));
    }
    #[cfg(not(unix))]
    let _ = new_mode;
    b.tempfile_in(parent_dir(target))
}

/// Remove temporary files of ours for `target` that are older than
/// [`STALE_AFTER`]: only regular files (not links) named exactly
/// `.NAME.hpdc-XXXXXX.tmp` with six letters or digits.
fn clean_stale(target: &Path) {
    let dir = parent_dir(target);
    let (prefix, suffix) = temp_affixes(target);
    let Ok(entries) = fs::read_dir(&dir) else {
        return;
    };
    for entry in entries.flatten() {
        let name = entry.file_name();
        if !is_our_temp(&name, &prefix, suffix) {
            continue;
        }
        let Ok(meta) = entry.path().symlink_metadata() else {
            continue;
        };
        let old = meta
            .modified()
            .ok()
            .and_then(|m| m.elapsed().ok())
            .is_some_and(|age| age >= STALE_AFTER);
        if meta.is_file() && old {
            let _ = fs::remove_file(entry.path());
        }
    }
}

fn is_our_temp(name: &OsStr, prefix: &OsStr, suffix: &str) -> bool {
    let (n, p) = (name.as_encoded_bytes(), prefix.as_encoded_bytes());
    let s = suffix.as_bytes();
    n.len() == p.len() + 6 + s.len()
        && n.starts_with(p)
        && n.ends_with(s)
        && n[p.len()..p.len() + 6]
            .iter()
            .all(|b| b.is_ascii_alphanumeric())
}

/// Write `bytes` to `path` by the rules of this module.
pub fn write(path: &Path, bytes: &[u8]) -> Result<(), WriteError> {
    match destination(path)? {
        Destination::Special(p) => {
            let mut f = fs::OpenOptions::new()
                .write(true)
                .open(&p)
                .map_err(|e| WriteError::io(path, e))?;
            f.write_all(bytes)
                .and_then(|_| f.flush())
                .map_err(|e| WriteError::io(path, e))
        }
        Destination::New(p) => replace(path, &p, bytes, None),
        Destination::Replace(p) => {
            let meta = fs::metadata(&p).map_err(|e| WriteError::io(path, e))?;
            replace(path, &p, bytes, Some(meta))
        }
    }
}

fn replace(
    shown: &Path,
    target: &Path,
    bytes: &[u8],
    original: Option<fs::Metadata>,
) -> Result<(), WriteError> {
    let err = |e: io::Error| WriteError::io(shown, e);
    clean_stale(target);
    let dir = parent_dir(target);
    // A new file gets the usual 0666 less the umask (tempfile's default is
    // 0600, right for a secret, wrong for a library); a replaced one the
    // original's mode, below.
    let new_mode = original.is_none().then_some(0o666);
    let mut tmp = create_temp(target, new_mode).map_err(err)?;
    tmp.write_all(bytes).map_err(err)?;
    if let Some(meta) = &original {
        keep_owner_and_mode(tmp.as_file(), meta).map_err(err)?;
    }
    tmp.as_file().sync_all().map_err(err)?;
    tmp.persist(target).map_err(|e| err(e.error))?;
    // Make the rename itself durable; a failure here loses nothing.
    if let Ok(d) = fs::File::open(&dir) {
        let _ = d.sync_all();
    }
    Ok(())
}

/// Give the new file the original's owner (root only can change it; for
/// anyone else a different owner is an error rather than a silent change)
/// and mode.
fn keep_owner_and_mode(f: &fs::File, original: &fs::Metadata) -> io::Result<()> {
    #[cfg(unix)]
    {
        use std::os::unix::fs::MetadataExt as _;
        let mine = f.metadata()?;
        if mine.uid() != original.uid() || mine.gid() != original.gid() {
            std::os::unix::fs::fchown(f, Some(original.uid()), Some(original.gid())).map_err(
                |e| {
                    io::Error::new(
                        e.kind(),
                        format!(
                            "cannot keep its owner {}:{} ({e}); nothing was written",
                            original.uid(),
                            original.gid()
                        ),
                    )
                },
            )?;
        }
    }
    // After chown, which may clear set-id bits.
    f.set_permissions(original.permissions())
}

/// The path as the file system names it, for comparing an output with
/// the inputs: links and `.`/`..` resolved; a path that does not exist yet
/// is its resolved directory joined with its name.
pub fn canonical(path: &Path) -> Option<PathBuf> {
    if let Ok(p) = fs::canonicalize(path) {
        return Some(p);
    }
    let dir = fs::canonicalize(parent_dir(path)).ok()?;
    Some(dir.join(path.file_name()?))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn temp_names_match_only_our_pattern() {
        let (p, s) = temp_affixes(Path::new("dir/x.hpd"));
        assert_eq!(p, ".x.hpd.hpdc-");
        assert!(is_our_temp(OsStr::new(".x.hpd.hpdc-a1B2c3.tmp"), &p, s));
        for other in [
            ".x.hpd.hpdc-a1B2c.tmp",
            ".x.hpd.hpdc-a1B2c3d.tmp",
            ".x.hpd.hpdc-a1B/c3.tmp",
            ".y.hpd.hpdc-a1B2c3.tmp",
            ".x.hpd.hpdc-fmt-123.tmp",
            "x.hpd",
        ] {
            assert!(!is_our_temp(OsStr::new(other), &p, s), "{other}");
        }
    }
}
