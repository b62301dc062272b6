//! How the integration tests run the built `hpdc`: the binary, the crate
//! root, and the environment every run pins — no colour, 100 columns — so
//! that what a test reads never depends on the terminal or CI it runs in.
//!
//! Must never hide a failure to start the binary: that panics, naming it.

use std::path::{Path, PathBuf};
use std::process::{Command, Output, Stdio};

/// The `hpdc` binary cargo built for this test run.
pub const BIN: &str = env!("CARGO_BIN_EXE_hpdc");

/// The crate root: `examples/` and `tests/fixtures/` are relative to it.
pub fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

/// `hpdc` in the crate root, not yet started.
pub fn command() -> Command {
    command_in(&root())
}

/// `hpdc` in `dir`, not yet started. `COLUMNS` is the report's default
/// width, pinned because a CI runner may export its own; stdin is empty
/// unless a test pipes it, so no run can wait on the terminal.
pub fn command_in(dir: &Path) -> Command {
    let mut c = Command::new(BIN);
    c.current_dir(dir)
        .env("NO_COLOR", "1")
        .env("COLUMNS", "100")
        .stdin(Stdio::null());
    c
}

/// Run `hpdc ARGS` in `dir` to completion.
pub fn output_in(dir: &Path, args: &[&str]) -> Output {
    command_in(dir)
        .args(args)
        .output()
        .unwrap_or_else(|e| panic!("cannot start {BIN}: {e}"))
}

/// Run `hpdc ARGS` in the crate root to completion.
pub fn output(args: &[&str]) -> Output {
    output_in(&root(), args)
}

/// Run `hpdc ARGS` in the crate root: exit code (-1 if killed), stdout, stderr.
pub fn hpdc(args: &[&str]) -> (i32, String, String) {
    let out = output(args);
    (
        out.status.code().unwrap_or(-1),
        text(&out.stdout),
        text(&out.stderr),
    )
}

/// Bytes a test reads as text.
pub fn text(b: &[u8]) -> String {
    String::from_utf8_lossy(b).into_owned()
}

/// `hpdc run ARGS --json` in the crate root, which must succeed: one JSON
/// object per run (`runs` with `--runs N`, else the single object).
pub fn runs(args: &[&str]) -> Vec<serde_json::Value> {
    let mut all = vec!["run"];
    all.extend_from_slice(args);
    all.push("--json");
    let o = output(&all);
    assert!(o.status.success(), "{args:?}: {}", text(&o.stderr));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).expect("json");
    v["runs"].as_array().cloned().unwrap_or_else(|| vec![v])
}
