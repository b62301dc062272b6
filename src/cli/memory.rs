//! Refusing, up front, a domain too large for the chosen condition
//! learner's memory.
//!
//! What it is for: `hpdc run` and `hpdc learn` ask it before training. A
//! learner keeps per-variable counts for every primitive
//! ([`crate::learn::conditions::fixed_memory`]), so a domain of N
//! variables and N skills needs N² of them; beyond the machine's memory
//! the operating system would kill the run halfway, after minutes, with no
//! word of why. The limit is the machine's memory (the smaller of
//! `/proc/meminfo`'s `MemTotal` and the cgroup's `memory.max`), or
//! `HPDC_MEMORY_LIMIT` (MiB) when set.
//!
//! What it must never do: refuse what fits (the estimate is a floor, not a
//! guess that could be high), or refuse when the limit cannot be read.

use super::error::CliError;
use crate::ir::Domain;
use crate::learn::conditions::{fixed_memory, LearnerKind};

/// The code of the refusal.
pub const CODE: &str = "hpd::learner_memory";

/// `Err` when a learner of `kind` cannot fit `domain` in this machine's
/// memory; `file` names the domain in the message.
pub fn check_learner(
    kind: LearnerKind,
    domain: &Domain,
    file: &str,
    learn_conditions: bool,
) -> Result<(), CliError> {
    let Some(limit) = limit_bytes() else {
        return Ok(());
    };
    check_against(kind, domain, file, learn_conditions, limit)
}

/// [`check_learner`] against a given limit in bytes.
pub fn check_against(
    kind: LearnerKind,
    domain: &Domain,
    file: &str,
    learn_conditions: bool,
    limit: u64,
) -> Result<(), CliError> {
    let need = fixed_memory(kind, domain);
    if need <= limit {
        return Ok(());
    }
    let primitives = domain.skills.iter().filter(|s| s.is_primitive()).count();
    let other = match kind {
        LearnerKind::OmpGmm => LearnerKind::VersionSpace,
        LearnerKind::VersionSpace => LearnerKind::OmpGmm,
    };
    let other_need = fixed_memory(other, domain);
    let instead = if other_need <= limit {
        format!(
            "use `--condition-learner {}` (at least {})",
            name(other),
            size(other_need)
        )
    } else if learn_conditions {
        "learn skills with the stated conditions (without --learn-conditions): that keeps no \
         per-variable counts per skill"
            .to_string()
    } else {
        "state the hidden (`pre ?`) conditions, so that no condition learner is needed".to_string()
    };
    Err(CliError::input(
        CODE,
        format!(
            "`{file}` is too large for the {} condition learner: it needs at least {} \
             ({primitives} primitive skills × {} variables) and the memory limit is {}",
            name(kind),
            size(need),
            domain.num_vars(),
            size(limit)
        ),
    )
    .with_help(format!(
        "{instead}; or raise the limit with HPDC_MEMORY_LIMIT (MiB) if the machine has more"
    ))
    .in_file(file))
}

fn name(kind: LearnerKind) -> &'static str {
    match kind {
        LearnerKind::OmpGmm => "omp-gmm",
        LearnerKind::VersionSpace => "version-space",
    }
}

/// Bytes in MiB or GiB, one decimal.
fn size(bytes: u64) -> String {
    let mib = bytes as f64 / (1024.0 * 1024.0);
    if mib >= 1024.0 {
        format!("{:.1} GiB", mib / 1024.0)
    } else {
        format!("{mib:.1} MiB")
    }
}

/// The memory limit in bytes: `HPDC_MEMORY_LIMIT` (MiB), else the smaller
/// of the machine's memory and its cgroup's limit; `None` when none can be
/// read.
fn limit_bytes() -> Option<u64> {
    if let Ok(v) = std::env::var("HPDC_MEMORY_LIMIT") {
        if let Ok(mib) = v.trim().parse::<u64>() {
            return Some(mib.saturating_mul(1024 * 1024));
        }
    }
    let total = std::fs::read_to_string("/proc/meminfo").ok().and_then(|t| {
        t.lines()
            .find(|l| l.starts_with("MemTotal:"))?
            .split_whitespace()
            .nth(1)?
            .parse::<u64>()
            .ok()
            .map(|kib| kib.saturating_mul(1024))
    });
    let cgroup = std::fs::read_to_string("/sys/fs/cgroup/memory.max")
        .ok()
        .and_then(|t| t.trim().parse::<u64>().ok());
    match (total, cgroup) {
        (Some(a), Some(b)) => Some(a.min(b)),
        (a, b) => a.or(b),
    }
}
