//! `run --checkpoint`, `--resume` and `--log`, and Ctrl-C during a run.
//!
//! What it is for: wiring the run's world (built-in simulator or external
//! environment) through the one observer hook (`sim::observe`) into the
//! interaction log and the checkpoint's journal, resuming through
//! `learn::checkpoint::Replay`, and writing the checkpoint after every
//! training episode (atomically, `outfile`). The settings a checkpoint is
//! bound to come from one function, [`settings`].
//!
//! What it must never do: use a checkpoint of another domain, version or
//! settings (refused before the run starts, exit 1: the checkpoint is an
//! input whose content does not fit, not a malformed command line), write a
//! checkpoint that is not a whole finished episode, or leave the world
//! open when the run stops (Ctrl-C ends it at the next exchange, the
//! environment is closed by its owner).

use super::error::CliError;
use super::interrupt;
use crate::ir::{Cube, Domain};
use crate::learn::checkpoint::{self, Checkpoint, Position, Recorded, Replay};
use crate::learn::curriculum::{Milestone, Progress, RunOutcome, TrainConfig, Trainer};
use crate::learn::log::{Channel, Logger};
use crate::library::{ConditionModel, SkillLibrary};
use crate::session::{self, Parts, RunSpec, World};
use crate::sim::observe::{Event, Observed};
use crate::sim::{Environment, SimError};
use std::cell::RefCell;
use std::io::Write;
use std::path::{Path, PathBuf};
use std::rc::Rc;

/// The flags of `hpdc run` this module owns.
#[derive(clap::Args, Debug, Clone, Default)]
pub struct RecordArgs {
    /// After every training episode, write the whole learning state to
    /// FILE (atomically: a kill at any moment leaves the last finished
    /// episode). Format: docs/checkpoint.md.
    #[arg(long, value_name = "FILE")]
    pub checkpoint: Option<PathBuf>,
    /// Continue the run that wrote checkpoint FILE (same file, options and
    /// hpdc); it goes on checkpointing to FILE unless --checkpoint names
    /// another.
    #[arg(long, value_name = "FILE")]
    pub resume: Option<PathBuf>,
    /// Append every executed step to FILE (JSON lines: docs/checkpoint.md).
    #[arg(long, value_name = "FILE.jsonl")]
    pub log: Option<PathBuf>,
}

impl RecordArgs {
    /// Whether a run must be observed (and Ctrl-C caught) at all.
    pub fn active(&self) -> bool {
        self.checkpoint.is_some() || self.resume.is_some() || self.log.is_some()
    }

    /// Refuse, before training, a checkpoint or log path that is one of
    /// the inputs (the domain, a file it uses, a library) or that could not
    /// be written; and a log that is the checkpoint.
    pub fn check_outputs(&self, inputs: &[PathBuf]) -> Result<(), CliError> {
        let to = self.checkpoint.as_ref().or(self.resume.as_ref());
        if let Some(path) = to {
            super::load::check_output("--checkpoint", path, inputs)?;
        }
        if let Some(path) = &self.log {
            let mut taken = inputs.to_vec();
            taken.extend(to.cloned());
            super::load::check_output("--log", path, &taken)?;
        }
        Ok(())
    }

    /// Flag combinations that cannot work.
    pub fn usage_checks(&self, runs: u64, learn_skills: bool) -> Result<(), CliError> {
        if runs > 1 && self.active() {
            return Err(CliError::usage(
                "--checkpoint, --resume and --log record one run; with --runs N give each \
                 run its own command (--seed S --runs 1)",
            ));
        }
        if !learn_skills && (self.checkpoint.is_some() || self.resume.is_some()) {
            return Err(CliError::usage(
                "--checkpoint and --resume keep training's state, and --no-learn-skills \
                 does not train",
            ));
        }
        Ok(())
    }
}

/// Every effective setting of a run, by name: what a checkpoint is bound
/// to. The one place that says what "the same options" means: the
/// session's settings (`RunSpec::settings`: the profile and every value,
/// the seed included), the goal, and which kind of world.
pub fn settings(spec: &RunSpec, goal: &Cube, external: bool) -> Vec<(String, String)> {
    let mut out = spec.settings();
    out.push((
        "goal".to_string(),
        serde_json::to_string(goal).unwrap_or_default(),
    ));
    out.push((
        "world".to_string(),
        if external { "external" } else { "built-in" }.to_string(),
    ));
    out
}

/// The largest checkpoint `--resume` reads (a checkpoint grows with the
/// steps taken times the variables; 4 GiB is far past any run here).
const CHECKPOINT_MAX_BYTES: u64 = 4 << 30;

