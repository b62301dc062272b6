//! Argument pieces several commands share: `--message-format` and the
//! report cap ([`Diagnostics`]), where `use` may lead ([`SourceArgs`]),
//! the command line's own value enums (mapped onto the library's types,
//! which know nothing of clap), and range-checked number parsers.
//!
//! What it is for: every command that reads files flattens the same
//! [`Diagnostics`] and [`SourceArgs`], so the flags mean the same
//! everywhere; every numeric flag is parsed by one of the parsers here, so
//! that a value out of range is a usage error (exit 2) naming the flag and
//! the range before any work starts, and no command allocates in
//! proportion to a number the user typed before it is known to fit.
//!
//! What it must never do: accept NaN, infinities or a value whose use
//! could not finish (a 10¹² run count, a λ of 10³⁰⁷).

use crate::check::report::Emitter;
use crate::check::{LoadOptions, MessageFormat};
use std::path::PathBuf;

/// `--message-format`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, clap::ValueEnum)]
pub enum MessageFormatArg {
    /// miette's graphical reports on stderr.
    #[default]
    Human,
    /// One JSON object per diagnostic per line, on stdout.
    Json,
}

impl From<MessageFormatArg> for MessageFormat {
    fn from(m: MessageFormatArg) -> MessageFormat {
        match m {
            MessageFormatArg::Human => MessageFormat::Human,
            MessageFormatArg::Json => MessageFormat::Json,
        }
    }
}

/// How diagnostics are printed: every command that reads files has it.
#[derive(clap::Args, Debug, Clone, Default)]
pub struct Diagnostics {
    /// How to print diagnostics (errors and warnings from the files)
    /// [default: human; with `run --json` or `bench --format json`, errors
    /// as JSON].
    #[arg(long, value_enum)]
    pub message_format: Option<MessageFormatArg>,
    #[command(flatten)]
    pub report: ReportArgs,
}

impl Diagnostics {
    /// The format asked for, else human.
    pub fn format(&self) -> MessageFormat {
        self.format_or(MessageFormat::Human)
    }

    /// The format asked for, else `implied` (what the command's own output
    /// format implies for its errors).
    pub fn format_or(&self, implied: MessageFormat) -> MessageFormat {
        self.message_format.map_or(implied, MessageFormat::from)
    }

    /// The renderer for [`Diagnostics::format`] with the report cap.
    pub fn emitter(&self) -> Emitter {
        self.report.emitter(self.format())
    }

    /// The renderer for [`Diagnostics::format_or`] with the report cap.
    pub fn emitter_or(&self, implied: MessageFormat) -> Emitter {
        self.report.emitter(self.format_or(implied))
    }
}

/// How many human reports are shown (JSON always has them all).
#[derive(clap::Args, Debug, Clone, Default)]
pub struct ReportArgs {
    /// Show at most N human reports (0 to 10⁶) [default: 50].
    #[arg(long, value_name = "N", conflicts_with = "all_diagnostics", allow_negative_numbers = true, value_parser = usize_in::<0, 1_000_000>)]
    pub max_diagnostics: Option<usize>,
    /// Show every human report.
    #[arg(long)]
    pub all_diagnostics: bool,
}

impl ReportArgs {
    /// The emitter for `format` with these flags.
    pub fn emitter(&self, format: MessageFormat) -> Emitter {
        let mut e = Emitter::new(format);
        if self.all_diagnostics {
            e.max_shown = None;
        } else if let Some(n) = self.max_diagnostics {
            e.max_shown = Some(n);
        }
        e
    }
}

/// Where `use` paths may lead (docs/language.md, "Project root"): every
/// command that loads a domain has it.
#[derive(clap::Args, Debug, Clone, Default)]
pub struct SourceArgs {
    /// The project root `use` paths must stay in [default: the nearest
    /// folder at or above each file's with an `hpdc.toml`, else the file's
    /// folder].
    #[arg(long, value_name = "DIR")]
    pub root: Option<PathBuf>,
    /// Let `use` read files outside the project root.
    #[arg(long)]
    pub allow_outside_root: bool,
}

impl SourceArgs {
    /// The loader's options for these flags.
    pub fn options(&self) -> LoadOptions {
        LoadOptions {
            root: self.root.clone(),
            allow_outside_root: self.allow_outside_root,
            ..LoadOptions::default()
        }
    }
}

/// `--condition-learner`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum Learner {
    /// The paper's: orthogonal matching pursuit + Gaussian mixture.
    OmpGmm,
    /// Most specific conjunction, refuted by counted evidence.
    VersionSpace,
}

