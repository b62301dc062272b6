//! The provenance header of an exported library, and the statistics block.
//!
//! What it is for: saying, as comments above `domain`, where a library
//! came from — hpdc's version, the domain's path relative to the library
//! and its fingerprint (`format::fingerprint`, which `hpdc check` and
//! `hpdc diff` compare), the command that regenerates it (run in the
//! library's folder) and the profile and every effective setting, one a
//! line so a diff shows which changed.
//!
//! What it must never do: write a time, an absolute path, or anything that
//! depends on the output path (the same run exported to two files in one
//! folder gives the same bytes).

use super::ExportOptions;
use crate::format::FINGERPRINT_LABEL;
use crate::ir::Domain;
use std::fmt::Write as _;

/// The header comment lines, each ending in a newline.
pub(super) fn header(domain: &Domain, opts: &ExportOptions) -> String {
    let mut out = String::new();
    let _ = writeln!(
        out,
        "// Skills learned on `{}` by hpdc {}.",
        domain.name,
        env!("CARGO_PKG_VERSION")
    );
    match &opts.domain_fingerprint {
        Some(f) => {
            let _ = writeln!(
                out,
                "// Domain: {} ({FINGERPRINT_LABEL}{f}, of its canonical form)",
                opts.use_path
            );
        }
        None => {
            let _ = writeln!(out, "// Domain: {}", opts.use_path);
        }
    }
    if let Some(cmd) = &opts.command {
        let _ = writeln!(out, "// Regenerate, in this file's folder, as FILE: {cmd}");
    }
    if !opts.settings.is_empty() {
        out.push_str("// Settings:\n");
        for (k, v) in &opts.settings {
            let _ = writeln!(out, "//     {k}: {}", one_line(v));
        }
    }
    out
}

/// `--export-stats`: the condition model's counts, one primitive a line.
pub(super) fn stats_block(lines: &[String]) -> String {
    let mut out = String::from("// Statistics of this run (--export-stats):\n");
    for l in lines {
        let _ = writeln!(out, "//     {l}");
    }
    out
}

/// A value as it can stand in a line comment: control characters escaped.
fn one_line(v: &str) -> String {
    v.chars()
        .map(|c| {
            if c.is_control() {
                c.escape_default().to_string()
            } else {
                c.to_string()
            }
        })
        .collect()
}