/// A run's recording: where checkpoints and the log go, and the
/// checkpoint it resumes from.
pub struct Recorder {
    checkpoint_to: Option<PathBuf>,
    log: Option<PathBuf>,
    resumed: Option<Checkpoint>,
    settings: Vec<(String, String)>,
}

fn bad_checkpoint(path: &Path, what: String) -> CliError {
    CliError::input(
        "hpd::checkpoint_refused",
        format!("checkpoint {}: {what}", path.display()),
    )
    .in_file(&path.display().to_string())
}

impl Recorder {
    /// Read and judge the checkpoint to resume from, before anything runs.
    pub fn new(
        args: &RecordArgs,
        domain: &Domain,
        settings: Vec<(String, String)>,
    ) -> Result<Recorder, CliError> {
        let resumed = match &args.resume {
            None => None,
            Some(path) => {
                // Only a regular file: a device could never end (`/dev/zero`).
                let text = crate::check::source::read_text(path, CHECKPOINT_MAX_BYTES)
                    .map_err(|(e, _)| bad_checkpoint(path, format!("cannot be read: {e}")))?;
                let ck = Checkpoint::parse(&text).map_err(|e| bad_checkpoint(path, e))?;
                if let Err(r) = ck.refuse(domain, &settings) {
                    return Err(
                        bad_checkpoint(path, format!("refused: {}", r.what)).with_help(r.help)
                    );
                }
                Some(ck)
            }
        };
        Ok(Recorder {
            checkpoint_to: args.checkpoint.clone().or_else(|| args.resume.clone()),
            log: args.log.clone(),
            resumed,
            settings,
        })
    }

    /// The session's trainer, driven: plainly when nothing is recorded,
    /// otherwise observed ([`Recorder::run_builtin`], [`Recorder::run`]).
    pub fn drive(&self, p: Parts<'_, '_, '_>) -> Result<RunOutcome, CliError> {
        let recording =
            self.checkpoint_to.is_some() || self.log.is_some() || self.resumed.is_some();
        match p.world {
            World::Simulator if !recording => Ok(session::train(p)?),
            World::Simulator => {
                self.run_builtin(p.domain, p.library, p.model, p.cfg, p.goal, p.progress)
            }
            World::External(env) => self.run(
                p.domain, p.library, p.model, p.cfg, p.goal, p.progress, env, None, false,
            ),
        }
    }

    /// The run in the built-in simulator (and, with `--experiments`, its
    /// laboratory simulator), both replayed forwards on resume.
    #[allow(clippy::too_many_arguments)]
    pub fn run_builtin(
        &self,
        domain: &Domain,
        library: SkillLibrary,
        model: &mut dyn ConditionModel,
        cfg: &TrainConfig,
        goal: &Cube,
        progress: &mut dyn FnMut(Progress),
    ) -> Result<RunOutcome, CliError> {
        let (mut world, mut lab) = crate::learn::curriculum::builtin_worlds(domain, cfg)?;
        let lab = lab.as_mut().map(|s| s as &mut dyn Environment);
        self.run(
            domain, library, model, cfg, goal, progress, &mut world, lab, true,
        )
    }