impl From<Learner> for crate::session::LearnerChoice {
    fn from(l: Learner) -> Self {
        match l {
            Learner::OmpGmm => Self::OmpGmm,
            Learner::VersionSpace => Self::VersionSpace,
        }
    }
}

/// `--success-rule`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum SuccessRule {
    /// The observed change contains the skill's effect (the contract).
    Contains,
    /// Also no other variable became true (the reference's comparison).
    Exact,
}

impl From<SuccessRule> for crate::plan::SuccessRule {
    fn from(r: SuccessRule) -> Self {
        match r {
            SuccessRule::Contains => Self::Contains,
            SuccessRule::Exact => Self::Exact,
        }
    }
}

/// `--explore`: what the agent tries after a failed step.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum Explore {
    /// A uniformly random skill (the reference).
    Random,
    /// A primitive the condition learner cannot predict there.
    Active,
    /// `active`, and also such a primitive between plan steps (an
    /// experiment; the plan goes on after it).
    Probe,
}

impl From<Explore> for crate::session::Explore {
    fn from(e: Explore) -> Self {
        match e {
            Explore::Random => Self::Random,
            Explore::Active => Self::Active,
            Explore::Probe => Self::Probe,
        }
    }
}

/// `--planner`: which planner makes the agent's plans.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum Planner {
    /// Algorithm 1, hierarchical goal regression (the paper's).
    Regression,
    /// A complete heuristic search over primitive skills under the
    /// agent's belief (Algorithm 1 where it runs out of budget).
    Search,
}

impl From<Planner> for crate::plan::PlannerKind {
    fn from(p: Planner) -> Self {
        match p {
            Planner::Regression => Self::Regression,
            Planner::Search => Self::Search,
        }
    }
}

/// A switch's value: `--check-conditions` alone is `on`; `=off` turns off
/// what a profile turns on.
pub fn switch(s: &str) -> Result<bool, String> {
    match s {
        "on" | "true" | "yes" => Ok(true),
        "off" | "false" | "no" => Ok(false),
        _ => Err(format!(
            "`{s}` is not a switch value: write `=on` or `=off`"
        )),
    }
}

/// `--choice`: how a random skill is chosen.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum Choice {
    /// The candidate at a uniformly drawn index (the reference).
    Indexed,
    /// The candidate whose name scores lowest under one draw
    /// (`SkillLibrary::keyed_choice`).
    Keyed,
}

impl From<Choice> for crate::session::Choice {
    fn from(c: Choice) -> Self {
        match c {
            Choice::Indexed => Self::Indexed,
            Choice::Keyed => Self::Keyed,
        }
    }
}

/// `--advance`: when the curriculum moves on from a goal.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum Advance {
    /// After 5 successes (the paper).
    Successes,
    /// Also once a success relied only on settled conditions.
    Settled,
    /// As `settled`, once the passing success left the learned plans as it
    /// found them (the default).
    Confirmed,
}

impl From<Advance> for crate::session::Advance {
    fn from(a: Advance) -> Self {
        match a {
            Advance::Successes => Self::Successes,
            Advance::Settled => Self::Settled,
            Advance::Confirmed => Self::Confirmed,
        }
    }
}

/// `--probe-order`: which unpredictable skill a probe tries.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum ProbeOrder {
    /// Any of them, uniformly.
    Random,
    /// One with the fewest distinct successes so far.
    FewestSuccesses,
}

impl From<ProbeOrder> for crate::session::ProbeOrder {
    fn from(p: ProbeOrder) -> Self {
        match p {
            ProbeOrder::Random => Self::Random,
            ProbeOrder::FewestSuccesses => Self::FewestSuccesses,
        }
    }
}

/// `--profile`: a profile of the table (`session::PROFILES`); an unknown
/// name is a usage error listing them.
pub fn profile(s: &str) -> Result<&'static crate::session::Profile, String> {
    crate::session::profile_named(s.trim())
}