    /// The paper's loop in `world` (and `lab`), observed: logged,
    /// journaled, checkpointed after every training episode, stopped by
    /// Ctrl-C. `forward`: replay the journal into the live world too (a
    /// built-in simulator).
    #[allow(clippy::too_many_arguments)]
    pub fn run(
        &self,
        domain: &Domain,
        library: SkillLibrary,
        model: &mut dyn ConditionModel,
        cfg: &TrainConfig,
        goal: &Cube,
        progress: &mut dyn FnMut(Progress),
        world: &mut dyn Environment,
        lab: Option<&mut dyn Environment>,
        forward: bool,
    ) -> Result<RunOutcome, CliError> {
        interrupt::install();
        let read = |entries: &[Recorded]| {
            checkpoint::read_journal(domain, entries).map_err(|e| {
                bad_checkpoint(self.resume_path(), format!("its journal is damaged: {e}"))
            })
        };
        let (world_j, lab_j) = match &self.resumed {
            Some(ck) => (read(&ck.world)?, read(&ck.laboratory)?),
            None => (Vec::new(), Vec::new()),
        };
        let shared = Rc::new(RefCell::new(Shared {
            logger: None,
            log: None,
            log_bytes: 0,
            world: String::new(),
            lab: String::new(),
            replay: [world_j.len(), lab_j.len()],
            seen: [0, 0],
            journaling: self.checkpoint_to.is_some(),
            stop: None,
            verified: self.resumed.is_none(),
        }));
        if let Some(path) = &self.log {
            let (file, bytes) = open_log(path, self.resumed.as_ref())?;
            let mut s = shared.borrow_mut();
            s.logger = Some(Logger::new(domain, cfg.success_rule));
            s.log = Some((path.clone(), file));
            s.log_bytes = bytes;
        }
        let mut replay_world = Replay::new(world, world_j, forward);
        let mut lab_parts = lab.map(|l| Replay::new(l, lab_j, forward));
        let mut trainer = Trainer::for_model(&*model);
        trainer.set_hook(self.hook(domain, Rc::clone(&shared)));
        let result = {
            let mut observed_world =
                Observed::new(&mut replay_world, observer(domain, &shared, Channel::World));
            let mut observed_lab = lab_parts
                .as_mut()
                .map(|l| Observed::new(l, observer(domain, &shared, Channel::Laboratory)));
            trainer.run_in(
                domain,
                library,
                model,
                cfg,
                goal,
                progress,
                &mut observed_world,
                observed_lab.as_mut().map(|l| l as &mut dyn Environment),
            )
        };
        let diverged = replay_world
            .diverged()
            .or_else(|| lab_parts.as_ref().and_then(|l| l.diverged()))
            .map(str::to_string);
        if let Some(d) = diverged {
            return Err(self.diverged(d));
        }
        let mut s = shared.borrow_mut();
        match result {
            Ok(outcome) => {
                let left = replay_world.left() + lab_parts.as_ref().map_or(0, |l| l.left());
                if !s.verified || left > 0 {
                    return Err(self.diverged(format!(
                        "the resumed run did not reach the recorded position ({left} recorded \
                         exchanges not replayed)"
                    )));
                }
                Ok(outcome)
            }
            Err(SimError::Stopped) => Err(s.stop.take().unwrap_or_else(|| {
                CliError::input(
                    "hpd::internal",
                    "the run was stopped for no recorded reason",
                )
            })),
            Err(e) => Err(e.into()),
        }
    }

    fn resume_path(&self) -> &Path {
        self.checkpoint_to.as_deref().unwrap_or(Path::new("?"))
    }

    fn diverged(&self, what: String) -> CliError {
        bad_checkpoint(
            self.resume_path(),
            format!("replaying it did not give the run it recorded: {what}"),
        )
        .with_help("the checkpoint was edited, or written by a different build; start afresh")
    }

    /// The trainer's hook: an episode line in the log, and the checkpoint.
    fn hook(&self, domain: &Domain, shared: Rc<RefCell<Shared>>) -> crate::learn::curriculum::Hook {
        let resumed = self.resumed.as_ref().map(|c| c.position.clone());
        let upto = resumed.as_ref().map_or(0, |p| p.episodes);
        let to = self.checkpoint_to.clone();
        let head = Checkpoint {
            format: checkpoint::FORMAT.to_string(),
            version: checkpoint::VERSION,
            hpdc: env!("CARGO_PKG_VERSION").to_string(),
            domain: domain.name.clone(),
            domain_hash: checkpoint::domain_hash(domain),
            settings: self.settings.clone(),
            position: resumed.clone().unwrap_or_else(|| Position {
                episodes: 0,
                goal: 0,
                goal_episodes: 0,
                goal_successes: 0,
                experiments: 0,
                refine_counts: [0; 4],
                composites: 0,
                agent_draws: "0".into(),
            }),
            log_bytes: None,
            log_file: None,
            world: Vec::new(),
            laboratory: Vec::new(),
        };
        let mut head = Some(head);
        let curriculum: Vec<Cube> = domain.curriculum.clone();
        Box::new(move |m: &Milestone<'_>| {
            let mut s = shared.borrow_mut();
            let end = match m {
                Milestone::Test => {
                    if let Some(l) = &mut s.logger {
                        l.test_begins();
                    }
                    return Ok(());
                }
                Milestone::Episode(end) => end,
            };
            let pos = Position::of(end);
            if pos.episodes <= upto {
                if pos.episodes == upto && Some(&pos) == resumed.as_ref() {
                    s.verified = true;
                } else if pos.episodes == upto {
                    s.stop = Some(CliError::input(
                        "hpd::checkpoint_refused",
                        format!(
                            "replaying the checkpoint did not reach its recorded position \
                             (recorded {:?}, replayed {pos:?})",
                            resumed
                        ),
                    ));
                    return Err(SimError::Stopped);
                }
                return Ok(());
            }
            if let Some(logger) = &s.logger {
                let line =
                    logger.episode(pos.episodes, &curriculum[end.goal_index], end.learned_from);
                s.append(&line)?;
            }
            if let (Some(path), Some(h)) = (&to, &mut head) {
                h.position = pos;
                h.log_bytes = s.log.as_ref().map(|_| s.log_bytes);
                h.log_file = s.log.as_ref().and_then(|(p, _)| log_identity(p));
                let text = h.to_text_with(&s.world, &s.lab);
                if let Err(e) = crate::outfile::write(path, text.as_bytes()) {
                    s.stop = Some(CliError::Write(e));
                    return Err(SimError::Stopped);
                }
            }
            Ok(())
        })
    }
}