/// `[default: …]` of every profile-dependent flag of `cmd`, generated
/// from the profile table, appended to the flag's help.
pub fn with_profile_defaults(cmd: clap::Command) -> clap::Command {
    // `plan` trains nothing: its profile list names only the settings it
    // has (the planner's). The training commands list every setting a
    // profile changes (`bench` runs whole profiles without their flags).
    let plans_only = cmd.get_name() == "plan";
    let flags: Vec<&str> = crate::session::profiles::PROFILE_FLAGS
        .iter()
        .copied()
        .filter(|f| {
            let id = f.replace('-', "_");
            !plans_only || cmd.get_arguments().any(|a| a.get_id() == id.as_str())
        })
        .collect();
    let profiles = crate::session::profiles::profiles_help(&flags);
    let after = match cmd.get_after_help() {
        Some(examples) => format!("{examples}\n\n{profiles}"),
        None => profiles,
    };
    let mut cmd = cmd.after_help(after);
    for flag in crate::session::profiles::PROFILE_FLAGS {
        let id = flag.replace('-', "_");
        if cmd.get_arguments().all(|a| a.get_id() != id.as_str()) {
            continue;
        }
        let note = crate::session::profiles::default_note(flag);
        cmd = cmd.mut_arg(id, |a| {
            let short = a.get_help().map(|h| format!("{h} {note}"));
            let long = a.get_long_help().map(|h| format!("{h} {note}"));
            let a = match short {
                Some(h) => a.help(h),
                None => a,
            };
            match long {
                Some(h) => a.long_help(h),
                None => a,
            }
        });
    }
    cmd
}

/// `gen random --semantics`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum Semantics {
    /// Every parent must be true (a conjunction): the paper's text.
    All,
    /// At least one parent must be true (a disjunction): what the reference
    /// environment evaluates.
    Any,
}

impl From<Semantics> for crate::gen::Semantics {
    fn from(s: Semantics) -> Self {
        match s {
            Semantics::All => Self::All,
            Semantics::Any => Self::Any,
        }
    }
}

/// A whole number in `LO..=HI`.
pub fn int_in<const LO: u64, const HI: u64>(s: &str) -> Result<u64, String> {
    match s.trim().parse::<u64>() {
        Ok(n) if (LO..=HI).contains(&n) => Ok(n),
        _ => Err(format!("expected a whole number from {LO} to {HI}")),
    }
}

/// A whole number in `LO..=HI`, as a `usize` (every bound here fits).
pub fn usize_in<const LO: u64, const HI: u64>(s: &str) -> Result<usize, String> {
    let n = int_in::<LO, HI>(s)?;
    usize::try_from(n).map_err(|_| format!("expected a whole number from {LO} to {HI}"))
}

fn float_in(s: &str, lo: f64, hi: f64, open_lo: bool, what: &str) -> Result<f64, String> {
    let x: f64 = s.trim().parse().map_err(|_| format!("expected {what}"))?;
    let above = if open_lo { x > lo } else { x >= lo };
    if x.is_finite() && above && x <= hi {
        Ok(x)
    } else {
        Err(format!("expected {what}"))
    }
}

/// A probability in [0, 1].
pub fn probability(s: &str) -> Result<f64, String> {
    float_in(s, 0.0, 1.0, false, "a probability from 0 to 1")
}

/// A label-noise rate for `--label-noise`.
pub fn label_noise(s: &str) -> Result<f64, String> {
    float_in(s, 0.0, 0.5, false, "a rate from 0 to 0.5")
}

/// A Poisson mean for `gen random --lambda`: parents per variable.
pub fn lambda(s: &str) -> Result<f64, String> {
    float_in(
        s,
        0.0,
        1000.0,
        false,
        "a mean number of parents from 0 to 1000",
    )
}

/// A mean number of random variables for `--random-start`.
pub fn random_start(s: &str) -> Result<f64, String> {
    float_in(
        s,
        0.0,
        1000.0,
        true,
        "a mean number of variables above 0 and at most 1000",
    )
}

/// A duration in seconds, above 0 and at most 10⁶.
pub fn seconds(s: &str) -> Result<f64, String> {
    float_in(
        s,
        0.0,
        1e6,
        true,
        "a number of seconds above 0 and at most 1000000",
    )
}

/// OMP's residual tolerance.
pub fn tolerance(s: &str) -> Result<f64, String> {
    float_in(s, 0.0, 1e6, false, "a number from 0 to 1000000")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ranges_are_inclusive_and_refuse_the_rest() {
        assert_eq!(int_in::<1, 10>("1"), Ok(1));
        assert_eq!(int_in::<1, 10>("10"), Ok(10));
        for bad in ["0", "11", "-1", "x", "", "1e3", "18446744073709551616"] {
            assert!(int_in::<1, 10>(bad).is_err(), "{bad}");
        }
        assert!(probability("1").is_ok() && probability("0").is_ok());
        for bad in ["NaN", "inf", "-0.1", "1.5", "1e307"] {
            assert!(probability(bad).is_err(), "{bad}");
        }
        assert!(lambda("1e307").is_err() && lambda("2").is_ok());
        assert!(random_start("0").is_err() && random_start("2").is_ok());
    }
}