/// What the observers and the hook share.
struct Shared {
    logger: Option<Logger>,
    log: Option<(PathBuf, std::fs::File)>,
    log_bytes: u64,
    /// The journals so far (replayed exchanges included), each entry's
    /// JSON text, comma-separated ([`Checkpoint::to_text_with`]).
    world: String,
    lab: String,
    /// How many exchanges of each channel are replayed (not logged again),
    /// and how many were seen.
    replay: [usize; 2],
    seen: [usize; 2],
    /// Whether to keep the journals (only a checkpoint needs them: a run
    /// with only `--log` or `--env` keeps nothing per step).
    journaling: bool,
    /// Why the run was stopped, for the command line.
    stop: Option<CliError>,
    /// A resumed run reached its checkpoint's position exactly.
    verified: bool,
}

impl Shared {
    fn append(&mut self, line: &str) -> Result<(), SimError> {
        let Some((path, file)) = &mut self.log else {
            return Ok(());
        };
        // One write per line: a kill cuts at most the last line, and a
        // resumed run cuts back to the checkpoint's length anyway.
        match file.write_all(line.as_bytes()) {
            Ok(()) => {
                self.log_bytes += line.len() as u64;
                Ok(())
            }
            Err(e) => {
                self.stop = Some(
                    CliError::input(
                        "hpd::log_failed",
                        format!("cannot append to the log {}: {e}", path.display()),
                    )
                    .in_file(&path.display().to_string()),
                );
                Err(SimError::Stopped)
            }
        }
    }
}

/// An observer of one channel: journal, log line, Ctrl-C.
fn observer<'o>(
    domain: &'o Domain,
    shared: &Rc<RefCell<Shared>>,
    channel: Channel,
) -> crate::sim::observe::Observer<'o> {
    let shared = Rc::clone(shared);
    let slot = match channel {
        Channel::World => 0,
        Channel::Laboratory => 1,
    };
    Box::new(move |e: &Event<'_>| {
        let mut s = shared.borrow_mut();
        if s.journaling {
            let entry = checkpoint::record(domain, e.request, e.after);
            let journal = if slot == 0 { &mut s.world } else { &mut s.lab };
            if !journal.is_empty() {
                journal.push(',');
            }
            if let Ok(text) = serde_json::to_string(&entry) {
                journal.push_str(&text);
            }
        }
        s.seen[slot] += 1;
        let replayed = s.seen[slot] <= s.replay[slot];
        let line = s.logger.as_mut().and_then(|l| l.event(channel, e));
        if let (Some(line), false) = (line, replayed) {
            s.append(&line)?;
        }
        if interrupt::requested() {
            s.stop = Some(CliError::Interrupted(
                "interrupted (Ctrl-C): the environment is closed, and the checkpoint (with \
                 --checkpoint) holds the last finished training episode"
                    .to_string(),
            ));
            return Err(SimError::Stopped);
        }
        Ok(())
    })
}

/// The log file as a checkpoint names it: its canonical path.
fn log_identity(path: &Path) -> Option<String> {
    crate::outfile::canonical(path).map(|p| p.display().to_string())
}

/// Open the log for appending; on resume, cut what the lost episode
/// appended after the checkpoint. Returns the file and its length.
fn open_log(path: &Path, resumed: Option<&Checkpoint>) -> Result<(std::fs::File, u64), CliError> {
    let fail = |e: std::io::Error| {
        CliError::input(
            "hpd::log_failed",
            format!("cannot open the log {}: {e}", path.display()),
        )
        .in_file(&path.display().to_string())
    };
    let file = std::fs::OpenOptions::new()
        .create(true)
        .append(true)
        .open(path)
        .map_err(fail)?;
    let mut len = file.metadata().map_err(fail)?.len();
    // Only the file the checkpoint's run wrote is ever cut: a log named
    // anew is appended to as it is.
    let same = |c: &&Checkpoint| c.log_file.is_some() && c.log_file == log_identity(path);
    if let Some(keep) = resumed.filter(same).and_then(|c| c.log_bytes) {
        if len < keep {
            return Err(CliError::input(
                "hpd::log_failed",
                format!(
                    "the log {} is shorter ({len} bytes) than when the checkpoint was written \
                     ({keep} bytes)",
                    path.display()
                ),
            )
            .with_help("resume with the log the interrupted run wrote"));
        }
        file.set_len(keep).map_err(fail)?;
        len = keep;
    }
    Ok((file, len))
}
